#pragma once
// A differentiable matrix product through oneDNN's sgemm for fp32 CPU tensors. LibTorch's at::mm
// goes to OpenBLAS, which these machines pin to its AVX2 (Haswell) kernels; oneDNN picks AVX-512
// at run time: 1.7-2.5x the GEMM rate on the shapes of PointNet (bench: `make bench`). The
// backward is one node of the same products, so second-order MAML differentiates through it (the
// two products that then reach the output's gradient summed in one GEMM). Anything else (CUDA,
// double, a build without oneDNN, or the switch off) is at::mm.
#include <ATen/ATen.h>

namespace pointmaml {

/// a [M, K] · b [K, N] → [M, N]; transposed views are read in place.
at::Tensor gemm(const at::Tensor& a, const at::Tensor& b);

/// True when this build has oneDNN (libdnnl-dev) and the switch is on.
bool fast_gemm_enabled();
/// Off: at::mm everywhere, the plain path that tests and benchmarks compare against.
void set_fast_gemm(bool on);

}  // namespace pointmaml
