#!/usr/bin/env bash
# The GPU check, one short script for a machine with an NVIDIA GPU and a CUDA PyTorch: builds
# pointmaml against that PyTorch's LibTorch, runs the CUDA tests (tests/model/cuda_test.cpp), then
# the meta-step and inference benchmarks beside ../shared/bench's references on the same GPU.
# Usage: bench/gpu.sh [BUILD_DIR]   (PYTHON=... picks the interpreter that has the CUDA torch)
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
build=${1:-$here/../build-gpu}
py=${PYTHON:-python3}
ref=$(cd "$here/../../shared/bench" && pwd)
. "$(dirname "$0")/lib.sh"

$py -c 'import torch, sys; sys.exit(0 if torch.cuda.is_available() else "bench/gpu.sh: this torch sees no CUDA device")'
prefix=$($py -c 'import torch; print(torch.utils.cmake_prefix_path)')
abi=$($py -c 'import torch; print(int(torch._C._GLIBCXX_USE_CXX11_ABI))')
echo "== GPU: $(nvidia-smi --query-gpu=name,memory.total,driver_version --format=csv,noheader | head -1); torch $($py -c 'import torch; print(torch.__version__, torch.version.cuda)')"
cmake -S "$here/.." -B "$build" -G Ninja -DCMAKE_BUILD_TYPE=Release -DCMAKE_PREFIX_PATH="$prefix" \
      -DCMAKE_CXX_FLAGS="-D_GLIBCXX_USE_CXX11_ABI=$abi" -DPOINTMAML_BENCH=OFF >/dev/null
cmake --build "$build" --target pointmaml_main torch_tests -j "$(nproc)"
"$build/torch_tests" --gtest_filter='Cuda*:FoldedPointNet*:Segmenter*:Maml*'

for points in 4096 2048; do
  for order in 2 1; do
    args="--points $points --tasks 2 --blocks 2 --classes 3 --width 1.0 --order $order --inner-steps 1 --steps 5 --device cuda"
    r=$($py "$ref/maml_reference.py" $args | show)
    p=$("$build/pointmaml" bench meta-step $args | show)
    echo "GPU meta-step points=$points order=$order: pointmaml $(echo "$p" | val ms_per_step) ms vs reference" \
         "$(echo "$r" | val ms_per_step) ms = $(ratio "$(echo "$r" | val ms_per_step)" "$(echo "$p" | val ms_per_step)")x"
  done
done
r=$($py "$ref/inference_reference.py" --points-total 1000000 --device cuda | show)
p=$("$build/pointmaml" bench infer --points-total 1000000 --device cuda --precision fp32 | show)
echo "GPU inference 1M points: pointmaml $(echo "$p" | val points_per_s) points/s vs reference $(echo "$r" | val points_per_s) points/s" \
     "= $(ratio "$(echo "$p" | val points_per_s)" "$(echo "$r" | val points_per_s)")x"
