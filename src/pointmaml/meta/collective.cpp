#include "pointmaml/meta/collective.h"

#include <ATen/ATen.h>

#include <chrono>
#include <cstdlib>

#include "pointmaml/core/check.h"

#ifdef POINTMAML_DISTRIBUTED
#include <torch/csrc/distributed/c10d/FileStore.hpp>
#include <torch/csrc/distributed/c10d/PrefixStore.hpp>
#include <torch/csrc/distributed/c10d/ProcessGroupGloo.hpp>
#include <torch/csrc/distributed/c10d/TCPStore.hpp>
#ifdef USE_C10D_NCCL
#include <torch/csrc/distributed/c10d/ProcessGroupNCCL.hpp>
#endif
#endif

namespace pointmaml {

void GroupOptions::validate() const {
  PM_CHECK(world_size >= 1, "distributed: expected --world-size >= 1, got ", world_size);
  PM_CHECK(rank >= 0 && rank < world_size, "distributed: expected 0 <= --rank < --world-size (", world_size, "), got ",
           rank);
  PM_CHECK(timeout_s > 0, "distributed: expected a positive --dist-timeout, got ", timeout_s);
  if (world_size == 1) return;
  PM_CHECK(rendezvous.rfind("file:", 0) == 0 || rendezvous.rfind("tcp://", 0) == 0,
           "distributed: expected --rendezvous file:PATH or tcp://HOST:PORT for ", world_size, " workers, got '",
           rendezvous, "'");
}

std::string distributed_backends() {
#if defined(POINTMAML_DISTRIBUTED) && defined(USE_C10D_NCCL)
  return "gloo, nccl";
#elif defined(POINTMAML_DISTRIBUTED)
  return "gloo";
#else
  return "";
#endif
}

#ifdef POINTMAML_DISTRIBUTED

namespace {

std::string describe(const GroupOptions& o) {
  return cat("worker ", o.rank, " of ", o.world_size, " (", o.rendezvous, ")");
}

// "tcp://HOST:PORT" → host, port.
std::pair<std::string, uint16_t> parse_tcp(const std::string& url) {
  const std::string rest = url.substr(6);
  const auto colon = rest.rfind(':');
  PM_CHECK(colon != std::string::npos && colon > 0, "distributed: expected tcp://HOST:PORT, got '", url, "'");
  const std::string port = rest.substr(colon + 1);
  char* end = nullptr;
  const long p = std::strtol(port.c_str(), &end, 10);
  PM_CHECK(!port.empty() && *end == '\0' && p > 0 && p < 65536, "distributed: expected a port 1..65535 in '", url,
           "', got '", port, "'");
  return {rest.substr(0, colon), static_cast<uint16_t>(p)};
}

bool is_loopback(const std::string& host) { return host == "localhost" || host.rfind("127.", 0) == 0; }

}  // namespace

struct Collective::Impl {
  c10::intrusive_ptr<::c10d::Store> store;
  c10::intrusive_ptr<::c10d::ProcessGroup> gloo;
#ifdef USE_C10D_NCCL
  c10::intrusive_ptr<::c10d::ProcessGroup> nccl;
#endif
};

Collective::Collective(const GroupOptions& options) : options_(options) {
  options_.validate();
  if (options_.world_size == 1) return;
  impl_ = std::make_unique<Impl>();
  const auto timeout = std::chrono::milliseconds(static_cast<int64_t>(options_.timeout_s * 1000));
  std::string host = "127.0.0.1";
  try {
    if (options_.rendezvous.rfind("file:", 0) == 0) {
      impl_->store = c10::make_intrusive<::c10d::FileStore>(options_.rendezvous.substr(5), options_.world_size);
    } else {
      const auto [h, port] = parse_tcp(options_.rendezvous);
      host = h;
      ::c10d::TCPStoreOptions so;
      so.port = port;
      so.isServer = options_.rank == 0;
      so.numWorkers = static_cast<size_t>(options_.world_size);
      so.waitWorkers = true;
      so.timeout = timeout;
      impl_->store = c10::make_intrusive<::c10d::TCPStore>(host, so);
    }
    impl_->store->setTimeout(timeout);
    auto go = ::c10d::ProcessGroupGloo::Options::create(timeout);
    // The interface: GLOO_SOCKET_IFNAME as in PyTorch, else loopback for one machine, else the hostname's.
    if (const char* ifname = std::getenv("GLOO_SOCKET_IFNAME"); ifname != nullptr && *ifname != '\0') {
      go->devices.push_back(::c10d::ProcessGroupGloo::createDeviceForInterface(ifname));
    } else if (is_loopback(host)) {
      go->devices.push_back(::c10d::ProcessGroupGloo::createDeviceForHostname("127.0.0.1"));
    } else {
      go->devices.push_back(::c10d::ProcessGroupGloo::createDefaultDevice());
    }
    go->threads = 2;
    impl_->gloo = c10::make_intrusive<::c10d::ProcessGroupGloo>(
        c10::make_intrusive<::c10d::PrefixStore>("gloo", impl_->store), options_.rank, options_.world_size, go);
  } catch (const Error&) {
    throw;
  } catch (const std::exception& e) {
    fail(cat("distributed: ", describe(options_), " could not join the group within ", options_.timeout_s,
             " s: ", e.what(), "; check that all ", options_.world_size, " workers use the same --rendezvous",
             " (a file: rendezvous must be a fresh path)"));
  }
}

Collective::~Collective() = default;

void Collective::all_reduce_sum(std::vector<at::Tensor>& tensors) {
  if (options_.world_size == 1 || tensors.empty()) return;
  std::vector<at::Tensor> flat_parts;
  flat_parts.reserve(tensors.size());
  for (const auto& t : tensors) flat_parts.push_back(t.detach().reshape({-1}));
  at::Tensor flat = at::cat(flat_parts);
  const at::Device device = flat.device();
  c10::intrusive_ptr<::c10d::ProcessGroup> group = impl_->gloo;
#ifdef USE_C10D_NCCL
  if (device.is_cuda()) {
    if (!impl_->nccl) {
      auto no = ::c10d::ProcessGroupNCCL::Options::create();
      no->timeout = std::chrono::milliseconds(static_cast<int64_t>(options_.timeout_s * 1000));
      impl_->nccl = c10::make_intrusive<::c10d::ProcessGroupNCCL>(
          c10::make_intrusive<::c10d::PrefixStore>("nccl", impl_->store), options_.rank, options_.world_size, no);
    }
    group = impl_->nccl;
  }
#endif
  if (group.get() == impl_->gloo.get()) flat = flat.cpu().contiguous();
  std::vector<at::Tensor> buffers{flat};
  try {
    group->allreduce(buffers)->wait(std::chrono::milliseconds(static_cast<int64_t>(options_.timeout_s * 1000)));
  } catch (const std::exception& e) {
    fail(cat("distributed: ", describe(options_), ": summing the meta-gradients failed (", e.what(),
             "); another worker died or hung for more than ", options_.timeout_s, " s (--dist-timeout)"));
  }
  flat = buffers[0].to(device);
  int64_t offset = 0;
  for (auto& t : tensors) {
    const int64_t n = t.numel();
    t.copy_(flat.narrow(0, offset, n).view(t.sizes()));
    offset += n;
  }
}

std::vector<at::Tensor> Collective::all_gather(const at::Tensor& local) {
  if (options_.world_size == 1) return {local};
  const at::Device device = local.device();
  std::vector<at::Tensor> input{local.detach().cpu().contiguous()};
  std::vector<std::vector<at::Tensor>> output(1);
  for (int r = 0; r < options_.world_size; ++r) output[0].push_back(at::empty_like(input[0]));
  try {
    impl_->gloo->allgather(output, input)
        ->wait(std::chrono::milliseconds(static_cast<int64_t>(options_.timeout_s * 1000)));
  } catch (const std::exception& e) {
    fail(cat("distributed: ", describe(options_), ": gathering the meta-gradients failed (", e.what(),
             "); another worker died or hung for more than ", options_.timeout_s, " s (--dist-timeout)"));
  }
  for (auto& t : output[0]) t = t.to(device);
  return output[0];
}

void Collective::barrier() {
  if (options_.world_size == 1) return;
  std::vector<at::Tensor> one{at::zeros({1})};
  all_reduce_sum(one);
}

#else  // built without c10d

struct Collective::Impl {};

Collective::Collective(const GroupOptions& options) : options_(options) {
  options_.validate();
  PM_CHECK(options_.world_size == 1, "distributed: this pointmaml was built without c10d/Gloo (libgloo-dev and a ",
           "LibTorch with distributed support are needed), so --world-size must be 1, got ", options_.world_size);
}

Collective::~Collective() = default;
void Collective::all_reduce_sum(std::vector<at::Tensor>&) {}
std::vector<at::Tensor> Collective::all_gather(const at::Tensor& local) { return {local}; }
void Collective::barrier() {}

#endif

}  // namespace pointmaml
