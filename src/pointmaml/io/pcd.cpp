#include "pointmaml/io/pcd.h"

#include <fmt/format.h>
#include <lzf.h>

#include <algorithm>
#include <cfloat>
#include <charconv>
#include <cmath>
#include <cstring>
#include <iterator>
#include <limits>

#include "pointmaml/core/atomic_file.h"
#include "pointmaml/core/check.h"
#include "pointmaml/core/log.h"
#include "pointmaml/io/header_tokens.h"
#include "pointmaml/io/text_lines.h"

namespace pointmaml {
namespace {

enum class Data { kAscii, kBinary, kCompressed };

// LZF's best case: a back reference of 264 bytes in 3, so 88x; anything beyond is corruption.
constexpr int64_t kLzfMaxRatio = 90;

struct Field {
  std::string name;
  int size = 4;
  char type = 'F';  // F, U or I
  int64_t count = 1;
  size_t offset = 0;  // bytes from the start of a point (binary), or of the field's block (compressed)
  int64_t token = 0;  // index of its first value on an ascii line
  int64_t bytes() const { return size * count; }
};

struct Header {
  std::string version;
  std::vector<Field> fields;
  std::vector<std::string> sizes, types, counts;
  int64_t width = -1, height = 1, points = -1;
  Data data = Data::kBinary;
  std::string data_name;
  size_t body_offset = 0;
  int body_first_line = 0;
  int fields_line = 0;
  size_t stride = 0;                     // bytes per point
  int64_t tokens = 0;                    // values per ascii line
  std::vector<std::string> class_names;  // from a `# classes ...` comment
};

using header::class_names_comment;
using header::comment_class_names;
using header::quote;
using header::split_ws;

bool parse_int(const std::string& s, int64_t* out) {
  const auto r = std::from_chars(s.data(), s.data() + s.size(), *out);
  return r.ec == std::errc() && r.ptr == s.data() + s.size();
}

std::string join(const std::vector<std::string>& v) {
  std::string s;
  for (const auto& x : v) s += (s.empty() ? "" : " ") + x;
  return s;
}

// The header lines of SIZE, TYPE and COUNT (0: absent), for messages.
struct FieldLines {
  int size = 0, type = 0, count = 0;
};

// One keyword line (tok: its words) into h; true for DATA, the header's last line.
bool parse_keyword(const std::vector<std::string>& tok, const std::string& line, const std::string& where, int line_no,
                   Header& h, FieldLines& lines) {
  const std::string& key = tok[0];
  const std::vector<std::string> rest(tok.begin() + 1, tok.end());
  auto one_int = [&](int64_t* v, int64_t min) {
    PM_CHECK(rest.size() == 1 && parse_int(rest[0], v) && *v >= min, where, ": expected '", key, " <integer >= ", min,
             ">', got ", quote(line));
  };
  if (key == "VERSION") {
    PM_CHECK(rest.size() == 1, where, ": expected 'VERSION <v>', got ", quote(line));
    h.version = rest[0];
  } else if (key == "FIELDS" || key == "COLUMNS") {
    PM_CHECK(!rest.empty(), where, ": expected 'FIELDS <name>...', got ", quote(line));
    h.fields.clear();
    for (const auto& n : rest) h.fields.push_back(Field{n});
    h.fields_line = line_no;
  } else if (key == "SIZE") {
    h.sizes = rest;
    lines.size = line_no;
  } else if (key == "TYPE") {
    h.types = rest;
    lines.type = line_no;
  } else if (key == "COUNT") {
    h.counts = rest;
    lines.count = line_no;
  } else if (key == "WIDTH") {
    one_int(&h.width, 0);
  } else if (key == "HEIGHT") {
    one_int(&h.height, 0);
  } else if (key == "POINTS") {
    one_int(&h.points, 0);
  } else if (key == "VIEWPOINT") {
    PM_CHECK(rest.size() == 7, where, ": expected 'VIEWPOINT tx ty tz qw qx qy qz', got ", quote(line));
  } else if (key == "DATA") {
    PM_CHECK(rest.size() == 1 && (rest[0] == "ascii" || rest[0] == "binary" || rest[0] == "binary_compressed"), where,
             ": expected 'DATA ascii', 'DATA binary' or 'DATA binary_compressed', got ", quote(line));
    h.data = rest[0] == "ascii" ? Data::kAscii : rest[0] == "binary" ? Data::kBinary : Data::kCompressed;
    h.data_name = rest[0];
    return true;
  } else {
    fail(cat(where, ": expected a PCD header keyword (VERSION FIELDS SIZE TYPE COUNT WIDTH HEIGHT VIEWPOINT ",
             "POINTS DATA), got ", quote(line), "; is this a PCD file?"));
  }
  return false;
}

// The header's lines up to DATA into h, with where the body starts.
FieldLines parse_header_lines(const std::string& path, const std::string& data, Header& h) {
  FieldLines lines;
  size_t pos = 0;
  int line_no = 0;
  bool have_data = false;
  while (!have_data) {
    PM_CHECK(pos < data.size(), path, ": header line ", line_no + 1,
             ": expected a 'DATA ascii|binary|binary_compressed' line before the end of the file, "
             "got the end");
    size_t end = data.find('\n', pos);
    if (end == std::string::npos) end = data.size();
    std::string line = data.substr(pos, std::min<size_t>(end - pos, 1 << 16));
    ++line_no;
    pos = end + 1;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    const auto tok = split_ws(line);
    if (!tok.empty() && tok[0] == "#" && line.size() > 1) {
      if (auto names = comment_class_names(line.substr(line.find('#') + 1)); !names.empty())
        h.class_names = std::move(names);
    }
    if (tok.empty() || tok[0][0] == '#') continue;
    have_data = parse_keyword(tok, line, cat(path, ": header line ", line_no), line_no, h, lines);
  }
  h.body_offset = std::min(pos, data.size());
  h.body_first_line = line_no + 1;
  return lines;
}

// Each field's size, type, count and place in a point, from SIZE, TYPE and COUNT.
void resolve_fields(const std::string& path, const FieldLines& lines, Header& h) {
  const size_t nf = h.fields.size();
  PM_CHECK(lines.size > 0 && h.sizes.size() == nf, path, ": header line ", lines.size, ": expected SIZE with ", nf,
           " values (one per field of FIELDS ", join([&] {
             std::vector<std::string> n;
             for (const auto& f : h.fields) n.push_back(f.name);
             return n;
           }()),
           "), got ", h.sizes.size());
  PM_CHECK(lines.type > 0 && h.types.size() == nf, path, ": header line ", lines.type, ": expected TYPE with ", nf,
           " values (F, U or I per field), got ", h.types.size());
  if (lines.count == 0) h.counts.assign(nf, "1");
  PM_CHECK(h.counts.size() == nf, path, ": header line ", lines.count, ": expected COUNT with ", nf, " values, got ",
           h.counts.size());
  for (size_t k = 0; k < nf; ++k) {
    Field& f = h.fields[k];
    int64_t size = 0;
    PM_CHECK(parse_int(h.sizes[k], &size) && (size == 1 || size == 2 || size == 4 || size == 8), path, ": header line ",
             lines.size, ": field '", f.name, "': expected SIZE 1, 2, 4 or 8, got ", quote(h.sizes[k]));
    f.size = static_cast<int>(size);
    PM_CHECK(h.types[k] == "F" || h.types[k] == "U" || h.types[k] == "I", path, ": header line ", lines.type,
             ": field '", f.name, "': expected TYPE F, U or I, got ", quote(h.types[k]));
    f.type = h.types[k][0];
    PM_CHECK(f.type != 'F' || f.size == 4 || f.size == 8, path, ": header line ", lines.type, ": field '", f.name,
             "': expected a float (TYPE F) of SIZE 4 or 8, got SIZE ", f.size);
    PM_CHECK(parse_int(h.counts[k], &f.count) && f.count >= 1 && f.count <= (1 << 20), path, ": header line ",
             lines.count, ": field '", f.name, "': expected a COUNT >= 1, got ", quote(h.counts[k]));
    f.offset = h.stride;
    f.token = h.tokens;
    h.stride += static_cast<size_t>(f.bytes());
    h.tokens += f.count;
  }
}

Header parse_header(const std::string& path, const std::string& data) {
  PM_CHECK(!data.empty(), path, ": expected a PCD header (VERSION, FIELDS, ..., DATA), got an empty file");
  Header h;
  const FieldLines lines = parse_header_lines(path, data, h);
  const std::string where = cat(path, ": header");
  PM_CHECK(!h.fields.empty(), where, ": expected a FIELDS line, got none");
  resolve_fields(path, lines, h);
  if (h.width < 0) {
    PM_CHECK(h.points >= 0, where, ": expected WIDTH or POINTS, got neither");
    h.width = h.points;
    h.height = 1;
  }
  if (h.points < 0) h.points = h.width * h.height;
  PM_CHECK(h.width * h.height == h.points, where, ": expected POINTS = WIDTH x HEIGHT = ", h.width, " x ", h.height,
           " = ", h.width * h.height, ", got POINTS ", h.points);
  return h;
}

// One little-endian value of type T at p (unaligned), as a double.
template <class T>
double load_as(const char* p) {
  T v;
  std::memcpy(&v, p, sizeof(T));
  return static_cast<double>(v);
}

double load(const char* p, const Field& f) {
  switch (f.type) {
    case 'F':
      return f.size == 4 ? load_as<float>(p) : load_as<double>(p);
    case 'U':
      switch (f.size) {
        case 1:
          return load_as<uint8_t>(p);
        case 2:
          return load_as<uint16_t>(p);
        case 4:
          return load_as<uint32_t>(p);
        default:
          return load_as<uint64_t>(p);
      }
    default:
      switch (f.size) {
        case 1:
          return load_as<int8_t>(p);
        case 2:
          return load_as<int16_t>(p);
        case 4:
          return load_as<int32_t>(p);
        default:
          return load_as<int64_t>(p);
      }
  }
}

int find_field(const Header& h, std::initializer_list<const char*> names) {
  for (const char* n : names)
    for (size_t k = 0; k < h.fields.size(); ++k)
      if (h.fields[k].name == n) return static_cast<int>(k);
  return -1;
}

// Turns one point's decoded values into Room rows; counts what it drops.
class PointSink {
 public:
  // max_points: the most the file can hold, so a lying header cannot make us reserve gigabytes.
  PointSink(const std::string& path, const Header& h, const PcdReadOptions& options, int64_t max_points, Room* room)
      : path_(path), h_(h), options_(options), room_(room) {
    static const char* const kAxis[] = {"x", "y", "z"};
    for (int a = 0; a < 3; ++a) {
      xyz_[a] = find_field(h, {kAxis[a]});
      PM_CHECK(xyz_[a] >= 0, path, ": header line ", h.fields_line, ": expected a field '", kAxis[a],
               "' in FIELDS, got ", field_names());
      PM_CHECK(h.fields[xyz_[a]].count == 1, path, ": header line ", h.fields_line, ": expected field '", kAxis[a],
               "' with COUNT 1, got ", h.fields[xyz_[a]].count);
    }
    rgb_ = find_field(h, {"rgb", "rgba"});
    if (rgb_ >= 0 && (h.fields[rgb_].size != 4 || h.fields[rgb_].count != 1)) {
      log::warn("{}: field '{}' has SIZE {} COUNT {}, expected a packed 4-byte colour; colour ignored", path,
                h.fields[rgb_].name, h.fields[rgb_].size, h.fields[rgb_].count);
      rgb_ = -1;
    }
    label_ = find_field(h, {"label"});
    if (label_ >= 0 && h.fields[label_].count != 1) {
      log::warn("{}: field 'label' has COUNT {}, expected 1; labels ignored", path, h.fields[label_].count);
      label_ = -1;
    }
    PM_CHECK(!options.mosd_two_class || label_ >= 0, path, ": mOSD two-class labels asked for, but FIELDS ",
             field_names(), " has no 'label'");
    const int64_t reserve = std::min(h.points, max_points);
    room->xyz.reserve(static_cast<size_t>(3 * reserve));
    if (rgb_ >= 0) room->rgb.reserve(static_cast<size_t>(3 * reserve));
    if (label_ >= 0) room->label.reserve(static_cast<size_t>(reserve));
  }

