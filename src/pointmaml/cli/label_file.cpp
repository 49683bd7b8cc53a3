#include "pointmaml/cli/label_file.h"

#include <cmath>
#include <cstring>
#include <sstream>

#include "pointmaml/core/atomic_file.h"
#include "pointmaml/core/check.h"
#include "pointmaml/io/cloud_io.h"
#include "pointmaml/io/npy.h"

namespace pointmaml::cli {
namespace {
bool ends_with(const std::string& s, const std::string& e) {
  return s.size() >= e.size() && s.compare(s.size() - e.size(), e.size(), e) == 0;
}
}  // namespace

std::vector<int64_t> read_labels(const std::string& path) {
  std::vector<int64_t> out;
  if (ends_with(path, ".npy") && read_npy_header(path).shape.size() == 2 && read_npy_header(path).shape[1] != 1) {
    // [N, 7] room (x y z r g b label): its labels.
    const Room r = read_cloud(path);
    PM_CHECK(r.has_label(), path, ": expected per-point labels, got a cloud without labels");
    return std::vector<int64_t>(r.label.begin(), r.label.end());
  }
  if (ends_with(path, ".npy")) {
    const NpyArray a = read_npy(path);
    int64_t n = 1;
    for (auto s : a.shape) n *= s;
    PM_CHECK(a.shape.size() == 1 || (a.shape.size() == 2 && a.shape[1] == 1), path,
             ": expected labels of shape [N], got ", a.shape.size(), " dimensions");
    out.resize(static_cast<size_t>(n));
    for (int64_t i = 0; i < n; ++i) {
      double v = 0;
      const char* p = a.bytes.data() + i * npy_itemsize(a.dtype);
      if (a.dtype == "<i8") {
        int64_t x;
        std::memcpy(&x, p, 8);
        v = static_cast<double>(x);
      } else if (a.dtype == "<i4") {
        int32_t x;
        std::memcpy(&x, p, 4);
        v = x;
      } else if (a.dtype == "|u1") {
        v = static_cast<uint8_t>(*p);
      } else if (a.dtype == "<f4") {
        float x;
        std::memcpy(&x, p, 4);
        v = x;
      } else if (a.dtype == "<f8") {
        std::memcpy(&v, p, 8);
      } else
        fail(cat(path, ": expected integer or float labels (<i8, <i4, |u1, <f4, <f8), got dtype ", a.dtype));
      PM_CHECK(std::isfinite(v) && v == std::floor(v) && v >= 0, path, ": label ", i,
               ": expected a non-negative integer, got ", v);
      out[static_cast<size_t>(i)] = static_cast<int64_t>(v);
    }
    return out;
  }
  if (ends_with(path, ".txt") || ends_with(path, ".labels") || ends_with(path, ".label")) {
    std::istringstream in(read_file(path));
    std::string line;
    int64_t lineno = 0;
    bool cloud = false;
    while (std::getline(in, line)) {
      ++lineno;
      if (!line.empty() && line.back() == '\r') line.pop_back();
      if (line.empty()) continue;
      if (line.find_first_of(" ,\t") != std::string::npos) {
        cloud = true;  // several columns: a labelled point cloud
        break;
      }
      char* end = nullptr;
      const long long v = std::strtoll(line.c_str(), &end, 10);
      PM_CHECK(end != line.c_str() && *end == '\0' && v >= 0, path, ":", lineno,
               ": expected one non-negative integer label per line, got '", line.substr(0, 40), "'");
      out.push_back(v);
    }
    if (!cloud) return out;
    out.clear();
  }
  const Room r = read_cloud(path);
  PM_CHECK(r.has_label(), path,
           ": expected per-point labels (a label file, or a cloud with a label field), got a cloud without labels");
  out.assign(r.label.begin(), r.label.end());
  return out;
}

void write_labels(const std::string& path, const std::vector<int32_t>& labels) {
  if (ends_with(path, ".npy")) {
    write_npy(path, "<i4", {static_cast<int64_t>(labels.size())}, labels.data());
    return;
  }
  std::string s;
  s.reserve(labels.size() * 3);
  for (int32_t l : labels) {
    s += std::to_string(l);
    s += '\n';
  }
  write_file_atomic(path, s);
}

}  // namespace pointmaml::cli
