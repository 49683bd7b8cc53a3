#include "pointmaml/data/block_store.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <hdf5.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>

#include "data/data_fixtures.h"
#include "pointmaml/core/atomic_file.h"
#include "pointmaml/core/check.h"
#include "pointmaml/data/blocks.h"

// HDF5 1.10.8 leaks a few hundred bytes inside H5Fopen / H5Dopen2 each time they fail on a
// corrupted file (these tests make thousands fail); pointmaml never gets those allocations. Under
// LeakSanitizer (make test-asan) they are not counted.
extern "C" const char* __lsan_default_suppressions() { return "leak:libhdf5_serial.so\n"; }

namespace fs = std::filesystem;
using namespace pointmaml;
using ::testing::HasSubstr;
using ::testing::ThrowsMessage;

namespace {

class BlockStore : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("pm_block_store_" + std::to_string(::getpid()) + "_" +
                                        ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  std::string path(const std::string& name) const { return (dir_ / name).string(); }
  fs::path dir_;
};

void expect_equal(const BlockSet& a, const BlockSet& b) {
  EXPECT_EQ(a.points, b.points);
  EXPECT_EQ(a.data, b.data);
  EXPECT_EQ(a.label, b.label);
  EXPECT_EQ(a.room, b.room);
  EXPECT_EQ(a.room_names, b.room_names);
  EXPECT_EQ(a.point_index, b.point_index);
  EXPECT_EQ(a.with_replacement, b.with_replacement);
  EXPECT_EQ(a.features, b.features);
  EXPECT_EQ(a.block_size, b.block_size);
  EXPECT_EQ(a.stride, b.stride);
}

// A PointNet-style file: only `data` and `label`, label of the given integer type.
template <typename L>
void write_pointnet_file(const std::string& path, const std::vector<float>& data, const std::vector<L>& label,
                         hsize_t n, hsize_t p, hid_t label_type, hsize_t feature_dim = 9) {
  const hid_t f = H5Fcreate(path.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT);
  const hsize_t dd[3] = {n, p, feature_dim}, ld[2] = {n, p};
  const hid_t ds = H5Screate_simple(3, dd, nullptr), ls = H5Screate_simple(2, ld, nullptr);
  const hid_t d = H5Dcreate2(f, "data", H5T_NATIVE_FLOAT, ds, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
  const hid_t l = H5Dcreate2(f, "label", label_type, ls, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
  H5Dwrite(d, H5T_NATIVE_FLOAT, H5S_ALL, H5S_ALL, H5P_DEFAULT, data.data());
  H5Dwrite(l, label_type, H5S_ALL, H5S_ALL, H5P_DEFAULT, label.data());
  H5Dclose(d);
  H5Dclose(l);
  H5Sclose(ds);
  H5Sclose(ls);
  H5Fclose(f);
}

// A block file in HDF5's oldest format, as PointNet's are (headers without checksums): data
// contiguous, label chunked as one [n,p] chunk with a Fletcher-32 checksum (and gzip if asked).
void write_old_format_file(const std::string& path, hsize_t n, hsize_t p, bool gzip) {
  const hid_t f = H5Fcreate(path.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT);
  const hsize_t dd[3] = {n, p, 9}, ld[2] = {n, p};
  const hid_t ds = H5Screate_simple(3, dd, nullptr), ls = H5Screate_simple(2, ld, nullptr);
  const hid_t plist = H5Pcreate(H5P_DATASET_CREATE);
  H5Pset_chunk(plist, 2, ld);
  if (gzip) H5Pset_deflate(plist, 6);
  H5Pset_fletcher32(plist);
  const hid_t d = H5Dcreate2(f, "data", H5T_NATIVE_FLOAT, ds, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
  const hid_t l = H5Dcreate2(f, "label", H5T_NATIVE_UINT8, ls, H5P_DEFAULT, plist, H5P_DEFAULT);
  const std::vector<float> data(n * p * 9, 0.5f);
  const std::vector<uint8_t> label(n * p, 2);
  H5Dwrite(d, H5T_NATIVE_FLOAT, H5S_ALL, H5S_ALL, H5P_DEFAULT, data.data());
  H5Dwrite(l, H5T_NATIVE_UINT8, H5S_ALL, H5S_ALL, H5P_DEFAULT, label.data());
  for (hid_t id : {d, l}) H5Dclose(id);
  for (hid_t id : {ds, ls}) H5Sclose(id);
  H5Pclose(plist);
  H5Fclose(f);
}

std::string le32(uint32_t v) { return std::string(reinterpret_cast<const char*>(&v), 4); }

}  // namespace

TEST_F(BlockStore, RoundTripsEveryField) {
  const double ext[3] = {3.1, 2.2, 2.5}, origin[3] = {0, 0, 0};
  const Room room = fixtures::random_room("Area_5_office_9", 2500, ext, origin, 13, 2);
  BlockOptions o;
  o.points = 200;
  o.features = FeatureMode::kBlockNormalized;
  const BlockSet blocks = make_blocks(room, o);
  ASSERT_GT(blocks.size(), 2);
  for (int level : {0, 1}) {
    const std::string p = path("blocks" + std::to_string(level) + ".h5");
    save_blocks(p, blocks, {level});
    expect_equal(load_blocks(p), blocks);
  }
  BlockSet empty;
  empty.points = 16;
  empty.room_names = {"a"};
  save_blocks(path("empty.h5"), empty);
  const BlockSet e = load_blocks(path("empty.h5"));
  EXPECT_EQ(e.size(), 0);
  EXPECT_EQ(e.points, 16);
}

TEST_F(BlockStore, ReadsPointNetFiles) {
  const hsize_t n = 3, p = 5;
  std::vector<float> data(n * p * 9);
  for (size_t i = 0; i < data.size(); ++i) data[i] = float(i) * 0.5f;
  std::vector<uint8_t> label8(n * p);
  std::vector<int32_t> label32(n * p);
  for (size_t i = 0; i < label8.size(); ++i) label8[i] = uint8_t(i % 13), label32[i] = int32_t(i % 13);
  write_pointnet_file(path("ply_data_all_0.h5"), data, label8, n, p, H5T_NATIVE_UINT8);
  write_pointnet_file(path("ply_data_all_1.h5"), data, label32, n, p, H5T_STD_I32LE);
  for (const char* name : {"ply_data_all_0.h5", "ply_data_all_1.h5"}) {
    const BlockSet b = load_blocks(path(name));
    EXPECT_EQ(b.size(), 3);
    EXPECT_EQ(b.points, 5);
    EXPECT_EQ(b.data, data);
    EXPECT_EQ(b.label, label8);
    EXPECT_EQ(b.room, (std::vector<int32_t>{-1, -1, -1}));
    EXPECT_TRUE(b.point_index.empty());
    EXPECT_EQ(b.with_replacement, (std::vector<uint8_t>(3, 0)));
    EXPECT_EQ(b.block_size, 0.0) << "unknown";
  }
  const BlockSet both = load_blocks_many({path("ply_data_all_0.h5"), path("ply_data_all_1.h5")});
  EXPECT_EQ(both.size(), 6);
  label32[4] = -1;
  write_pointnet_file(path("neg.h5"), data, label32, n, p, H5T_STD_I32LE);
  EXPECT_THAT([&] { load_blocks(path("neg.h5")); }, ThrowsMessage<Error>(HasSubstr("block 0 point 4")));
}

TEST_F(BlockStore, AppendsFilesRemappingRooms) {
  BlockSet a = fixtures::synthetic_blocks(4, 8, 13, 1), b = fixtures::synthetic_blocks(3, 8, 13, 2);
  b.room_names = {"Area_6_x", "Area_1_room_0", "Area_6_y", "Area_6_z"};
  save_blocks(path("a.h5"), a);
  save_blocks(path("b.h5"), b);
  const BlockSet all = load_blocks_many({path("a.h5"), path("b.h5")});
  ASSERT_EQ(all.size(), 7);
  for (int64_t k = 0; k < 3; ++k) {
    EXPECT_EQ(all.room_names[size_t(all.room[size_t(4 + k)])], b.room_names[size_t(b.room[size_t(k)])]);
  }
  BlockSet other = fixtures::synthetic_blocks(2, 16, 13, 3);
  save_blocks(path("c.h5"), other);
  EXPECT_THAT(
      [&] {
        load_blocks_many({path("a.h5"), path("c.h5")});
      },
      ThrowsMessage<Error>(HasSubstr("c.h5: append_blocks: expected blocks of 8 points, got 16")));
}

TEST_F(BlockStore, BadFilesSayWhatAndWhere) {
  EXPECT_THAT([&] { load_blocks(path("missing.h5")); }, ThrowsMessage<Error>(HasSubstr("no such file")));
  write_file_atomic(path("text.h5"), std::string("x y z\n1 2 3\n"));
  EXPECT_THAT([&] { load_blocks(path("text.h5")); },
              ThrowsMessage<Error>(HasSubstr(path("text.h5") + ": expected an HDF5 file")));

  const hsize_t n = 2, p = 4;
  std::vector<float> data6(n * p * 6, 1.0f), data9(n * p * 9, 1.0f);
  std::vector<uint8_t> label(n * p, 1);
  write_pointnet_file(path("six.h5"), data6, label, n, p, H5T_NATIVE_UINT8, 6);
  EXPECT_THAT([&] { load_blocks(path("six.h5")); },
              ThrowsMessage<Error>(HasSubstr("expected dataset 'data' of shape [B,P,9], got [2,4,6]")));
  std::vector<float> flabel(n * p, 1.0f);
  write_pointnet_file(path("float_label.h5"), data9, flabel, n, p, H5T_NATIVE_FLOAT);
  EXPECT_THAT([&] { load_blocks(path("float_label.h5")); },
              ThrowsMessage<Error>(HasSubstr("expected dataset 'label' of integers, got float32")));
  {
    const hid_t f = H5Fcreate(path("nolabel.h5").c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT);
    const hsize_t dd[3] = {n, p, 9};
    const hid_t s = H5Screate_simple(3, dd, nullptr);
    const hid_t d = H5Dcreate2(f, "data", H5T_NATIVE_FLOAT, s, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
    H5Dwrite(d, H5T_NATIVE_FLOAT, H5S_ALL, H5S_ALL, H5P_DEFAULT, data9.data());
    H5Dclose(d);
    H5Sclose(s);
    H5Fclose(f);
  }
  EXPECT_THAT([&] { load_blocks(path("nolabel.h5")); },
              ThrowsMessage<Error>(HasSubstr("expected a dataset 'label' (uint8 [B,P]), found none")));

  // Truncated: the first half of a real block file.
  const BlockSet blocks = fixtures::synthetic_blocks(50, 64, 13, 4);
  save_blocks(path("full.h5"), blocks, {0});
  const std::string bytes = read_file(path("full.h5"));
  write_file_atomic(path("cut.h5"), bytes.substr(0, bytes.size() / 2));
  EXPECT_THAT([&] { load_blocks(path("cut.h5")); },
              ThrowsMessage<Error>(HasSubstr(path("cut.h5") + ": could not open")));
  // Flipped bytes in the middle (the features): caught by the chunk checksums.
  std::string flipped = bytes;
  for (size_t i = bytes.size() / 2; i < bytes.size() / 2 + 16; ++i) flipped[i] = char(flipped[i] ^ 0x5a);
  write_file_atomic(path("flipped.h5"), flipped);
  EXPECT_THAT([&] { load_blocks(path("flipped.h5")); }, ThrowsMessage<Error>(HasSubstr("checksum")));
}

TEST_F(BlockStore, ChunksLargerThanTheDatasetAreRefusedBeforeReading) {
  // Found by fuzz/block_store_fuzz: two bytes of the label's chunk shape changed made HDF5's
  // H5Dread copy from outside its buffers (SEGV in H5VM_memcpyvv) instead of failing. A file in
  // HDF5's oldest format (as PointNet's are), whose headers carry no checksum.
  const hsize_t n = 5, p = 3;
  write_old_format_file(path("old.h5"), n, p, false);
  ASSERT_EQ(load_blocks(path("old.h5")).label, std::vector<uint8_t>(n * p, 2));
  // The label's layout message: chunk shape [5,3] and 1 byte per value, as 32-bit words.
  const std::string chunk = le32(5) + le32(3) + le32(1);
  std::string bytes = read_file(path("old.h5"));
  const size_t at = bytes.find(chunk);
  ASSERT_NE(at, std::string::npos);
  ASSERT_EQ(bytes.find(chunk, at + 1), std::string::npos) << "the chunk shape is not unique";
  bytes.replace(at + 4, 4, le32(3 << 16));  // [5,3] → [5,196608], as the fuzzer's input had it
  write_file_atomic(path("old_chunk.h5"), bytes);
  EXPECT_THAT([&] { load_blocks(path("old_chunk.h5")); },
              ThrowsMessage<Error>(HasSubstr(path("old_chunk.h5") +
                                             ": dataset label: expected chunks within its "
                                             "shape [5,3], got chunks [5,196608]; the file is corrupt")));
}

TEST_F(BlockStore, HiddenFilterPipelineIsRefusedNotReadRaw) {
  // Found by fuzz/block_store_fuzz: one byte turned the label's filter pipeline message into an
  // unknown message type, which HDF5 skips; it then copied a whole chunk out of the smaller
  // gzipped bytes (heap overflow in H5VM_memcpyvv).
  write_old_format_file(path("gz.h5"), 50, 30, true);
  ASSERT_EQ(load_blocks(path("gz.h5")).label, std::vector<uint8_t>(50 * 30, 2));
  std::string bytes = read_file(path("gz.h5"));
  // The message header: type 11 (filter pipeline) as 16 bits, its size, flags 1 (constant),
  // then the pipeline's version 1 and its 2 filters.
  size_t at = std::string::npos;
  for (size_t i = 0; i + 10 < bytes.size(); ++i) {
    if (bytes.compare(i, 2, std::string("\x0b\x00", 2)) == 0 && bytes[i + 4] == 1 && bytes[i + 8] == 1 &&
        bytes[i + 9] == 2) {
      ASSERT_EQ(at, std::string::npos) << "two filter pipeline messages";
      at = i;
    }
  }
  ASSERT_NE(at, std::string::npos);
  bytes[at + 1] = 4;  // type 0x040b: unknown, skipped
  write_file_atomic(path("hidden.h5"), bytes);
  EXPECT_THAT([&] { load_blocks(path("hidden.h5")); },
              ThrowsMessage<Error>(HasSubstr(path("hidden.h5") + ": dataset label: the unfiltered chunk at [0,0] "
                                                                 "stores ")));
  EXPECT_THAT([&] { load_blocks(path("hidden.h5")); },
              ThrowsMessage<Error>(HasSubstr("bytes, expected 1500; the file is corrupt")));
}

TEST_F(BlockStore, ClaimedShapeBeyondTheStoredDataIsRefusedBeforeAllocating) {
  // A 100000 x 4096 x 9 'data' header over a few KB of file (contiguous storage never written):
  // 14.7 GB to allocate and zero before the read could fail.
  {
    const hid_t f = H5Fcreate(path("huge.h5").c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT);
    const hsize_t dims[3] = {100000, 4096, 9};
    const hid_t s = H5Screate_simple(3, dims, nullptr);
    const hid_t d = H5Dcreate2(f, "data", H5T_NATIVE_FLOAT, s, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
    H5Dclose(d);
    H5Sclose(s);
    H5Fclose(f);
  }
  EXPECT_LT(fs::file_size(path("huge.h5")), 100000u);
  EXPECT_THAT([&] { load_blocks(path("huge.h5")); },
              ThrowsMessage<Error>(HasSubstr(path("huge.h5") + ": dataset data claims 3686400000 elements (14745600000 "
                                                               "bytes) but the file stores 0 bytes of it")));
}

TEST_F(BlockStore, EveryCorruptedByteOfAWrittenFileIsRefusedOrHarmless) {
  // The fuzzer's HDF5 crashes came from corrupted metadata of files in HDF5's oldest format;
  // ours checksum it. Each byte of a small block file flipped in turn: an Error, or (bytes HDF5
  // never reads, such as padding) the same blocks. Never a crash or other blocks.
  const BlockSet blocks = fixtures::synthetic_blocks(3, 4, 13, 7);
  save_blocks(path("b.h5"), blocks);
  const std::string bytes = read_file(path("b.h5"));
  int refused = 0;
  for (size_t i = 0; i < bytes.size(); ++i) {
    std::string bad = bytes;
    bad[i] = static_cast<char>(bad[i] ^ 0x41);
    // A new file each time: rewriting one in place makes ext4 flush it on close (1.5 ms each).
    fs::remove(path("bad.h5"));
    std::ofstream(path("bad.h5"), std::ios::binary) << bad;
    try {
      const BlockSet got = load_blocks(path("bad.h5"));
      ASSERT_EQ(got.data, blocks.data) << "byte " << i;
      ASSERT_EQ(got.label, blocks.label) << "byte " << i;
      ASSERT_EQ(got.room_names, blocks.room_names) << "byte " << i;
    } catch (const Error& e) {
      ASSERT_EQ(std::string(e.what()).rfind(path("bad.h5") + ": ", 0), 0u) << e.what();
      ++refused;
    }
  }
  EXPECT_GT(refused, static_cast<int>(bytes.size() / 2));
}

TEST_F(BlockStore, FailedSaveKeepsThePreviousFile) {
  const BlockSet good = fixtures::synthetic_blocks(3, 8, 13, 1);
  save_blocks(path("b.h5"), good);
  BlockSet bad = good;
  bad.data.pop_back();
  EXPECT_THAT([&] { save_blocks(path("b.h5"), bad); }, ThrowsMessage<Error>(HasSubstr("expected data of")));
  bad = good;
  bad.room[1] = 9;
  EXPECT_THAT([&] { save_blocks(path("b.h5"), bad); }, ThrowsMessage<Error>(HasSubstr("block 1")));
  expect_equal(load_blocks(path("b.h5")), good);
  for (const auto& e : fs::directory_iterator(dir_)) {
    EXPECT_EQ(e.path().filename().string().find(".tmp"), std::string::npos) << "no temp files left";
  }
}

TEST_F(BlockStore, ReadsVariableLengthRoomNames) {
  // h5py writes str lists as variable-length strings.
  const BlockSet b = fixtures::synthetic_blocks(4, 8, 13, 1);
  save_blocks(path("v.h5"), b);
  {
    const hid_t f = H5Fopen(path("v.h5").c_str(), H5F_ACC_RDWR, H5P_DEFAULT);
    H5Ldelete(f, "room_names", H5P_DEFAULT);
    const hid_t t = H5Tcopy(H5T_C_S1);
    H5Tset_size(t, H5T_VARIABLE);
    const hsize_t dims[1] = {b.room_names.size()};
    const hid_t s = H5Screate_simple(1, dims, nullptr);
    const hid_t d = H5Dcreate2(f, "room_names", t, s, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
    std::vector<const char*> ptrs;
    for (const auto& n : b.room_names) ptrs.push_back(n.c_str());
    H5Dwrite(d, t, H5S_ALL, H5S_ALL, H5P_DEFAULT, ptrs.data());
    H5Dclose(d);
    H5Sclose(s);
    H5Tclose(t);
    H5Fclose(f);
  }
  EXPECT_EQ(load_blocks(path("v.h5")).room_names, b.room_names);
}
