// pointmaml.Cloud, read_cloud / write_cloud (every format of io/cloud_io.h) and prepare (io/prepare.h).
#include "bindings.h"
#include "pointmaml/core/log.h"
#include "pointmaml/io/cloud_io.h"
#include "pointmaml/io/prepare.h"

namespace pointmaml::python {

namespace {

Cloud make_cloud(const py::array& xyz, const py::object& rgb, const py::object& label, const std::string& name,
                 const std::array<double, 3>& origin, const std::vector<std::string>& class_names,
                 const py::object& confidence) {
  Cloud c;
  const int64_t n = assign(c.room.xyz, xyz, 3, -1, "Cloud.xyz");
  if (!rgb.is_none()) assign(c.room.rgb, rgb.cast<py::array>(), 3, n, "Cloud.rgb");
  if (!label.is_none()) assign(c.room.label, label.cast<py::array>(), 0, n, "Cloud.label");
  if (!confidence.is_none()) assign(c.confidence, confidence.cast<py::array>(), 0, n, "Cloud.confidence");
  c.room.name = name;
  c.room.origin = origin;
  c.room.class_names = class_names;
  return c;
}

py::dict report_dict(const PrepareReport& r) {
  py::dict d;
  d["rooms"] = r.rooms;
  d["written"] = r.written;
  d["kept"] = r.kept;
  d["points"] = r.points;
  d["warning_counts"] = r.warning_counts;
  d["failed"] = r.failed;
  d["manifest_path"] = r.manifest_path;
  return d;
}

log::Level parse_level(const std::string& name) {
  if (name == "debug") return log::Level::kDebug;
  if (name == "info") return log::Level::kInfo;
  if (name == "warn") return log::Level::kWarn;
  if (name == "error") return log::Level::kError;
  PM_CHECK(name == "quiet", "set_log_level: expected debug, info, warn, error or quiet, got '", name, "'");
  return log::Level::kQuiet;
}

}  // namespace

void bind_io(py::module_& m) {
  m.def(
      "set_log_level", [](const std::string& name) { log::set_level(parse_level(name)); }, py::arg("level"),
      "Messages pointmaml writes to stderr: debug, info, warn (default), error or quiet.");

  py::class_<Cloud>(m, "Cloud",
                    "A point cloud: xyz [P,3] float32, rgb [P,3] uint8 or None, label [P] int32 or None, confidence "
                    "[P] float32 or None. Arrays read are views of the cloud's own memory (no copy); arrays assigned "
                    "are copied in once.")
      .def(py::init(&make_cloud), py::arg("xyz"), py::arg("rgb") = py::none(), py::arg("label") = py::none(),
           py::arg("name") = "", py::arg("origin") = std::array<double, 3>{0, 0, 0},
           py::arg("class_names") = std::vector<std::string>(), py::arg("confidence") = py::none())
      .def_property(
          "xyz",
          [](py::object self) {
            auto& c = self.cast<Cloud&>();
            return view(c.room.xyz, {c.room.size(), 3}, self);
          },
          [](Cloud& c, const py::array& a) {
            std::vector<float> xyz;
            const int64_t n = assign(xyz, a, 3, -1, "Cloud.xyz");
            PM_CHECK(n == c.room.size() || (c.room.rgb.empty() && c.room.label.empty() && c.confidence.empty()),
                     "Cloud.xyz: expected ", c.room.size(), " points (as rgb/label), got ", n,
                     "; build a new Cloud to change the point count");
            c.room.xyz = std::move(xyz);
          })
      .def_property(
          "rgb",
          [](py::object self) {
            auto& c = self.cast<Cloud&>();
            return view_or_none(c.room.rgb, {c.room.size(), 3}, self);
          },
          [](Cloud& c, const py::object& a) {
            if (a.is_none())
              c.room.rgb.clear();
            else
              assign(c.room.rgb, a.cast<py::array>(), 3, c.room.size(), "Cloud.rgb");
          })
      .def_property(
          "label",
          [](py::object self) {
            auto& c = self.cast<Cloud&>();
            return view_or_none(c.room.label, {c.room.size()}, self);
          },
          [](Cloud& c, const py::object& a) {
            if (a.is_none())
              c.room.label.clear();
            else
              assign(c.room.label, a.cast<py::array>(), 0, c.room.size(), "Cloud.label");
          })
      .def_property(
          "confidence",
          [](py::object self) {
            auto& c = self.cast<Cloud&>();
            return view_or_none(c.confidence, {c.room.size()}, self);
          },
          [](Cloud& c, const py::object& a) {
            if (a.is_none())
              c.confidence.clear();
            else
              assign(c.confidence, a.cast<py::array>(), 0, c.room.size(), "Cloud.confidence");
          })
      .def_property(
          "name", [](const Cloud& c) { return c.room.name; }, [](Cloud& c, const std::string& s) { c.room.name = s; })
      .def_property(
          "origin", [](const Cloud& c) { return c.room.origin; },
          [](Cloud& c, const std::array<double, 3>& o) { c.room.origin = o; },
          "scan coordinates = xyz + origin (metres, double)")
      .def_property(
          "class_names", [](const Cloud& c) { return c.room.class_names; },
          [](Cloud& c, const std::vector<std::string>& n) { c.room.class_names = n; })
      .def("__len__", [](const Cloud& c) { return c.room.size(); })
      .def("__repr__", [](const Cloud& c) {
        return cat("<pointmaml.Cloud '", c.room.name, "': ", c.room.size(), " points", c.room.has_rgb() ? ", rgb" : "",
                   c.room.has_label() ? ", labels" : "", ">");
      });

  m.def(
      "read_cloud",
      [](const std::string& path, const std::string& format, int label_column, const std::string& labels_path,
         int bin_columns, bool skip_bad_lines, bool mosd_two_class, bool drop_non_finite) {
        CloudReadOptions o;
        o.format = parse_cloud_format(format);
        o.label_column = label_column;
        o.labels_path = labels_path;
        o.bin_columns = bin_columns;
        o.skip_bad_lines = skip_bad_lines;
        o.mosd_two_class = mosd_two_class;
        o.drop_non_finite = drop_non_finite;
        Cloud c;
        {
          py::gil_scoped_release free;
          o.confidence = &c.confidence;
          c.room = read_cloud(path, o);
        }
        return c;
      },
      py::arg("path"), py::kw_only(), py::arg("format") = "auto", py::arg("label_column") = -1,
      py::arg("labels_path") = "", py::arg("bin_columns") = 6, py::arg("skip_bad_lines") = false,
      py::arg("mosd_two_class") = false, py::arg("drop_non_finite") = true,
      "Reads npy, ply, pcd, text (.txt .xyz .csv .pts), bin, las or e57 (by extension unless `format`).");

  m.def(
      "write_cloud",
      [](const std::string& path, const Cloud& c, const std::string& format, bool ascii, int las_version_minor,
         int las_point_format) {
        CloudWriteOptions o;
        o.format = parse_cloud_format(format);
        o.ascii = ascii;
        o.las_version_minor = las_version_minor;
        o.las_point_format = las_point_format;
        if (!c.confidence.empty()) o.confidence = &c.confidence;
        py::gil_scoped_release free;
        write_cloud(path, c.room, o);
      },
      py::arg("path"), py::arg("cloud"), py::kw_only(), py::arg("format") = "auto", py::arg("ascii") = false,
      py::arg("las_version_minor") = 2, py::arg("las_point_format") = -1,
      "Writes npy, ply, pcd, text, bin or las (by extension unless `format`); atomic; a shifted cloud or one with "
      "class names gets the sidecar PATH.pointmaml.json.");

  m.def(
      "describe_cloud", [](const std::string& path) { return describe_cloud(path); }, py::arg("path"),
      py::call_guard<py::gil_scoped_release>(), "What `pointmaml info` prints about a cloud file.");
  m.def(
      "cloud_format_of", [](const std::string& path) { return cloud_format_name(cloud_format_of(path)); },
      py::arg("path"), "npy, ply, pcd, text, bin, las or e57, from the extension.");
  m.def("cloud_sidecar_path", &cloud_sidecar_path, py::arg("path"));

  m.def(
      "prepare",
      [](const std::string& s3dis_root, const std::string& out_dir, int threads, const std::string& class_map,
         bool overwrite) {
        PrepareOptions o;
        o.threads = threads;
        o.class_map = class_map;
        o.overwrite = overwrite;
        PrepareReport r;
        {
          py::gil_scoped_release free;
          r = prepare_s3dis(s3dis_root, out_dir, o);
        }
        return report_dict(r);
      },
      py::arg("s3dis_root"), py::arg("out_dir"), py::kw_only(), py::arg("threads") = 0, py::arg("class_map") = "",
      py::arg("overwrite") = false,
      "`pointmaml prepare`: a raw S3DIS tree → one [P,7] .npy per room and manifest.json; returns the report.");
  m.def(
      "load_manifest", [](const std::string& dir) { return to_python(load_manifest(dir)); }, py::arg("out_dir"));
}

}  // namespace pointmaml::python