  int x(int a) const { return xyz_[a]; }
  int rgb() const { return rgb_; }
  int label() const { return label_; }

  // xyz as read; rgb_bits: the packed colour's 32 bits; label as read (any type).
  template <typename Where>
  void add(const double* xyz, uint32_t rgb_bits, double label, int64_t i, const Where& where) {
    const bool finite = std::isfinite(xyz[0]) && std::isfinite(xyz[1]) && std::isfinite(xyz[2]);
    if (!finite && options_.drop_non_finite) {
      ++dropped_non_finite_;
      return;
    }
    for (int a = 0; a < 3; ++a)
      PM_CHECK(!std::isfinite(xyz[a]) || std::fabs(xyz[a]) <= FLT_MAX, where(), ": point ", i, ": ",
               h_.fields[xyz_[a]].name, " = ", xyz[a], " does not fit in float32");
    int32_t lab = 0;
    if (label_ >= 0) {
      PM_CHECK(std::isfinite(label) && label == std::floor(label) && label >= std::numeric_limits<int32_t>::min() &&
                   label <= std::numeric_limits<int32_t>::max(),
               where(), ": point ", i, ": expected an integer label (int32), got ", label);
      lab = static_cast<int32_t>(label);
      if (options_.mosd_two_class) {
        if (lab <= 0) {
          ++dropped_unlabelled_;
          return;
        }
        lab = lab >= 10 ? 1 : 0;
      }
    }
    for (int a = 0; a < 3; ++a) room_->xyz.push_back(static_cast<float>(xyz[a]));
    if (rgb_ >= 0) {
      room_->rgb.push_back(static_cast<uint8_t>((rgb_bits >> 16) & 255));
      room_->rgb.push_back(static_cast<uint8_t>((rgb_bits >> 8) & 255));
      room_->rgb.push_back(static_cast<uint8_t>(rgb_bits & 255));
    }
    if (label_ >= 0) room_->label.push_back(lab);
  }

