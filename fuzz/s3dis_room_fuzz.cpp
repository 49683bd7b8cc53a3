// One S3DIS annotation file, read as a room by read_s3dis_room (the class from the file name).
#include <cstddef>
#include <cstdint>

#include "fuzz_util.h"
#include "pointmaml/io/s3dis_reader.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace pointmaml;
  static const ClassMap classes;
  const std::string file = fuzz::put_file("Area_1/office_1/Annotations/chair_1.txt", data, size);
  S3disRoomEntry entry;
  entry.area = 1;
  entry.room = "office_1";
  entry.dir = (fuzz::scratch_dir() / "Area_1" / "office_1").string();
  S3disReadReport report;
  fuzz::expect_clean([&] { read_s3dis_room(entry, classes, &report); });
  return 0;
}
