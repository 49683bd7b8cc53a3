#include "pointmaml/io/npy.h"

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <memory>

#include "pointmaml/core/atomic_file.h"
#include "pointmaml/core/check.h"
#include "pointmaml/core/log.h"

namespace fs = std::filesystem;

namespace pointmaml {
namespace {

const char kMagic[] = "\x93NUMPY";
constexpr size_t kMagicLen = 6;

std::string shape_text(const std::vector<int64_t>& shape) {
  std::string s = "(";
  for (size_t i = 0; i < shape.size(); ++i) s += (i ? ", " : "") + std::to_string(shape[i]);
  if (shape.size() == 1) s += ",";
  return s + ")";
}

// The header is a Python dict literal: {'descr': '<f4', 'fortran_order': False, 'shape': (3, 7), }
class HeaderParser {
 public:
  HeaderParser(const std::string& text, const std::string& path) : s_(text), path_(path) {}

  void parse(std::string* descr, bool* fortran, std::vector<int64_t>* shape) {
    bool have_descr = false, have_fortran = false, have_shape = false;
    skip();
    expect('{');
    for (;;) {
      skip();
      if (peek() == '}') break;
      const std::string key = string_literal();
      skip();
      expect(':');
      skip();
      if (key == "descr") {
        if (peek() == '[')
          fail(cat(path_, ": expected a plain numeric dtype, got a structured dtype; save a plain array"));
        *descr = string_literal();
        have_descr = true;
      } else if (key == "fortran_order") {
        *fortran = boolean();
        have_fortran = true;
      } else if (key == "shape") {
        *shape = tuple();
        have_shape = true;
      } else {
        fail(cat(path_, ": expected the .npy header keys descr, fortran_order, shape, got '", key, "'"));
      }
      skip();
      if (peek() == ',') ++i_;
    }
    PM_CHECK(have_descr && have_fortran && have_shape, path_,
             ": expected a .npy header with descr, fortran_order and shape, got '", s_, "'");
  }

 private:
  char peek() const { return i_ < s_.size() ? s_[i_] : '\0'; }
  void skip() {
    while (i_ < s_.size() && std::isspace(static_cast<unsigned char>(s_[i_]))) ++i_;
  }
  [[noreturn]] void bad(const std::string& what) const {
    fail(cat(path_, ": expected ", what, " at byte ", i_, " of the .npy header, got '", s_.substr(i_, 20), "'"));
  }
  void expect(char c) {
    if (peek() != c) bad(cat("'", c, "'"));
    ++i_;
  }
  std::string string_literal() {
    const char q = peek();
    if (q != '\'' && q != '"') bad("a quoted string");
    const size_t end = s_.find(q, i_ + 1);
    if (end == std::string::npos) bad("a closing quote");
    std::string out = s_.substr(i_ + 1, end - i_ - 1);
    i_ = end + 1;
    return out;
  }
  bool boolean() {
    if (s_.compare(i_, 4, "True") == 0) return i_ += 4, true;
    if (s_.compare(i_, 5, "False") == 0) return i_ += 5, false;
    bad("True or False");
  }
  std::vector<int64_t> tuple() {
    std::vector<int64_t> out;
    expect('(');
    for (;;) {
      skip();
      if (peek() == ')') break;
      if (!std::isdigit(static_cast<unsigned char>(peek()))) bad("a non-negative dimension");
      int64_t v = 0;
      while (std::isdigit(static_cast<unsigned char>(peek()))) {
        PM_CHECK(v <= (std::numeric_limits<int64_t>::max() - 9) / 10, path_,
                 ": expected a dimension that fits 64 bits");
        v = v * 10 + (s_[i_++] - '0');
      }
      // Python 2 numpy wrote longs as 3L.
      if (peek() == 'L') ++i_;
      out.push_back(v);
      skip();
      if (peek() == ',') {
        ++i_;
      } else if (peek() != ')') {
        bad("',' or ')' in the shape");
      }
    }
    ++i_;
    return out;
  }

