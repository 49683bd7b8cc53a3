// pointmaml.EpisodeSampler: meta-training's N-way K-shot tasks (data/episodes.h, the sampler that
// meta/meta_trainer.cpp's episodic_sampler and site_sampler build) as a Python iterator of Tasks
// whose support/query arrays are views of the task's memory.
#include <memory>
#include <optional>

#include "bindings.h"
#include "pointmaml/core/rng.h"
#include "pointmaml/data/class_index.h"
#include "pointmaml/data/protocols.h"
#include "pointmaml/data/task.h"
#include "pointmaml/meta/meta_trainer.h"  // episodic_sampler, site_sampler: meta-training's own

namespace pointmaml::python {

namespace {

class PySampler {
 public:
  PySampler(std::shared_ptr<BlockSet> blocks, int n_way, int k_shot, int t_query, const std::string& protocol, int fold,
            const std::string& split, uint64_t seed, std::optional<int64_t> tasks)
      : blocks_(std::move(blocks)), seed_(seed), tasks_(tasks) {
    PM_CHECK(!tasks || *tasks >= 0, "EpisodeSampler: expected tasks >= 0 or None (endless), got ", *tasks);
    PM_CHECK(split == "train" || split == "test", "EpisodeSampler: expected split 'train' or 'test', got '", split,
             "'");
    const Protocol p = make_protocol(protocol, fold);
    PM_CHECK(n_way >= 1 && k_shot >= 1 && t_query >= 1, "EpisodeSampler: expected n_way, k_shot, t_query >= 1, got ",
             n_way, ", ", k_shot, ", ", t_query);
    // As meta-training builds its sampler (eval/study.cpp's meta_train_input).
    if (p.kind == ProtocolKind::kSiteAdaptation) {
      sample_ = site_sampler(*blocks_, k_shot, t_query * k_shot, kS3disNumClasses);
      labels_ = kS3disNumClasses;
    } else {
      sample_ =
          episodic_sampler(*blocks_, class_index_for(*blocks_),
                           p.episode_options(split == "train" ? Split::kTrain : Split::kTest, n_way, k_shot, t_query));
      labels_ = n_way + 1;
    }
  }

  Task sample(int64_t i) const {
    PM_CHECK(i >= 0, "EpisodeSampler.sample: expected a task index >= 0, got ", i);
    Rng rng = Rng::derive(seed_, static_cast<uint64_t>(i));
    return sample_(rng);
  }

  std::optional<int64_t> tasks() const { return tasks_; }
  int num_labels() const { return labels_; }
  const std::shared_ptr<BlockSet>& blocks() const { return blocks_; }

 private:
  std::shared_ptr<BlockSet> blocks_;  // the TaskSampler keeps a reference to it
  uint64_t seed_;
  std::optional<int64_t> tasks_;
  int labels_ = 0;
  TaskSampler sample_;
};

struct PyTaskIterator {
  std::shared_ptr<PySampler> sampler;
  int64_t next = 0;
};

Task sample_free(const PySampler& s, int64_t i) {
  py::gil_scoped_release free;
  return s.sample(i);
}

}  // namespace

void bind_episodes(py::module_& m) {
  py::class_<Task>(m, "Task",
                   "One few-shot task: support_x [S,P,9] float32, support_y [S,P] int64, support_ids [S] int64 (blocks "
                   "of the sampler's BlockSet), the same for query_*; labels 0 = background, i + 1 = classes[i] "
                   "(background False: label i = classes[i]). Arrays are views of the task's memory.")
      .def_readonly("classes", &Task::classes)
      .def_readonly("background", &Task::background)
      .def_property_readonly("num_labels", &Task::num_labels)
      .def_property_readonly("ways", &Task::ways)
      .def_property_readonly("support_x",
                             [](py::object self) {
                               auto& b = self.cast<Task&>().support;
                               return view(b.x, {b.blocks, b.points, kFeatureDim}, self);
                             })
      .def_property_readonly("support_y",
                             [](py::object self) {
                               auto& b = self.cast<Task&>().support;
                               return view(b.y, {b.blocks, b.points}, self);
                             })
      .def_property_readonly("support_ids",
                             [](py::object self) {
                               auto& b = self.cast<Task&>().support;
                               return view(b.block_ids, {b.blocks}, self);
                             })
      .def_property_readonly("query_x",
                             [](py::object self) {
                               auto& b = self.cast<Task&>().query;
                               return view(b.x, {b.blocks, b.points, kFeatureDim}, self);
                             })
      .def_property_readonly("query_y",
                             [](py::object self) {
                               auto& b = self.cast<Task&>().query;
                               return view(b.y, {b.blocks, b.points}, self);
                             })
      .def_property_readonly("query_ids",
                             [](py::object self) {
                               auto& b = self.cast<Task&>().query;
                               return view(b.block_ids, {b.blocks}, self);
                             })
      .def("__repr__", [](const Task& t) {
        return cat("<pointmaml.Task: ", t.ways(), "-way, ", t.support.blocks, " support and ", t.query.blocks,
                   " query blocks of ", t.support.points, " points>");
      });

  py::class_<PyTaskIterator>(m, "TaskIterator")
      .def("__iter__", [](py::object self) { return self; })
      .def("__next__", [](PyTaskIterator& it) {
        const auto n = it.sampler->tasks();
        if (n && it.next >= *n) throw py::stop_iteration();
        return sample_free(*it.sampler, it.next++);
      });

  py::class_<PySampler, std::shared_ptr<PySampler>>(
      m, "EpisodeSampler",
      "meta-training's tasks over a BlockSet: the paper's Algorithm 1 (protocol 'cross-area' or 'cross-class', fold "
      "0/1) or site tasks ('site': k support + t·k query blocks of one room, full label space). Task i comes from "
      "Rng::derive(seed, i): the same seed gives the same tasks. Iterating yields `tasks` tasks (None: endless) from "
      "task 0; the GIL is released while a task is drawn.")
      .def(py::init<std::shared_ptr<BlockSet>, int, int, int, const std::string&, int, const std::string&, uint64_t,
                    std::optional<int64_t>>(),
           py::arg("blocks"), py::kw_only(), py::arg("n_way") = 2, py::arg("k_shot") = 1, py::arg("t_query") = 1,
           py::arg("protocol") = "cross-area", py::arg("fold") = 0, py::arg("split") = "train", py::arg("seed") = 0,
           py::arg("tasks") = py::none())
      .def("sample", &sample_free, py::arg("i"), "Task i (deterministic for the sampler's seed).")
      .def_property_readonly("num_labels", &PySampler::num_labels, "labels of a task: n_way + 1, or 13 for site tasks")
      .def_property_readonly("blocks", &PySampler::blocks)
      .def("__iter__",
           [](std::shared_ptr<PySampler> s) {
             return PyTaskIterator{std::move(s), 0};
           })
      .def("__len__", [](const PySampler& s) {
        PM_CHECK(s.tasks(), "EpisodeSampler: expected a finite sampler (tasks=N) for len(), got an endless one");
        return *s.tasks();
      });
}

}  // namespace pointmaml::python
