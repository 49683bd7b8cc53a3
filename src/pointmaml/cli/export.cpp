// pointmaml export: a checkpoint's weights for Python users (.npz, PyTorch-style names).
#include "pointmaml/cli/command.h"
#include "pointmaml/model/checkpoint.h"

namespace {

struct Opts {
  std::string model, npz;
};

void setup(CLI::App& app) {
  auto o = std::make_shared<Opts>();
  app.add_option("--model", o->model, "checkpoint")->required();
  app.add_option("--npz", o->npz, "NumPy archive to write (numpy.load reads it)")->required();
  app.callback([o] {
    const pointmaml::Checkpoint ck = pointmaml::load_checkpoint(o->model);
    pointmaml::export_npz(o->npz, ck);
    std::printf("export: %lld tensors → %s\n", static_cast<long long>(ck.params().size()), o->npz.c_str());
  });
}

const pointmaml::cli::Registrar reg("export", "write a checkpoint's weights as a NumPy .npz archive", setup);

}  // namespace