  const std::string& s_;
  const std::string& path_;
  size_t i_ = 0;
};

// Normalises numpy's descr ('<u1' and '|u1' are the same); Error for what we do not read.
std::string normalise_dtype(const std::string& descr, const std::string& path) {
  PM_CHECK(descr.size() >= 3, path, ": expected a dtype like '<f4', got '", descr, "'");
  char order = descr[0];
  const std::string kind = descr.substr(1);
  static const char* const kKinds[] = {"f4", "f8", "u1", "u2", "u4", "u8", "i1", "i2", "i4", "i8", "b1"};
  const bool known = std::find(std::begin(kKinds), std::end(kKinds), kind) != std::end(kKinds);
  PM_CHECK(known, path, ": expected a dtype among <f4 <f8 |u1 |i1 <u2 <i2 <u4 <i4 <u8 <i8 |b1, got '", descr,
           "'; convert with arr.astype('<f4')");
  const bool single = kind.back() == '1';
  if (single) return "|" + kind;
  if (order == '=') order = '<';  // native order; this reader only builds on little-endian hosts
  PM_CHECK(order == '<', path, ": expected a little-endian dtype ('<", kind, "'), got '", descr,
           "'; convert with arr.astype('<", kind, "')");
  return "<" + kind;
}

std::string make_header(const std::string& dtype, const std::vector<int64_t>& shape) {
  std::string dict = cat("{'descr': '", dtype, "', 'fortran_order': False, 'shape': ", shape_text(shape), ", }");
  // numpy pads the whole preamble to a multiple of 64 bytes, ending the header with '\n'.
  for (int version = 1; version <= 2; ++version) {
    const size_t pre = kMagicLen + 2 + (version == 1 ? 2 : 4);
    const size_t total = (pre + dict.size() + 1 + 63) / 64 * 64;
    const size_t len = total - pre;
    if (version == 1 && len > 65535) continue;
    std::string h(kMagic, kMagicLen);
    h += static_cast<char>(version);
    h += '\0';
    for (int b = 0; b < (version == 1 ? 2 : 4); ++b) h += static_cast<char>((len >> (8 * b)) & 0xff);
    h += dict;
    h.append(len - dict.size() - 1, ' ');
    h += '\n';
    return h;
  }
  fail("write_npy: header too long");
}

bool is_little_endian() {
  const uint16_t one = 1;
  uint8_t first;
  std::memcpy(&first, &one, 1);
  return first == 1;
}

}  // namespace

int npy_itemsize(const std::string& dtype) {
  const std::string d = normalise_dtype(dtype, "dtype");
  return d.back() - '0';
}

int64_t NpyArray::size() const {
  int64_t n = 1;
  for (auto d : shape) n *= d;
  return n;
}

int NpyArray::itemsize() const { return npy_itemsize(dtype); }

namespace {

NpyArray read_npy_impl(const std::string& path, bool with_data) {
  std::error_code ec;
  PM_CHECK(fs::exists(path, ec), path, ": no such file");
  PM_CHECK(!fs::is_directory(path, ec), path, ": expected a .npy file, got a directory");
  PM_CHECK(is_little_endian(), path, ": this build reads .npy only on little-endian machines");
  const uint64_t file_size = fs::file_size(path, ec);
  PM_CHECK(!ec, path, ": could not get the file size (", ec.message(), ")");
  std::ifstream in(path, std::ios::binary);
  PM_CHECK(in.good(), path, ": could not open (", std::strerror(errno), ")");

  char pre[12] = {};
  in.read(pre, 10);
  PM_CHECK(in.gcount() == 10 && std::memcmp(pre, kMagic, kMagicLen) == 0, path,
           ": expected a .npy file (starting with \\x93NUMPY), got ",
           file_size < 10 ? cat("a file of ", file_size, " bytes") : std::string("other data"));
  const int major = static_cast<unsigned char>(pre[6]);
  PM_CHECK(major >= 1 && major <= 3, path, ": expected .npy format version 1, 2 or 3, got ", major);
  uint64_t header_len =
      static_cast<unsigned char>(pre[8]) | (static_cast<unsigned>(static_cast<unsigned char>(pre[9])) << 8);
  size_t preamble = 10;
  if (major >= 2) {
    in.read(pre + 10, 2);
    PM_CHECK(in.gcount() == 2, path, ": truncated .npy header");
    header_len |= (static_cast<uint64_t>(static_cast<unsigned char>(pre[10])) << 16) |
                  (static_cast<uint64_t>(static_cast<unsigned char>(pre[11])) << 24);
    preamble = 12;
  }
  PM_CHECK(preamble + header_len <= file_size, path, ": expected a header of ", header_len,
           " bytes, got a file of only ", file_size, " bytes (truncated)");
  std::string header(header_len, '\0');
  in.read(&header[0], static_cast<std::streamsize>(header_len));
  PM_CHECK(static_cast<uint64_t>(in.gcount()) == header_len, path, ": truncated .npy header");

  NpyArray a;
  std::string descr;
  bool fortran = false;
  HeaderParser(header, path).parse(&descr, &fortran, &a.shape);
  a.dtype = normalise_dtype(descr, path);
  PM_CHECK(!fortran, path, ": expected C order (fortran_order False), got a Fortran-ordered array; save ",
           "np.ascontiguousarray(arr)");
  const uint64_t item = static_cast<uint64_t>(a.dtype.back() - '0');
  const uint64_t data_size = file_size - preamble - header_len;
  uint64_t count = 1, need = 0;
  bool overflow = false;
  for (auto d : a.shape) overflow |= __builtin_mul_overflow(count, static_cast<uint64_t>(d), &count);
  overflow |= __builtin_mul_overflow(count, item, &need);
  if (std::find(a.shape.begin(), a.shape.end(), 0) != a.shape.end()) overflow = false, need = 0;
  PM_CHECK(!overflow && need == data_size, path, ": the header says shape ", shape_text(a.shape), " of ", a.dtype,
           overflow ? std::string(" (more bytes than 64 bits count)") : cat(" = ", need, " bytes"),
           ", but the file holds ", data_size, " bytes of data (truncated, or a lying header)");
  if (!with_data) return a;
  a.bytes.resize(static_cast<size_t>(data_size));
  if (data_size > 0) in.read(a.bytes.data(), static_cast<std::streamsize>(data_size));
  PM_CHECK(static_cast<uint64_t>(in.gcount()) == data_size || data_size == 0, path, ": read failed after ", in.gcount(),
           " of ", data_size, " data bytes");
  return a;
}

}  // namespace

NpyArray read_npy(const std::string& path) { return read_npy_impl(path, true); }
NpyArray read_npy_header(const std::string& path) { return read_npy_impl(path, false); }

void write_npy(const std::string& path, const std::string& dtype, const std::vector<int64_t>& shape, const void* data) {
  const std::string d = normalise_dtype(dtype, path);
  uint64_t count = 1;
  for (auto s : shape) {
    PM_CHECK(s >= 0, path, ": expected non-negative dimensions, got shape ", shape_text(shape));
    count *= static_cast<uint64_t>(s);
  }
  const uint64_t bytes = count * static_cast<uint64_t>(d.back() - '0');
  PM_CHECK(data != nullptr || bytes == 0, path, ": no data to write");
  const std::string header = make_header(d, shape);
  write_file_atomic(path, [&](std::ostream& out) {
    out.write(header.data(), static_cast<std::streamsize>(header.size()));
    if (bytes > 0) out.write(static_cast<const char*>(data), static_cast<std::streamsize>(bytes));
  });
}

namespace {

template <typename T>
Room cloud_from(const NpyArray& a, const std::string& path, NpyCloudReport* report) {
  const int64_t n = a.shape[0];
  const int cols = static_cast<int>(a.shape[1]);
  const T* v = reinterpret_cast<const T*>(a.bytes.data());
  Room room;
  room.name = fs::path(path).stem().string();
  room.xyz.reserve(static_cast<size_t>(n) * 3);
  if (cols >= 6) room.rgb.reserve(static_cast<size_t>(n) * 3);
  if (cols == 7) room.label.reserve(static_cast<size_t>(n));
  int64_t dropped = 0;
  for (int64_t i = 0; i < n; ++i) {
    T row[7];
    std::memcpy(row, v + i * cols, sizeof(T) * static_cast<size_t>(cols));  // bytes may be unaligned
    if (!std::isfinite(row[0]) || !std::isfinite(row[1]) || !std::isfinite(row[2])) {
      ++dropped;
      continue;
    }
    for (int c = 0; c < 3; ++c) room.xyz.push_back(static_cast<float>(row[c]));
    if (cols >= 6) {
      for (int c = 3; c < 6; ++c) {
        PM_CHECK(row[c] >= 0 && row[c] <= 255, path, ": row ", i, ": expected rgb in 0..255, got ", row[c],
                 "; colours in 0..1 must be multiplied by 255");
        room.rgb.push_back(static_cast<uint8_t>(row[c] + T(0.5)));
      }
    }
    if (cols == 7) {
      const T l = row[6];
      PM_CHECK(l >= 0 && l == std::floor(l) && l <= T(std::numeric_limits<int32_t>::max()), path, ": row ", i,
               ": expected a label that is an integer >= 0, got ", l);
      room.label.push_back(static_cast<int32_t>(l));
    }
  }
  if (dropped > 0) log::warn("{}: dropped {} of {} rows with NaN or Inf xyz", path, dropped, n);
  PM_CHECK(room.size() > 0, path, ": expected at least one point with finite xyz, got ",
           n == 0 ? std::string("an empty array") : cat(n, " rows all NaN/Inf"));
  if (report) report->dropped_non_finite += dropped;
  return room;
}

}  // namespace

Room read_npy_cloud(const std::string& path, NpyCloudReport* report) {
  const NpyArray a = read_npy(path);
  PM_CHECK(a.shape.size() == 2 && (a.shape[1] == 3 || a.shape[1] == 6 || a.shape[1] == 7), path,
           ": expected a point cloud of shape [N,3] (xyz), [N,6] (xyz rgb) or [N,7] (xyz rgb label), got ",
           shape_text(a.shape));
  if (a.dtype == "<f4") return cloud_from<float>(a, path, report);
  if (a.dtype == "<f8") return cloud_from<double>(a, path, report);
  fail(cat(path, ": expected a float32 or float64 point cloud, got dtype ", a.dtype,
           "; convert with arr.astype('<f4')"));
}

void write_npy_cloud(const std::string& path, const Room& room, BackgroundCommits* commits) {
  const int64_t n = room.size();
  PM_CHECK(room.xyz.size() % 3 == 0, path, ": expected xyz of [P,3] floats, got ", room.xyz.size(), " values");
  PM_CHECK(room.rgb.empty() || room.rgb.size() == room.xyz.size(), path, ": expected rgb of [", n, ",3], got ",
           room.rgb.size(), " values");
  PM_CHECK(room.label.empty() || static_cast<int64_t>(room.label.size()) == n, path, ": expected ", n, " labels, got ",
           room.label.size());
  const int cols = room.has_label() ? 7 : room.has_rgb() ? 6 : 3;
  if (room.has_label() && !room.has_rgb())
    log::warn("{}: the cloud has labels but no colour; written as [P,7] with rgb 0", path);
  const bool rgb = room.has_rgb();
  // Every value of a row is written (rgb 0 where the cloud has none).
  write_npy_rows(
      path, n, cols,
      [&](int64_t first, int64_t count, float* out) {
        for (int64_t i = first; i < first + count; ++i) {
          float* row = out + (i - first) * cols;
          const size_t k = static_cast<size_t>(i);
          row[0] = room.xyz[3 * k];
          row[1] = room.xyz[3 * k + 1];
          row[2] = room.xyz[3 * k + 2];
          if (cols >= 6)
            for (int c = 0; c < 3; ++c) row[3 + c] = rgb ? room.rgb[3 * k + static_cast<size_t>(c)] : 0.0f;
          if (cols == 7) row[6] = static_cast<float>(room.label[k]);
        }
      },
      commits);
}

void write_npy_rows(const std::string& path, int64_t rows, int cols,
                    const std::function<void(int64_t, int64_t, float*)>& fill, BackgroundCommits* commits) {
  PM_CHECK(rows >= 0 && cols > 0, path, ": expected a [rows, cols] array, got [", rows, ", ", cols, "]");
  const std::string header = make_header("<f4", {rows, cols});
  const auto write = [&](std::ostream& out) {
    out.write(header.data(), static_cast<std::streamsize>(header.size()));
    // In slices, so that a 10^7-point room needs no second copy in memory, each small enough to
    // stay in the L2 cache between fill and the write's copy (8192 rows of 7: 229 KB; 64k rows made
    // `prepare` 10% slower); fill writes every value of a slice, so it is not cleared first.
    const int64_t kSlice = 1 << 13;
    const std::unique_ptr<float[]> buf(new float[static_cast<size_t>(std::min(rows, kSlice) * cols)]);
    for (int64_t b = 0; b < rows; b += kSlice) {
      const int64_t count = std::min(rows - b, kSlice);
      fill(b, count, buf.get());
      out.write(reinterpret_cast<const char*>(buf.get()), static_cast<std::streamsize>(count * cols * sizeof(float)));
    }
  };
  if (commits != nullptr)
    commits->write(path, write);
  else
    write_file_atomic(path, write);
}

}  // namespace pointmaml
