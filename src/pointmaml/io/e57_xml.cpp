#include "pointmaml/io/e57_xml.h"

#include <fmt/format.h>
#include <libxml/parser.h>
#include <libxml/tree.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <limits>

#include "pointmaml/core/check.h"
#include "pointmaml/core/formats_module.h"

namespace pointmaml {
namespace {

// ---- XML helpers (libxml2 trees; element names without namespace prefix) ----
std::string name_of(const xmlNode* n) { return reinterpret_cast<const char*>(n->name); }

const xmlNode* child(const xmlNode* n, const char* name) {
  if (n == nullptr) return nullptr;
  for (const xmlNode* c = n->children; c; c = c->next)
    if (c->type == XML_ELEMENT_NODE && name_of(c) == name) return c;
  return nullptr;
}

std::string attr(const xmlNode* n, const char* name) {
  xmlChar* v = xmlGetProp(n, reinterpret_cast<const xmlChar*>(name));
  if (v == nullptr) return "";
  std::string s(reinterpret_cast<const char*>(v));
  xmlFree(v);
  return s;
}

std::string text(const xmlNode* n) {
  if (n == nullptr) return "";
  xmlChar* v = xmlNodeGetContent(n);
  std::string s = v ? reinterpret_cast<const char*>(v) : "";
  if (v) xmlFree(v);
  const size_t a = s.find_first_not_of(" \t\r\n"), b = s.find_last_not_of(" \t\r\n");
  return a == std::string::npos ? "" : s.substr(a, b - a + 1);
}

double to_double(const std::string& s, const std::string& where, double fallback) {
  if (s.empty()) return fallback;
  char* end = nullptr;
  const double v = std::strtod(s.c_str(), &end);
  PM_CHECK(end && *end == '\0', where, ": expected a number, got \"", s, "\"");
  return v;
}

int64_t to_int(const std::string& s, const std::string& where, int64_t fallback) {
  if (s.empty()) return fallback;
  char* end = nullptr;
  errno = 0;
  const long long v = std::strtoll(s.c_str(), &end, 10);
  PM_CHECK(end && *end == '\0' && errno == 0, where, ": expected an integer, got \"", s, "\"");
  return v;
}

// Bits a value of [lo, hi] takes in a bytestream: ceil(log2(hi - lo + 1)).
int bits_for(int64_t lo, int64_t hi) {
  const uint64_t span = static_cast<uint64_t>(hi) - static_cast<uint64_t>(lo);
  int b = 0;
  while (b < 64 && (span >> b) != 0) ++b;
  return b;
}

E57Field parse_field(const xmlNode* n, const std::string& where) {
  E57Field f;
  f.name = name_of(n);
  const std::string type = attr(n, "type"), w = where + " field " + f.name;
  if (type == "Float") {
    f.type = E57Field::Type::kFloat;
    f.single = attr(n, "precision") == "single";
    f.bits = f.single ? 32 : 64;
  } else if (type == "Integer" || type == "ScaledInteger") {
    f.type = type == "Integer" ? E57Field::Type::kInteger : E57Field::Type::kScaledInteger;
    f.int_min = to_int(attr(n, "minimum"), w + " minimum", std::numeric_limits<int64_t>::min());
    f.int_max = to_int(attr(n, "maximum"), w + " maximum", std::numeric_limits<int64_t>::max());
    PM_CHECK(f.int_min <= f.int_max, w, ": expected minimum <= maximum, got ", f.int_min, " > ", f.int_max);
    f.scale = to_double(attr(n, "scale"), w + " scale", 1.0);
    f.offset = to_double(attr(n, "offset"), w + " offset", 0.0);
    f.bits = bits_for(f.int_min, f.int_max);
  } else {
    fail(cat(w, ": expected a Float, Integer or ScaledInteger prototype field, got type \"", type, "\""));
  }
  return f;
}

void read_limits(const xmlNode* n, std::map<std::string, double>& out, const std::string& where) {
  if (n == nullptr) return;
  for (const xmlNode* c = n->children; c; c = c->next)
    if (c->type == XML_ELEMENT_NODE) out[name_of(c)] = to_double(text(c), where + " " + name_of(c), 0.0);
}

E57Scan parse_scan(const xmlNode* n, size_t index, const std::string& path) {
  const std::string where = fmt::format("{}: data3D[{}]", path, index);
  E57Scan s;
  s.name = text(child(n, "name"));
  s.guid = text(child(n, "guid"));
  s.description = text(child(n, "description"));
  const xmlNode* points = child(n, "points");
  PM_CHECK(points && attr(points, "type") == "CompressedVector", where,
           ": expected a <points type=\"CompressedVector\"> element, got ", points ? attr(points, "type") : "none");
  const int64_t records = to_int(attr(points, "recordCount"), where + " recordCount", -1);
  const int64_t offset = to_int(attr(points, "fileOffset"), where + " fileOffset", -1);
  PM_CHECK(records >= 0 && offset >= 0, where, ": expected <points> with recordCount >= 0 and fileOffset >= 0, got ",
           records, " and ", offset);
  s.record_count = static_cast<uint64_t>(records);
  s.file_offset = static_cast<uint64_t>(offset);
  const xmlNode* proto = child(points, "prototype");
  PM_CHECK(proto != nullptr, where, ": expected a <prototype> in <points>, got none");
  for (const xmlNode* c = proto->children; c; c = c->next)
    if (c->type == XML_ELEMENT_NODE) s.prototype.push_back(parse_field(c, where));
  if (const xmlNode* pose = child(n, "pose")) {
    s.has_pose = true;
    if (const xmlNode* r = child(pose, "rotation")) {
      const char* q[4] = {"w", "x", "y", "z"};
      for (size_t k = 0; k < 4; ++k) s.rotation[k] = to_double(text(child(r, q[k])), where + " rotation", 0.0);
      const double norm = std::sqrt(s.rotation[0] * s.rotation[0] + s.rotation[1] * s.rotation[1] +
                                    s.rotation[2] * s.rotation[2] + s.rotation[3] * s.rotation[3]);
      PM_CHECK(norm > 0.5 && norm < 1.5, where, ": expected a unit rotation quaternion, got norm ", norm);
      for (double& v : s.rotation) v /= norm;
    }
    if (const xmlNode* t = child(pose, "translation")) {
      const char* a[3] = {"x", "y", "z"};
      for (size_t k = 0; k < 3; ++k) s.translation[k] = to_double(text(child(t, a[k])), where + " translation", 0.0);
    }
  }
  read_limits(child(n, "colorLimits"), s.color_limits, where);
  read_limits(child(n, "intensityLimits"), s.intensity_limits, where);
  read_limits(child(n, "indexBounds"), s.index_bounds, where);
  if (const xmlNode* g = child(n, "pointGroupingSchemes")) s.grouped_by_line = child(g, "groupingByLine") != nullptr;
  return s;
}

void parse_xml(const uint8_t* xml, uint64_t bytes, const std::string& path, E57Info& info) {
  xmlDoc* doc =
      xmlReadMemory(reinterpret_cast<const char*>(xml), static_cast<int>(std::min<uint64_t>(bytes, INT32_MAX)),
                    path.c_str(), nullptr, XML_PARSE_NONET | XML_PARSE_NOERROR | XML_PARSE_NOWARNING);
  if (doc == nullptr) {
    const xmlError* e = xmlGetLastError();
    fail(cat(path, ": XML section line ", e ? e->line : 0, ": expected well-formed XML, got ",
             e && e->message ? std::string(e->message) : std::string("a parse error")));
  }
  try {
    const xmlNode* root = xmlDocGetRootElement(doc);
    PM_CHECK(root && name_of(root) == "e57Root", path, ": expected the XML root <e57Root>, got ",
             root ? "<" + name_of(root) + ">" : "none");
    info.guid = text(child(root, "guid"));
    info.library_version = text(child(root, "e57LibraryVersion"));
    if (const xmlNode* d3 = child(root, "data3D")) {
      size_t i = 0;
      for (const xmlNode* c = d3->children; c; c = c->next)
        if (c->type == XML_ELEMENT_NODE) info.scans.push_back(parse_scan(c, i++, path));
    }
    if (const xmlNode* im = child(root, "images2D"))
      for (const xmlNode* c = im->children; c; c = c->next) info.images += c->type == XML_ELEMENT_NODE;
  } catch (...) {
    xmlFreeDoc(doc);
    throw;
  }
  xmlFreeDoc(doc);
}

}  // namespace
}  // namespace pointmaml

extern "C" __attribute__((visibility("default"))) const pointmaml::E57Xml* pointmaml_e57_xml() {
  using namespace pointmaml;
  static const E57Xml table{kFormatsModuleAbi, E57Xml::kLayout,
                            [](const uint8_t* xml, uint64_t bytes, const std::string& path, E57Info& info) {
                              return message_of([&] { parse_xml(xml, bytes, path, info); });
                            }};
  return &table;
}
