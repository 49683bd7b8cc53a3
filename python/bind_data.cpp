// pointmaml.BlockSet, make_blocks, save_blocks / load_blocks (data/blocks.h, data/block_store.h),
// the class index (data/class_index.h) and the metrics (data/metrics.h).
#include <memory>

#include "bindings.h"
#include "pointmaml/data/block_store.h"
#include "pointmaml/data/blocks.h"
#include "pointmaml/data/class_index.h"
#include "pointmaml/data/metrics.h"

namespace pointmaml::python {

namespace {

using BlockSetPtr = std::shared_ptr<BlockSet>;

// The blocks of a dict of arrays (as h5py would read a block file): data [B,P,9], label [B,P].
BlockSetPtr blocks_from_arrays(const py::array& data, const py::array& label, const py::object& point_index,
                               const std::string& features, double block_size, double stride,
                               const std::vector<std::string>& class_names) {
  auto b = std::make_shared<BlockSet>();
  PM_CHECK(data.ndim() == 3 && data.shape(2) == kFeatureDim, "BlockSet.data: expected shape [B, P, 9], got ndim ",
           data.ndim(), data.ndim() == 3 ? ", last dimension " + std::to_string(data.shape(2)) : std::string());
  PM_CHECK(label.ndim() == 2 && label.shape(0) == data.shape(0) && label.shape(1) == data.shape(1),
           "BlockSet.label: expected shape [B, P] = [", data.shape(0), ", ", data.shape(1), "], got ndim ",
           label.ndim());
  b->points = static_cast<int>(data.shape(1));
  const int64_t rows = data.shape(0) * data.shape(1);
  assign(b->data, data.attr("reshape")(rows, kFeatureDim).cast<py::array>(), kFeatureDim, rows, "BlockSet.data");
  assign(b->label, label.attr("reshape")(rows).cast<py::array>(), 0, rows, "BlockSet.label");
  if (!point_index.is_none()) {
    assign(b->point_index, point_index.attr("reshape")(rows).cast<py::array>(), 0, rows, "BlockSet.point_index");
  }
  b->room.assign(static_cast<size_t>(data.shape(0)), -1);
  b->with_replacement.assign(static_cast<size_t>(data.shape(0)), 0);
  b->features = parse_feature_mode(features);
  b->block_size = block_size;
  b->stride = stride;
  b->class_names = class_names;
  check_block_set(*b, "BlockSet");
  return b;
}

std::vector<int64_t> as_ids(const py::array& ids, const std::string& where) {
  std::vector<int64_t> v;
  assign(v, ids, 0, -1, where);
  return v;
}

void add_metric_views(ConfusionMatrix& cm, const py::array& pred, const py::array& gt) {
  std::vector<int64_t> p, g;
  const int64_t n = assign(p, pred.attr("reshape")(-1).cast<py::array>(), 0, -1, "ConfusionMatrix.add: pred");
  assign(g, gt.attr("reshape")(-1).cast<py::array>(), 0, n, "ConfusionMatrix.add: gt");
  py::gil_scoped_release free;
  cm.add(p.data(), g.data(), n);
}

py::dict interval_dict(const Interval& i) {
  py::dict d;
  d["mean"] = i.mean;
  d["half_width"] = i.half_width;
  d["count"] = i.count;
  return d;
}

}  // namespace

void bind_data(py::module_& m) {
  py::class_<BlockSet, BlockSetPtr>(m, "BlockSet",
                                    "Blocks in PointNet's h5 layout: data [B,P,9] float32, label [B,P] uint8, room [B] "
                                    "int32, point_index [B,P] int64 or None, with_replacement [B] uint8; the arrays "
                                    "are views of the block set's memory (no copy).")
      .def(py::init(&blocks_from_arrays), py::arg("data"), py::arg("label"), py::kw_only(),
           py::arg("point_index") = py::none(), py::arg("features") = "pointnet", py::arg("block_size") = 0.0,
           py::arg("stride") = 0.0, py::arg("class_names") = std::vector<std::string>())
      .def_property_readonly("points", [](const BlockSet& b) { return b.points; })
      .def_property_readonly("data",
                             [](py::object self) {
                               auto& b = self.cast<BlockSet&>();
                               return view(b.data, {b.size(), b.points, kFeatureDim}, self);
                             })
      .def_property_readonly("label",
                             [](py::object self) {
                               auto& b = self.cast<BlockSet&>();
                               return view(b.label, {b.size(), b.points}, self);
                             })
      .def_property_readonly("room",
                             [](py::object self) {
                               auto& b = self.cast<BlockSet&>();
                               return view(b.room, {static_cast<py::ssize_t>(b.room.size())}, self);
                             })
      .def_property_readonly("point_index",
                             [](py::object self) {
                               auto& b = self.cast<BlockSet&>();
                               return view_or_none(b.point_index, {b.size(), b.points}, self);
                             })
      .def_property_readonly("with_replacement",
                             [](py::object self) {
                               auto& b = self.cast<BlockSet&>();
                               return view(b.with_replacement, {static_cast<py::ssize_t>(b.with_replacement.size())},
                                           self);
                             })
      .def_readwrite("room_names", &BlockSet::room_names)
      .def_readwrite("class_names", &BlockSet::class_names)
      .def_property_readonly("features", [](const BlockSet& b) { return std::string(feature_mode_name(b.features)); })
      .def_readonly("block_size", &BlockSet::block_size)
      .def_readonly("stride", &BlockSet::stride)
      .def("__len__", &BlockSet::size)
      .def(
          "subset",
          [](const BlockSet& b, const py::array& ids) {
            return std::make_shared<BlockSet>(subset_blocks(b, as_ids(ids, "BlockSet.subset: ids")));
          },
          py::arg("ids"), "The blocks `ids`, in that order.")
      .def("__repr__", [](const BlockSet& b) {
        return cat("<pointmaml.BlockSet: ", b.size(), " blocks of ", b.points, " points, ",
                   feature_mode_name(b.features), " features>");
      });

  m.def(
      "make_blocks",
      [](const Cloud& cloud, double block_size, double stride, int points, int min_points, const std::string& features,
         double voxel, const std::string& padding, uint64_t seed) {
        BlockOptions o;
        o.block_size = block_size;
        o.stride = stride;
        o.points = points;
        o.min_points = min_points;
        o.features = parse_feature_mode(features);
        o.voxel = voxel;
        o.padding = parse_padding(padding);
        o.seed = seed;
        validate(o);
        py::gil_scoped_release free;
        return std::make_shared<BlockSet>(make_blocks(cloud.room, o));
      },
      py::arg("cloud"), py::kw_only(), py::arg("block_size") = BlockOptions{}.block_size,
      py::arg("stride") = BlockOptions{}.stride, py::arg("points") = BlockOptions{}.points,
      py::arg("min_points") = BlockOptions{}.min_points, py::arg("features") = "pointnet",
      py::arg("voxel") = BlockOptions{}.voxel, py::arg("padding") = "repeat", py::arg("seed") = BlockOptions{}.seed,
      "`pointmaml blocks` for one cloud: 1 m blocks of `points` points each (features pointnet | normalized | "
      "xyzrgb; voxel > 0 keeps one point per cube first; padding repeat | ignored, COSeg's: repeats labelled 254).");
  m.def(
      "save_blocks",
      [](const std::string& path, const BlockSet& blocks, int gzip_level) {
        BlockStoreOptions o;
        o.gzip_level = gzip_level;
        py::gil_scoped_release free;
        save_blocks(path, blocks, o);
      },
      py::arg("path"), py::arg("blocks"), py::kw_only(), py::arg("gzip_level") = BlockStoreOptions{}.gzip_level);
  m.def(
      "load_blocks",
      [](const py::object& paths) {
        std::vector<std::string> list;
        if (py::isinstance<py::str>(paths) || py::hasattr(paths, "__fspath__")) {
          list.push_back(py::str(paths).cast<std::string>());
        } else {
          for (const auto& p : paths) list.push_back(py::str(p).cast<std::string>());
        }
        py::gil_scoped_release free;
        return std::make_shared<BlockSet>(list.size() == 1 ? load_blocks(list[0]) : load_blocks_many(list));
      },
      py::arg("paths"), "One block file (.h5), or several appended in order.");

  py::class_<ClassIndex>(m, "ClassIndex", "Which blocks count for which class (attMPTI's rule).")
      .def_readonly("num_classes", &ClassIndex::num_classes)
      .def_readonly("threshold", &ClassIndex::threshold)
      .def_readonly("point_counts", &ClassIndex::point_counts)
      .def("blocks_of", &ClassIndex::blocks_of, py::arg("c"))
      .def("block_count", &ClassIndex::block_count, py::arg("c"))
      .def("classes_with", &ClassIndex::classes_with, py::arg("min_blocks") = 1);
  m.def(
      "build_class_index",
      [](const BlockSet& blocks, int num_classes, double min_fraction, int min_points) {
        ClassIndexOptions o;
        o.min_fraction = min_fraction;
        o.min_points = min_points;
        return build_class_index(blocks, num_classes, o);
      },
      py::arg("blocks"), py::arg("num_classes"), py::kw_only(),
      py::arg("min_fraction") = ClassIndexOptions{}.min_fraction,
      py::arg("min_points") = ClassIndexOptions{}.min_points);

  py::class_<ConfusionMatrix>(m, "ConfusionMatrix",
                              "oAcc, mAcc, IoU and mIoU from one confusion matrix (the paper's Table 1 formulas).")
      .def(py::init<int>(), py::arg("classes"))
      .def_property_readonly("classes", &ConfusionMatrix::classes)
      .def("add", &add_metric_views, py::arg("pred"), py::arg("gt"), "Adds labels (any integer arrays of one size).")
      .def("merge", &ConfusionMatrix::merge, py::arg("other"))
      .def_property_readonly(
          "matrix",
          [](const ConfusionMatrix& cm) {
            py::array_t<int64_t> a({cm.classes(), cm.classes()});
            auto r = a.mutable_unchecked<2>();
            for (int g = 0; g < cm.classes(); ++g)
              for (int p = 0; p < cm.classes(); ++p) r(g, p) = cm.at(g, p);
            return a;
          },
          "[gt, pred] counts")
      .def("total", &ConfusionMatrix::total)
      .def("oacc", &ConfusionMatrix::oacc)
      .def("macc", &ConfusionMatrix::macc, py::arg("selected") = std::vector<int>())
      .def("iou", &ConfusionMatrix::iou, py::arg("c"))
      .def("miou", &ConfusionMatrix::miou, py::arg("selected") = std::vector<int>())
      .def(
          "to_dict",
          [](const ConfusionMatrix& cm, const std::vector<std::string>& names, const std::vector<int>& selected) {
            return to_python(metrics_json(cm, names, selected));
          },
          py::arg("class_names"), py::arg("selected") = std::vector<int>(),
          "{'oacc', 'macc', 'miou', 'iou': {name: value or None}}")
      .def(
          "table",
          [](const ConfusionMatrix& cm, const std::vector<std::string>& names) { return metrics_table(cm, names); },
          py::arg("class_names"));
  m.def(
      "mean_interval", [](const std::vector<double>& v) { return interval_dict(mean_interval(v)); }, py::arg("values"),
      "Mean and 95% half-width (1.96·s/√n).");
  m.def(
      "mean_interval_t", [](const std::vector<double>& v) { return interval_dict(mean_interval_t(v)); },
      py::arg("values"), "Mean and 95% half-width with Student's t (n − 1 degrees of freedom).");
}

}  // namespace pointmaml::python