  void finish(PcdReadReport* report) const {
    if (dropped_non_finite_ > 0) {
      if (h_.height > 1)
        log::info("{}: {} of the {}x{} organised cloud's points are invalid (NaN) and were dropped", path_,
                  dropped_non_finite_, h_.width, h_.height);
      else
        log::warn("{}: dropped {} of {} points with NaN/Inf coordinates", path_, dropped_non_finite_, h_.points);
    }
    if (dropped_unlabelled_ > 0)
      log::warn("{}: dropped {} points labelled 0 (invalid) for the two-class mOSD labels", path_, dropped_unlabelled_);
    if (report) {
      report->dropped_non_finite = dropped_non_finite_;
      report->dropped_unlabelled = dropped_unlabelled_;
      report->colour_field = rgb_ >= 0 ? h_.fields[rgb_].name : "";
      report->label_field = label_ >= 0 ? "label" : "";
    }
  }

 private:
  std::string field_names() const {
    std::string s;
    for (const auto& f : h_.fields) s += (s.empty() ? "" : " ") + f.name;
    return s;
  }

  const std::string& path_;
  const Header& h_;
  const PcdReadOptions& options_;
  Room* room_;
  int xyz_[3] = {-1, -1, -1};
  int rgb_ = -1, label_ = -1;
  int64_t dropped_non_finite_ = 0, dropped_unlabelled_ = 0;
};

uint32_t bits_of(const char* p) {
  uint32_t v;
  std::memcpy(&v, p, 4);
  return v;
}

// field_at(i, f): pointer to field f of point i, for both binary layouts.
template <typename FieldAt, typename Where>
void decode_binary(const Header& h, PointSink& sink, const FieldAt& field_at, const Where& where) {
  double xyz[3];
  for (int64_t i = 0; i < h.points; ++i) {
    for (int a = 0; a < 3; ++a) xyz[a] = load(field_at(i, sink.x(a)), h.fields[sink.x(a)]);
    const uint32_t rgb = sink.rgb() >= 0 ? bits_of(field_at(i, sink.rgb())) : 0;
    const double label = sink.label() >= 0 ? load(field_at(i, sink.label()), h.fields[sink.label()]) : 0.0;
    sink.add(xyz, rgb, label, i, [&] { return where(i); });
  }
}

void read_binary(const std::string& path, const std::string& data, const Header& h, PointSink& sink) {
  const size_t avail = data.size() - h.body_offset;
  const size_t need = h.stride * static_cast<size_t>(h.points);
  PM_CHECK(h.stride == 0 || static_cast<size_t>(h.points) <= avail / h.stride, path, ": byte ", h.body_offset,
           ": expected ", h.points, " points x ", h.stride, " bytes = ", need, " bytes of binary data, got ", avail,
           " (", avail / std::max<size_t>(h.stride, 1),
           " points); the file is truncated or its header over-counts POINTS");
  if (avail - need >= h.stride && h.stride > 0)
    log::warn("{}: {} bytes follow the {} points the header declares; POINTS may under-count", path, avail - need,
              h.points);
  const char* base = data.data() + h.body_offset;
  decode_binary(
      h, sink, [&](int64_t i, int f) { return base + static_cast<size_t>(i) * h.stride + h.fields[f].offset; },
      [&](int64_t i) { return cat(path, ": byte ", h.body_offset + static_cast<size_t>(i) * h.stride); });
}

void read_compressed(const std::string& path, const std::string& data, const Header& h, PointSink& sink) {
  const size_t avail = data.size() - h.body_offset;
  PM_CHECK(avail >= 8, path, ": byte ", h.body_offset, ": expected the 8-byte binary_compressed size header, got ",
           avail, " bytes; the file is truncated");
  const char* p = data.data() + h.body_offset;
  const uint32_t compressed = bits_of(p);
  const uint32_t raw = bits_of(p + 4);
  const size_t need = h.stride * static_cast<size_t>(h.points);
  PM_CHECK(raw == need, path, ": byte ", h.body_offset + 4, ": expected an uncompressed size of ", h.points,
           " points x ", h.stride, " bytes = ", need, ", got ", raw, "; the header's POINTS or fields are wrong");
  PM_CHECK(compressed <= avail - 8, path, ": byte ", h.body_offset, ": expected ", compressed,
           " bytes of compressed data, got ", avail - 8, "; the file is truncated");
  PM_CHECK(need <= static_cast<size_t>(compressed) * kLzfMaxRatio + 64, path, ": byte ", h.body_offset,
           ": expected at most ", kLzfMaxRatio, " times ", compressed,
           " compressed bytes after decompression, got an uncompressed size of ", need, "; the header is corrupt");
  std::vector<char> buf(need);
  if (need > 0) {
    const unsigned got = lzf_decompress(p + 8, compressed, buf.data(), static_cast<unsigned>(need));
    PM_CHECK(got == need, path, ": byte ", h.body_offset + 8, ": LZF decompression of ", compressed,
             " bytes failed (expected ", need, " bytes out, got ", got, "); the data is corrupt or truncated");
  }
  // Field-major: all values of field 1, then all of field 2, ...
  std::vector<size_t> block(h.fields.size());
  size_t off = 0;
  for (size_t k = 0; k < h.fields.size(); ++k) {
    block[k] = off;
    off += static_cast<size_t>(h.fields[k].bytes()) * static_cast<size_t>(h.points);
  }
  const char* base = buf.data();
  decode_binary(
      h, sink,
      [&](int64_t i, int f) {
        return base + block[f] + static_cast<size_t>(i) * static_cast<size_t>(h.fields[f].bytes());
      },
      [&](int64_t i) { return cat(path, ": decompressed point ", i, " (data at byte ", h.body_offset, ")"); });
}

// An ascii number; "nan" and "inf" are numbers here (PCL writes "nan" for missing points).
bool parse_number(const char* b, const char* e, double* v) {
  if (b < e && *b == '+') ++b;
  const auto r = std::from_chars(b, e, *v);
  if (r.ec == std::errc::result_out_of_range && r.ptr == e) {
    *v = std::strtod(std::string(b, e).c_str(), nullptr);
    return true;
  }
  return r.ec == std::errc() && r.ptr == e;
}

void read_ascii(const std::string& path, const std::string& data, const Header& h, PointSink& sink) {
  TextLines lines(data, h.body_offset, h.body_first_line);
  std::vector<const char*> tb(static_cast<size_t>(h.tokens)), te(static_cast<size_t>(h.tokens));
  int64_t i = 0;
  const char *p, *le;
  while (lines.next(&p, &le)) {
    const int64_t line = lines.line();
    int64_t n = 0;
    while (true) {
      while (p < le && (*p == ' ' || *p == '\t' || *p == '\r')) ++p;
      if (p == le) break;
      const char* s = p;
      while (p < le && *p != ' ' && *p != '\t' && *p != '\r') ++p;
      if (n < h.tokens) {
        tb[static_cast<size_t>(n)] = s;
        te[static_cast<size_t>(n)] = p;
      }
      ++n;
    }
    if (n == 0) continue;
    PM_CHECK(i < h.points, path, ":", line, ": expected the end of the file after the ", h.points,
             " points the header declares, got more data; POINTS is probably wrong");
    PM_CHECK(n == h.tokens, path, ":", line, ": expected ", h.tokens,
             " values per point (FIELDS with their COUNTs), got ", n);
    auto number = [&](int f, double* v) {
      const size_t t = static_cast<size_t>(h.fields[f].token);
      PM_CHECK(parse_number(tb[t], te[t], v), path, ":", line, ": field '", h.fields[f].name,
               "': expected a number, got ", quote(tb[t], static_cast<size_t>(te[t] - tb[t])));
    };
    double xyz[3];
    for (int a = 0; a < 3; ++a) number(sink.x(a), &xyz[a]);
    uint32_t rgb = 0;
    if (sink.rgb() >= 0) {
      const Field& f = h.fields[sink.rgb()];
      const size_t t = static_cast<size_t>(f.token);
      const bool digits = std::all_of(tb[t], te[t], [](char c) { return c >= '0' && c <= '9'; });
      // PCL writes the packed colour as its integer bits; older writers print the float's value.
      if (digits || f.type != 'F') {
        double v = 0;
        number(sink.rgb(), &v);
        PM_CHECK(v >= std::numeric_limits<int32_t>::min() && v <= std::numeric_limits<uint32_t>::max(), path, ":", line,
                 ": field '", f.name, "': expected a packed colour (32-bit), got ", v);
        rgb = v < 0 ? static_cast<uint32_t>(static_cast<int32_t>(v)) : static_cast<uint32_t>(v);
      } else {
        // Parsed as a float directly: through a double the last bit of a denormal could round away.
        float fv = 0;
        const char* b = (tb[t] < te[t] && *tb[t] == '+') ? tb[t] + 1 : tb[t];
        const auto r = std::from_chars(b, te[t], fv);
        PM_CHECK(r.ptr == te[t] && (r.ec == std::errc() || r.ec == std::errc::result_out_of_range), path, ":", line,
                 ": field '", f.name, "': expected a packed colour, got ",
                 quote(tb[t], static_cast<size_t>(te[t] - tb[t])));
        std::memcpy(&rgb, &fv, 4);
      }
    }
    double label = 0;
    if (sink.label() >= 0) number(sink.label(), &label);
    sink.add(xyz, rgb, label, i, [&] { return cat(path, ":", line); });
    ++i;
  }
  PM_CHECK(i == h.points, path, ":", lines.line(), ": expected ", h.points,
           " point lines (POINTS), got the end of the file after ", i,
           "; the file is truncated or its header over-counts");
}

}  // namespace

Room read_pcd(const std::string& path, const PcdReadOptions& options, PcdReadReport* report) {
  const std::string data = read_file(path);
  const Header h = parse_header(path, data);
  if (report) {
    *report = PcdReadReport{};
    report->version = h.version;
    report->data = h.data_name;
    for (const auto& f : h.fields) report->fields.push_back(f.name);
    report->sizes = h.sizes;
    report->types = h.types;
    report->counts = h.counts;
    report->width = h.width;
    report->height = h.height;
    report->points = h.points;
  }
  Room room;
  room.class_names = h.class_names;
  if (options.mosd_two_class) room.class_names = {"table", "object"};
  room.sensor_frame = h.height > 1;  // an organised cloud: a depth camera's image, in its frame
  // Binary data is checked against the file size before decoding; an ascii point takes at
  // least two bytes per value; LZF expands at most kLzfMaxRatio times.
  const int64_t body = static_cast<int64_t>(data.size() - h.body_offset);
  const int64_t max_points = h.data == Data::kAscii ? body / (2 * std::max<int64_t>(h.tokens, 1))
                             : h.data == Data::kBinary
                                 ? body / static_cast<int64_t>(std::max<size_t>(h.stride, 1))
                                 : body * kLzfMaxRatio / static_cast<int64_t>(std::max<size_t>(h.stride, 1));
  PointSink sink(path, h, options, max_points, &room);
  switch (h.data) {
    case Data::kAscii:
      read_ascii(path, data, h, sink);
      break;
    case Data::kBinary:
      read_binary(path, data, h, sink);
      break;
    case Data::kCompressed:
      read_compressed(path, data, h, sink);
      break;
  }
  sink.finish(report);
  return room;
}

void write_pcd(const std::string& path, const Room& room, const PcdWriteOptions& options) {
  const int64_t n = room.size();
  PM_CHECK(room.xyz.size() % 3 == 0, "write_pcd ", path, ": expected xyz of size 3*P, got ", room.xyz.size());
  PM_CHECK(!room.has_rgb() || static_cast<int64_t>(room.rgb.size()) == 3 * n, "write_pcd ", path,
           ": expected rgb of size 3*P = ", 3 * n, ", got ", room.rgb.size());
  PM_CHECK(!room.has_label() || static_cast<int64_t>(room.label.size()) == n, "write_pcd ", path,
           ": expected label of size P = ", n, ", got ", room.label.size());
  const bool rgb = room.has_rgb();
  const bool label = room.has_label();
  // PCL's PointXYZL stores an unsigned label; negative labels need a signed field.
  const bool signed_label = label && std::any_of(room.label.begin(), room.label.end(), [](int32_t v) { return v < 0; });

  std::string out = "# .PCD v0.7 - Point Cloud Data file format\n";
  if (const std::string c = class_names_comment(room.class_names); !c.empty()) out += "# " + c + "\n";
  out += "VERSION 0.7\nFIELDS x y z";
  if (rgb) out += " rgb";
  if (label) out += " label";
  const int nf = 3 + rgb + label;
  out += "\nSIZE";
  for (int k = 0; k < nf; ++k) out += " 4";
  out += "\nTYPE F F F";
  if (rgb) out += " F";
  if (label) out += signed_label ? " I" : " U";
  out += "\nCOUNT";
  for (int k = 0; k < nf; ++k) out += " 1";
  out += cat("\nWIDTH ", n, "\nHEIGHT 1\nVIEWPOINT 0 0 0 1 0 0 0\nPOINTS ", n, "\n");
  out += options.ascii ? "DATA ascii\n" : "DATA binary\n";

  auto packed = [&](int64_t i) {
    return (static_cast<uint32_t>(room.rgb[3 * i]) << 16) | (static_cast<uint32_t>(room.rgb[3 * i + 1]) << 8) |
           static_cast<uint32_t>(room.rgb[3 * i + 2]);
  };
  if (options.ascii) {
    auto it = std::back_inserter(out);
    for (int64_t i = 0; i < n; ++i) {
      fmt::format_to(it, "{} {} {}", room.xyz[3 * i], room.xyz[3 * i + 1], room.xyz[3 * i + 2]);
      if (rgb) fmt::format_to(it, " {}", packed(i));  // the colour's bits as an integer, as PCL writes it
      if (label) fmt::format_to(it, " {}", room.label[i]);
      out += '\n';
    }
  } else {
    const size_t stride = static_cast<size_t>(4 * nf);
    size_t pos = out.size();
    out.resize(pos + stride * static_cast<size_t>(n));
    for (int64_t i = 0; i < n; ++i) {
      std::memcpy(&out[pos], &room.xyz[3 * i], 12);
      pos += 12;
      if (rgb) {
        const uint32_t v = packed(i);
        std::memcpy(&out[pos], &v, 4);
        pos += 4;
      }
      if (label) {
        std::memcpy(&out[pos], &room.label[i], 4);
        pos += 4;
      }
    }
  }
  write_file_atomic(path, out);
}

}  // namespace pointmaml
