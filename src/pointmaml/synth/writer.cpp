#include "pointmaml/synth/writer.h"

#include <fcntl.h>
#include <unistd.h>

#include <array>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>

#include "pointmaml/core/check.h"

namespace pointmaml {
namespace {

char* put_uint(char* p, uint64_t v) {
  char tmp[24];
  int n = 0;
  do {
    tmp[n++] = static_cast<char>('0' + v % 10);
    v /= 10;
  } while (v != 0);
  while (n > 0) *p++ = tmp[--n];
  return p;
}

// Millimetres as "-12.345"; never "-0.000".
char* put_mm(char* p, float v) {
  int64_t m = std::llround(static_cast<double>(v) * 1000.0);
  if (m < 0) {
    *p++ = '-';
    m = -m;
  }
  p = put_uint(p, static_cast<uint64_t>(m / 1000));
  const int frac = static_cast<int>(m % 1000);
  *p++ = '.';
  *p++ = static_cast<char>('0' + frac / 100);
  *p++ = static_cast<char>('0' + frac / 10 % 10);
  *p++ = static_cast<char>('0' + frac % 10);
  return p;
}

}  // namespace

void write_text_file(const std::string& path, const std::string& bytes) {
  const std::string tmp = path + ".tmp." + std::to_string(::getpid());
  const int fd = ::open(tmp.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  PM_CHECK(fd >= 0, path, ": could not open for writing (", std::strerror(errno),
           "); check that the folder exists and is writable");
  const char* p = bytes.data();
  size_t left = bytes.size();
  int error = 0;
  while (left > 0) {
    const ssize_t n = ::write(fd, p, left);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) {
      error = n < 0 ? errno : EIO;
      break;
    }
    p += n;
    left -= static_cast<size_t>(n);
  }
  if (::close(fd) != 0 && error == 0) error = errno;
  if (error == 0 && std::rename(tmp.c_str(), path.c_str()) != 0) error = errno;
  if (error != 0) {
    std::remove(tmp.c_str());
    fail(cat(path, ": write failed (", std::strerror(error), "); disk full or folder not writable?"));
  }
}

void sync_filesystem(const std::string& dir) {
  const int fd = ::open(dir.c_str(), O_RDONLY | O_CLOEXEC);
  PM_CHECK(fd >= 0, dir, ": could not open to flush it to disk (", std::strerror(errno), ")");
  const int rc = ::syncfs(fd);
  const int error = errno;
  ::close(fd);
  PM_CHECK(rc == 0, dir, ": flushing to disk failed (", std::strerror(error), ")");
}

void append_s3dis_lines(std::string& out, const Room& room, int64_t begin, int64_t end) {
  PM_CHECK(room.has_rgb(), "append_s3dis_lines: expected a room with colours, got ", room.name, " without");
  PM_CHECK(begin >= 0 && begin <= end && end <= room.size(),
           "append_s3dis_lines: expected 0 <= begin <= end <= ", room.size(), ", got [", begin, ", ", end, ")");
  // A line is at most 3 × 14 + 3 × 3 + 6 characters for coordinates under 10^9 m.
  constexpr size_t kMaxLine = 64;
  const size_t start = out.size();
  out.resize(start + static_cast<size_t>(end - begin) * kMaxLine);
  char* p = &out[start];
  for (int64_t i = begin; i < end; ++i) {
    const float* x = &room.xyz[static_cast<size_t>(i) * 3];
    const uint8_t* c = &room.rgb[static_cast<size_t>(i) * 3];
    PM_CHECK(std::isfinite(x[0]) && std::isfinite(x[1]) && std::isfinite(x[2]) && std::abs(x[0]) < 1e8f &&
                 std::abs(x[1]) < 1e8f && std::abs(x[2]) < 1e8f,
             "append_s3dis_lines: expected finite coordinates under 1e8 m, got point ", i, " of ", room.name);
    p = put_mm(p, x[0]);
    *p++ = ' ';
    p = put_mm(p, x[1]);
    *p++ = ' ';
    p = put_mm(p, x[2]);
    *p++ = ' ';
    p = put_uint(p, c[0]);
    *p++ = ' ';
    p = put_uint(p, c[1]);
    *p++ = ' ';
    p = put_uint(p, c[2]);
    *p++ = '\n';
  }
  out.resize(static_cast<size_t>(p - out.data()));
}

WrittenRoom write_s3dis_room(const std::string& area_dir, const std::string& room_name, const Room& room,
                             const std::vector<int32_t>& object, const std::vector<SynthObject>& objects) {
  PM_CHECK(static_cast<int64_t>(object.size()) == room.size(), "write_s3dis_room: expected one object id per point (",
           room.size(), "), got ", object.size());
  PM_CHECK(!room_name.empty() && room_name.find('/') == std::string::npos,
           "write_s3dis_room: expected a room name without '/', got '", room_name, "'");
  WrittenRoom written;
  const std::string room_dir = area_dir + "/" + room_name;
  std::error_code ec;
  std::filesystem::create_directories(room_dir + "/Annotations", ec);
  PM_CHECK(std::filesystem::is_directory(room_dir + "/Annotations", ec), room_dir,
           "/Annotations: could not create the folder (", ec.message(), ")");
  std::string all;
  all.reserve(static_cast<size_t>(room.size()) * 34);
  std::array<int, kSynthClasses> per_class{};
  std::string text;
  const int64_t n = room.size();
  std::vector<uint8_t> seen(objects.size(), 0);
  for (int64_t i = 0; i < n;) {
    const int32_t obj = object[static_cast<size_t>(i)];
    PM_CHECK(obj >= 0 && obj < static_cast<int32_t>(objects.size()), "write_s3dis_room: point ", i, " of ", room_name,
             " has object ", obj, ", expected 0..", objects.size() - 1);
    PM_CHECK(!seen[static_cast<size_t>(obj)], "write_s3dis_room: point ", i, " of ", room_name,
             " starts a second run of object ", obj, "; expected the points of each object together");
    seen[static_cast<size_t>(obj)] = 1;
    int64_t j = i;
    while (j < n && object[static_cast<size_t>(j)] == obj) ++j;
    const int label = objects[static_cast<size_t>(obj)].label;
    PM_CHECK(label >= 0 && label < kSynthClasses, "write_s3dis_room: expected a class index 0..12, got ", label);
    const std::string rel = room_name + "/Annotations/" + synth_class_names()[static_cast<size_t>(label)] + "_" +
                            std::to_string(++per_class[static_cast<size_t>(label)]) + ".txt";
    text.clear();
    append_s3dis_lines(text, room, i, j);
    write_text_file(area_dir + "/" + rel, text);
    written.files.push_back(rel);
    written.bytes += static_cast<int64_t>(text.size());
    all += text;
    i = j;
  }
  const std::string rel = room_name + "/" + room_name + ".txt";
  write_text_file(room_dir + "/" + room_name + ".txt", all);
  written.files.push_back(rel);
  written.bytes += static_cast<int64_t>(all.size());
  return written;
}

}  // namespace pointmaml
