// pointmaml.Checkpoint, adapt / adapt_to_site / adaptation_recipe / load_support (infer/site_adapt.h)
// and segment / segment_room (infer/segmenter.h): the steps of `pointmaml adapt` and `pointmaml
// segment` (cli/adapt.cpp, cli/segment.cpp, cli/support_flags.cpp), in the same order with the
// same defaults, without the files they write.
#include <ATen/ATen.h>

#include <algorithm>
#include <chrono>
#include <filesystem>
#include <memory>
#include <optional>

#include "bindings.h"
#include "pointmaml/core/log.h"
#include "pointmaml/data/levelling.h"
#include "pointmaml/data/metrics.h"
#include "pointmaml/infer/label_shift.h"
#include "pointmaml/infer/segmenter.h"
#include "pointmaml/infer/self_train.h"
#include "pointmaml/infer/site_adapt.h"
#include "pointmaml/infer/site_head.h"
#include "pointmaml/io/class_map.h"
#include "pointmaml/io/cloud_io.h"
#include "pointmaml/model/checkpoint.h"
#include "pointmaml/model/device.h"

namespace pointmaml::python {

namespace {

namespace fs = std::filesystem;
using CheckpointPtr = std::shared_ptr<Checkpoint>;
using BlockSetPtr = std::shared_ptr<BlockSet>;

py::array_t<float> tensor_to_numpy(const at::Tensor& t) {
  const at::Tensor c = t.detach().to(at::kCPU, at::kFloat).contiguous();
  std::vector<py::ssize_t> shape(c.sizes().begin(), c.sizes().end());
  py::array_t<float> a(shape);
  std::copy(c.data_ptr<float>(), c.data_ptr<float>() + c.numel(), a.mutable_data());
  return a;
}

// The flags of `adapt` / `segment --support` (cli/support_flags.h), as keyword arguments.
struct SupportArgs {
  py::object support;  // path (str) or BlockSet
  int shots = 5;
  std::vector<int64_t> block_ids;
  std::string pick = "suggest";
  py::object steps;  // None: the recipe's; "auto"; or a count
  double lr = 0;
  std::string optimizer;
  bool head_only = false;
  py::object balance;  // None: the recipe's; True / False
  bool scratch = false;
  uint64_t seed = 0;
  double block_size = 0;       // m, of blocks cut from a scan; 0: the checkpoint's, grown for a sparse scan
  const Room* scan = nullptr;  // segment: the scan (a support of its own points is cut from it)
  UpAxis up = UpAxis::kAuto;   // a support file is levelled so (data/levelling.h) unless it is the scan's
  Levelling scan_levelling;    // how `scan` was levelled: a support of its own points is turned the same way
  SupportRead reading;         // how a support file is read (support_format, support_label_column, support_class_map)
};

// How a support file is read: the support_format / support_label_column / support_class_map keywords.
SupportRead support_reading(const std::string& format, int label_column, const std::string& class_map) {
  SupportRead r;
  r.cloud.format = parse_cloud_format(format);
  r.cloud.label_column = label_column;
  r.class_map = class_map;
  return r;
}

struct Plan {
  BlockSet blocks;
  Checkpoint model;
  AdaptOptions adapt;
  SupportScan read;           // with a scan: the support file read once (blocks, descriptor head, score)
  SiteDescriptors described;  // another scan's support: for its blocks' choice and the head
};

// cli::plan_support with the same precedence: the checkpoint's recipe, then each given override.
// Called with the GIL held (reads Python arguments); the work is done without it.
Plan plan_support(const SupportArgs& a, const Checkpoint& prior, const at::Device& device) {
  Plan p;
  int steps = -1;  // -1: the recipe's (plain ints: GCC 12 misreads optional<bool> as uninitialised)
  bool auto_steps = false;
  if (py::isinstance<py::str>(a.steps)) {
    const std::string s = a.steps.cast<std::string>();
    PM_CHECK(s == "auto", "steps: expected a count 0..100000, 'auto' or None, got \"", s, "\"");
    auto_steps = true;
  } else if (!a.steps.is_none()) {
    const int v = a.steps.cast<int>();
    PM_CHECK(v >= 0 && v <= 100000, "steps: expected a count 0..100000 or auto, got \"", v, "\"");
    steps = v;
  }
  const int balance = a.balance.is_none() ? -1 : a.balance.cast<bool>() ? 1 : 0;  // -1: the recipe's
  std::optional<BlockSet> given;
  SupportOptions so;
  if (py::isinstance<BlockSet>(a.support)) {
    given = a.support.cast<const BlockSet&>();
  } else {
    so.path = py::str(a.support).cast<std::string>();
    so.block_ids = a.block_ids;
    so.shots = a.shots;
    so.seed = a.seed;
    so.pick = parse_block_pick(a.pick);
    so.block_size = a.block_size;
    so.scan = a.scan;
    so.up = a.up;
    so.reading = a.reading;
  }
  py::gil_scoped_release free;
  if (!given && a.scan != nullptr) {
    p.read = support_scan(so.path, *a.scan, a.scan_levelling, a.up, so.reading);
    so.read = &p.read;
    so.descriptors = &p.described;
  }
  p.blocks = given ? std::move(*given) : load_support(so, prior);
  p.adapt = adaptation_recipe(prior).options;
  if (a.lr > 0) p.adapt.lr = a.lr;
  if (!a.optimizer.empty()) p.adapt.optimizer = parse_adapt_optimizer(a.optimizer);
  p.adapt.head_only = a.head_only;
  if (balance >= 0) p.adapt.balance = balance == 1;
  p.model = a.scratch ? scratch_model(prior, a.seed) : prior;
  if (auto_steps) {
    PM_CHECK(p.blocks.size() >= 2, "--steps auto: expected at least 2 support blocks (one is held out in turn), got ",
             p.blocks.size());
    p.adapt.steps = choose_steps(p.model, p.blocks, p.adapt, a.seed, device).steps;
  } else if (steps >= 0) {
    p.adapt.steps = steps;
  }
  return p;
}

SupportArgs support_args(const py::object& support, int shots, const std::vector<int64_t>& block_ids,
                         const std::string& pick, const py::object& steps, double lr, const std::string& optimizer,
                         bool head_only, const py::object& balance, bool scratch, uint64_t seed) {
  SupportArgs a;
  a.support = support;
  a.shots = shots;
  a.block_ids = block_ids;
  a.pick = pick;
  a.steps = steps;
  a.lr = lr;
  a.optimizer = optimizer;
  a.head_only = head_only;
  a.balance = balance;
  a.scratch = scratch;
  a.seed = seed;
  return a;
}

struct PySegmentation {
  Segmentation s;
  std::vector<int32_t> label;  // [N] index into `classes` (what `segment` writes to NAME.labels.npy)
  std::vector<std::string> classes, head_classes;
  py::object metrics = py::none();
  int64_t scored_points = 0, support_points_not_scored = 0;
  double head_weight = 0;  // the descriptor head's fusion weight used (0: none)
};

py::dict adapt_options_dict(const AdaptOptions& o) {
  py::dict d;
  d["steps"] = o.steps;
  d["lr"] = o.lr;
  d["optimizer"] = o.optimizer == AdaptOptimizer::kSgd ? "sgd" : "adam";
  d["head_only"] = o.head_only;
  d["dropout"] = o.dropout;
  d["balance"] = o.balance;
  return d;
}

SegmentOptions segment_options(const Checkpoint& ck, const py::object& block_size, const py::object& stride,
                               const py::object& points, int batch, const std::string& precision, double max_memory_gb,
                               const std::string& features, int min_block_points, uint64_t seed, bool progress) {
  SegmentOptions o;
  // Blocks as the model's: block size and points per chunk from the checkpoint unless given (as `segment`).
  o.block_size = block_size.is_none() ? json_value(ck.features, "block_size", 1.0) : block_size.cast<double>();
  o.stride = stride.is_none() ? o.block_size : stride.cast<double>();
  o.points = points.is_none() ? json_value(ck.features, "points", 4096) : points.cast<int>();
  o.batch = batch;
  o.precision = precision;
  o.max_memory_gb = max_memory_gb;
  o.features =
      parse_feature_mode(features == "auto" ? json_value(ck.features, "mode", std::string("pointnet")) : features);
  o.min_block_points = min_block_points;
  o.seed = seed;
  o.progress = progress;
  return o;
}

// `label_shift`: from the class shares an adapted checkpoint was adapted on to the scan's (when it has them).
// `head` (optional): the descriptor head fused, as `segment` fuses it (infer/site_head.h).
Segmentation run_segmenter(const Checkpoint& ck, const Room& room, SegmentOptions o, const std::string& norm_stats,
                           const at::Device& device, bool label_shift = false, SegmentHead* head = nullptr,
                           uint64_t seed = 0) {
  const Params params = ck.params().to(device);
  Params running;
  if (normalisation_stats(ck, parse_norm_stats(norm_stats), running)) {
    running = running.to(device);
    o.use_running_stats = true;
  }
  const std::vector<double> shares = label_shift ? adapted_class_shares(ck) : std::vector<double>();
  LabelShift ls;
  const HeadSweep sweep = [&](const std::function<void(int64_t, float*)>& adjust, bool again) {
    return segment_sweep(room, params, ck.arch, &running, o, shares, adjust, again, ls, device);
  };
  if (head == nullptr) return sweep({}, false);
  return segment_with_head(*head, static_cast<int>(ck.class_names.size()), sweep, seed);
}

const Room& room_of(const py::object& cloud, Cloud& storage) {
  if (py::isinstance<Cloud>(cloud)) return cloud.cast<const Cloud&>().room;
  const std::string path = py::str(cloud).cast<std::string>();
  py::gil_scoped_release free;
  storage.room = read_cloud(path);
  return storage.room;
}

}  // namespace

void bind_model(py::module_& m) {
  m.def("set_threads", &set_torch_threads, py::arg("threads"),
        "LibTorch's CPU threads (0: all cores, the CLI's default).");
  m.def("cuda_available", &cuda_available);
  set_torch_threads(0);  // as the CLI's default --threads 0

  py::class_<Checkpoint, CheckpointPtr>(m, "Checkpoint",
                                        "A model file: weights, architecture, classes, features, config, state.")
      .def_readonly("class_names", &Checkpoint::class_names)
      .def_property_readonly("kind", [](const Checkpoint& c) { return json_value(c.state, "kind", std::string()); })
      .def_property_readonly("arch", [](const Checkpoint& c) { return to_python(arch_to_json(c.arch)); })
      .def_property_readonly("features", [](const Checkpoint& c) { return to_python(c.features); })
      .def_property_readonly("config", [](const Checkpoint& c) { return to_python(c.config); })
      .def_property_readonly("state", [](const Checkpoint& c) { return to_python(c.state); })
      .def_property_readonly(
          "params",
          [](const Checkpoint& c) {
            py::dict d;
            const Params& p = c.params();
            for (int64_t i = 0; i < p.size(); ++i) d[py::str(p.names()[i])] = tensor_to_numpy(p.tensors()[i]);
            return d;
          },
          "name → float32 array (copies), in the forward's order")
      .def(
          "save", [](const Checkpoint& c, const std::string& path) { save_checkpoint(path, c); }, py::arg("path"),
          py::call_guard<py::gil_scoped_release>())
      .def(
          "export_npz", [](const Checkpoint& c, const std::string& path) { export_npz(path, c); }, py::arg("path"),
          py::call_guard<py::gil_scoped_release>(), "Weights as NumPy .npz with PyTorch names (`pointmaml export`).")
      .def("__repr__", [](const Checkpoint& c) {
        return cat("<pointmaml.Checkpoint ", json_value(c.state, "kind", std::string("?")), ": ", c.arch.classes,
                   " classes, width ", c.arch.width, ">");
      });
  m.def(
      "load_checkpoint", [](const std::string& path) { return std::make_shared<Checkpoint>(load_checkpoint(path)); },
      py::arg("path"), py::call_guard<py::gil_scoped_release>());

  m.def(
      "adaptation_recipe",
      [](const Checkpoint& c) {
        const AdaptRecipe r = adaptation_recipe(c);
        py::dict d = adapt_options_dict(r.options);
        d["source"] = r.source;
        return d;
      },
      py::arg("model"),
      "The adaptation the checkpoint's run validated: steps, lr, optimizer, ... and where it came from.");
  m.def(
      "load_support",
      [](const std::string& path, const Checkpoint& model, int shots, const std::vector<int64_t>& block_ids,
         uint64_t seed, const std::string& pick, const std::string& support_format, int support_label_column,
         const std::string& support_class_map) {
        SupportOptions o;
        o.path = path;
        o.shots = shots;
        o.block_ids = block_ids;
        o.seed = seed;
        o.pick = parse_block_pick(pick);
        o.reading = support_reading(support_format, support_label_column, support_class_map);
        py::gil_scoped_release free;
        return std::make_shared<BlockSet>(load_support(o, model));
      },
      py::arg("path"), py::arg("model"), py::kw_only(), py::arg("shots") = SupportOptions{}.shots,
      py::arg("block_ids") = std::vector<int64_t>(), py::arg("seed") = 0, py::arg("pick") = "suggest",
      py::arg("support_format") = "auto", py::arg("support_label_column") = -1, py::arg("support_class_map") = "",
      "The labelled support of `adapt`: blocks of an .h5 (all, or block_ids), or `shots` blocks of a labelled scan "
      "cut as the model's; support_format, support_label_column, support_class_map: how the scan is read (as "
      "--support-format, --support-label-column and a class map of its codes).");

  m.def(
      "adapt",
      [](const Checkpoint& model, const py::object& support, int shots, const std::vector<int64_t>& block_ids,
         const std::string& pick, const py::object& steps, double lr, const std::string& optimizer, bool head_only,
         const py::object& balance, bool scratch, uint64_t seed, const std::string& up, const std::string& device,
         const std::string& support_format, int support_label_column, const std::string& support_class_map) {
        const at::Device dev = parse_device(device);
        SupportArgs a =
            support_args(support, shots, block_ids, pick, steps, lr, optimizer, head_only, balance, scratch, seed);
        a.up = parse_up_axis(up);
        a.reading = support_reading(support_format, support_label_column, support_class_map);
        const Plan p = plan_support(a, model, dev);
        py::gil_scoped_release free;
        return std::make_shared<Checkpoint>(adapt_to_site(p.model, p.blocks, p.adapt, seed, dev));
      },
      py::arg("model"), py::arg("support"), py::kw_only(), py::arg("shots") = 5,
      py::arg("block_ids") = std::vector<int64_t>(), py::arg("pick") = "suggest", py::arg("steps") = py::none(),
      py::arg("lr") = 0.0, py::arg("optimizer") = "", py::arg("head_only") = false, py::arg("balance") = py::none(),
      py::arg("scratch") = false, py::arg("seed") = 0, py::arg("up") = "auto", py::arg("device") = "auto",
      py::arg("support_format") = "auto", py::arg("support_label_column") = -1, py::arg("support_class_map") = "",
      "`pointmaml adapt`: the checkpoint's validated recipe unless steps ('auto' or a count), lr, optimizer or balance "
      "say otherwise; support is a labelled scan's path, an .h5 of blocks, or a BlockSet; up: as --up (the support "
      "scan levelled: auto, or the file's up axis z, -z, y, -y, x, -x); support_format, support_label_column, "
      "support_class_map: how a support scan is read (as load_support's).");
  m.def(
      "adapt_to_site",
      [](const Checkpoint& model, const BlockSet& support, const py::object& options, uint64_t seed,
         const std::string& device) {
        AdaptOptions o = adaptation_recipe(model).options;
        if (!options.is_none()) {
          const py::dict d = options.cast<py::dict>();
          for (const auto& [k, v] : d) {
            const std::string key = py::str(k).cast<std::string>();
            if (key == "steps")
              o.steps = v.cast<int>();
            else if (key == "lr")
              o.lr = v.cast<double>();
            else if (key == "optimizer")
              o.optimizer = parse_adapt_optimizer(v.cast<std::string>());
            else if (key == "head_only")
              o.head_only = v.cast<bool>();
            else if (key == "dropout")
              o.dropout = v.cast<bool>();
            else if (key == "balance")
              o.balance = v.cast<bool>();
            else if (key != "source")
              fail(cat("adapt_to_site: expected option keys steps, lr, optimizer, head_only, dropout, balance; got '",
                       key, "'"));
          }
        }
        const at::Device dev = parse_device(device);
        py::gil_scoped_release free;
        return std::make_shared<Checkpoint>(adapt_to_site(model, support, o, seed, dev));
      },
      py::arg("model"), py::arg("support"), py::arg("options") = py::none(), py::kw_only(), py::arg("seed") = 0,
      py::arg("device") = "auto",
      "Adapts on the support blocks with `options` (a dict as adaptation_recipe returns; None: the recipe).");

  py::class_<PySegmentation>(m, "Segmentation",
                             "label [N] int32 (index into classes: what `segment` writes), head_label [N] int32 (head "
                             "output), confidence [N] float32; views of the result's memory.")
      .def_property_readonly("label",
                             [](py::object self) {
                               auto& r = self.cast<PySegmentation&>();
                               return view(r.label, {static_cast<py::ssize_t>(r.label.size())}, self);
                             })
      .def_property_readonly("head_label",
                             [](py::object self) {
                               auto& r = self.cast<PySegmentation&>();
                               return view(r.s.label, {static_cast<py::ssize_t>(r.s.label.size())}, self);
                             })
      .def_property_readonly("confidence",
                             [](py::object self) {
                               auto& r = self.cast<PySegmentation&>();
                               return view(r.s.confidence, {static_cast<py::ssize_t>(r.s.confidence.size())}, self);
                             })
      .def_readonly("classes", &PySegmentation::classes)
      .def_readonly("head_classes", &PySegmentation::head_classes)
      .def_readonly("metrics", &PySegmentation::metrics)
      .def_readonly("scored_points", &PySegmentation::scored_points)
      .def_readonly("support_points_not_scored", &PySegmentation::support_points_not_scored)
      .def_readonly("head_weight", &PySegmentation::head_weight)
      .def_property_readonly("predicted", [](const PySegmentation& r) { return r.s.predicted; })
      .def_property_readonly("filled", [](const PySegmentation& r) { return r.s.filled; })
      .def_property_readonly("chunks", [](const PySegmentation& r) { return r.s.chunks; })
      .def_property_readonly("forwarded", [](const PySegmentation& r) { return r.s.forwarded; })
      .def_property_readonly("precision", [](const PySegmentation& r) { return r.s.precision; })
      .def_property_readonly("seconds", [](const PySegmentation& r) { return r.s.seconds; });

  m.def(
      "segment_room",
      [](const py::object& cloud, const Checkpoint& model, const py::object& block_size, const py::object& stride,
         const py::object& points, int batch, const std::string& precision, double max_memory_gb,
         const std::string& features, int min_block_points, uint64_t seed, const std::string& norm_stats, bool progress,
         const std::string& device) {
        const SegmentOptions o = segment_options(model, block_size, stride, points, batch, precision, max_memory_gb,
                                                 features, min_block_points, seed, progress);
        const at::Device dev = parse_device(device);
        Cloud storage;
        const Room& room = room_of(cloud, storage);
        PySegmentation r;
        {
          py::gil_scoped_release free;
          r.s = run_segmenter(model, room, o, norm_stats, dev);
        }
        r.head_classes = model.class_names;
        r.classes = model.class_names;
        r.label = r.s.label;
        return r;
      },
      py::arg("cloud"), py::arg("model"), py::kw_only(), py::arg("block_size") = py::none(),
      py::arg("stride") = py::none(), py::arg("points") = py::none(), py::arg("batch") = SegmentOptions{}.batch,
      py::arg("precision") = "auto", py::arg("max_memory_gb") = 0.0, py::arg("features") = "auto",
      py::arg("min_block_points") = SegmentOptions{}.min_block_points, py::arg("seed") = 0,
      py::arg("norm_stats") = "scan", py::arg("progress") = false, py::arg("device") = "auto",
      "The whole-scan segmenter alone (no adaptation): every point's head output; block geometry from the "
      "checkpoint unless given.");

  m.def(
      "segment",
      [](const py::object& cloud, const Checkpoint& prior, const py::object& support, int shots,
         const std::vector<int64_t>& block_ids, const std::string& pick, const py::object& steps, double lr,
         const std::string& optimizer, bool head_only, const py::object& balance, bool scratch, int self_train_rounds,
         int pseudo_blocks, uint64_t seed, const py::object& block_size, const py::object& stride,
         const py::object& points, int batch, const std::string& precision, double max_memory_gb,
         const std::string& features, const std::string& norm_stats, const py::object& label_shift,
         const py::object& head_weight, int ensemble, const std::string& up, bool progress, const std::string& device,
         const std::string& support_format, int support_label_column, const std::string& support_class_map) {
        const at::Device dev = parse_device(device);
        Cloud storage;
        const Room& given = room_of(cloud, storage);
        // The model sees the cloud levelled (as `segment --up`); labels are per point, in the cloud's order.
        const Levelling levelling = find_levelling(given, parse_up_axis(up));
        Room turned;  // a levelled copy: the Cloud stays as the user made it
        if (levelling.rotated) {
          turned = given;
          apply_levelling(turned, levelling);
          log::info("level: {}: {}", given.name, levelling.why);
        }
        const Room& room = levelling.rotated ? turned : given;
        PM_CHECK(room.size() > 0, "segment: expected points to segment, got none");
        PM_CHECK(ensemble >= 1 && ensemble <= 16, "segment: expected an ensemble of 1 to 16 networks, got ", ensemble);
        PM_CHECK(!scratch || !support.is_none(), "segment --scratch: expected --support (the blocks to train on)");
        const double requested_head = head_weight.is_none() ? kHeadWeightAuto
                                      : py::isinstance<py::str>(head_weight)
                                          ? parse_head_weight(head_weight.cast<std::string>())
                                          : parse_head_weight(std::to_string(head_weight.cast<double>()));
        std::optional<Plan> plan;
        if (!support.is_none()) {
          SupportArgs a =
              support_args(support, shots, block_ids, pick, steps, lr, optimizer, head_only, balance, scratch, seed);
          if (!block_size.is_none()) a.block_size = block_size.cast<double>();
          a.scan = &room;
          a.up = parse_up_axis(up);
          a.scan_levelling = levelling;
          a.reading = support_reading(support_format, support_label_column, support_class_map);
          plan = plan_support(a, prior, dev);
        }
        SegmentOptions o = segment_options(prior, block_size, stride, points, batch, precision, max_memory_gb, features,
                                           SegmentOptions{}.min_block_points, seed, progress);
        // Blocks as the support's (as `segment`): a sparse scan's support is cut larger than the model's.
        if (plan && block_size.is_none() && plan->blocks.block_size > 0) {
          o.block_size = plan->blocks.block_size;
          if (stride.is_none()) o.stride = o.block_size;
        }
        // Support cut from the scan itself: the user labelled those blocks, so they are not scored.
        std::error_code ec;
        const bool self_support =
            plan && !py::isinstance<BlockSet>(support) && !py::isinstance<Cloud>(cloud) &&
            fs::equivalent(py::str(support).cast<std::string>(), py::str(cloud).cast<std::string>(), ec);
        const bool las =
            !py::isinstance<Cloud>(cloud) && cloud_format_of(py::str(cloud).cast<std::string>()) == CloudFormat::kLas;
        const bool shift = label_shift.is_none() ? kLabelShiftByDefault : label_shift.cast<bool>();
        PySegmentation r;
        Json metrics;
        {
          py::gil_scoped_release free;
          // The support as the scan's own points (a `pointmaml label` support) is not scored either.
          static const SupportScan kNoSupportFile;
          const SupportScan& sscan = plan ? plan->read : kNoSupportFile;  // read once by plan_support
          const std::vector<uint8_t> unscored =
              plan ? user_labelled(room, plan->blocks, sscan, self_support) : std::vector<uint8_t>();
          Checkpoint ck = prior;
          // The ensemble (as `segment --ensemble`), side by side; the first network self-trained.
          EnsembleMembers others;
          if (plan) {
            const std::vector<Checkpoint> nets =
                adapt_ensemble(plan->model, plan->blocks, plan->adapt, seed, std::max(1, ensemble), dev);
            ck = nets[0];
            if (self_train_rounds > 0) {
              SelfTrainOptions st;
              st.rounds = self_train_rounds;
              st.max_blocks = pseudo_blocks;
              ck = self_train(plan->model, nets[0], plan->blocks, room, unscored, plan->adapt, st, o, seed, dev).model;
            }
            others = ensemble_members({nets.begin() + 1, nets.end()}, parse_norm_stats(norm_stats), dev);
          }
          others.add_to(o);
          // The descriptor head of the support's points (as `segment --head-weight`, auto unless given).
          SegmentHead head;
          if (plan)
            head = segment_head(room, sscan.room, sscan.at, plan->blocks, ck.class_names, requested_head, o.block_size,
                                0, seed, &plan->described);
          r.head_weight = head.weight;
          std::vector<float> geometry;  // once for both sweeps of a head of the scan's points
          if (o.geometry_cache == nullptr) o.geometry_cache = &geometry;
          const auto start = std::chrono::steady_clock::now();
          r.s = run_segmenter(ck, room, o, norm_stats, dev, shift, &head, seed);
          r.s.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
          // The label space of the outputs: the scan's own classes, else the support's, else S3DIS's 13.
          r.classes = !room.class_names.empty()                   ? room.class_names
                      : plan && !plan->blocks.class_names.empty() ? plan->blocks.class_names
                                                                  : s3dis_class_names();
          r.head_classes = ck.class_names;
          const std::vector<int32_t> to_class = head_to_class_ids(ck.class_names, r.classes);
          r.label.resize(r.s.label.size());
          for (size_t i = 0; i < r.label.size(); ++i) r.label[i] = to_class[static_cast<size_t>(r.s.label[i])];
          if (room.has_label() && !las) {
            const int classes = std::max<int>(*std::max_element(to_class.begin(), to_class.end()),
                                              *std::max_element(room.label.begin(), room.label.end())) +
                                1;
            ConfusionMatrix cm(std::max(classes, static_cast<int>(r.classes.size())));
            std::vector<std::string> names = r.classes;
            for (int c = static_cast<int>(names.size()); c < cm.classes(); ++c)
              names.push_back("class " + std::to_string(c));
            for (size_t i = 0; i < r.label.size(); ++i) {
              if (!unscored.empty() && unscored[i]) {
                ++r.support_points_not_scored;
                continue;
              }
              cm.add(r.label[i], room.label[i]);
            }
            r.scored_points = cm.total();
            metrics = metrics_json(cm, names);
          }
        }
        if (!metrics.is_null()) r.metrics = to_python(metrics);
        return r;
      },
      py::arg("cloud"), py::arg("model"), py::kw_only(), py::arg("support") = py::none(), py::arg("shots") = 5,
      py::arg("block_ids") = std::vector<int64_t>(), py::arg("pick") = "suggest", py::arg("steps") = py::none(),
      py::arg("lr") = 0.0, py::arg("optimizer") = "", py::arg("head_only") = false, py::arg("balance") = py::none(),
      py::arg("scratch") = false, py::arg("self_train") = 0, py::arg("pseudo_blocks") = SelfTrainOptions{}.max_blocks,
      py::arg("seed") = 0, py::arg("block_size") = py::none(), py::arg("stride") = py::none(),
      py::arg("points") = py::none(), py::arg("batch") = SegmentOptions{}.batch, py::arg("precision") = "auto",
      py::arg("max_memory_gb") = 0.0, py::arg("features") = "auto", py::arg("norm_stats") = "scan",
      py::arg("label_shift") = py::none(), py::arg("head_weight") = py::none(),
      py::arg("ensemble") = kEnsembleByDefault, py::arg("up") = "auto", py::arg("progress") = false,
      py::arg("device") = "auto", py::arg("support_format") = "auto", py::arg("support_label_column") = -1,
      py::arg("support_class_map") = "",
      "`pointmaml segment`: optionally adapt on a support (as `adapt`), then label every point of the cloud (a Cloud "
      "or a path). Labels index `classes` (the scan's, else the support's, else S3DIS's 13), as NAME.labels.npy; "
      "`metrics` when the cloud has labels (support points of the scan itself left out). head_weight: 'auto' (None), "
      "or 0..1, as --head-weight. ensemble: networks adapted on the support from different seeds, their "
      "probabilities averaged, as --ensemble (1: one network). up: as --up (auto levels a tilted scan, a depth "
      "camera's frame; z keeps the cloud's frame). support_format, support_label_column, support_class_map: how a "
      "support file is read (as read_cloud's format / label_column; a class map file its label values go through, "
      "e.g. a text file's codes).");
}

}  // namespace pointmaml::python
