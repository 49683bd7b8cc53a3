#!/usr/bin/env bash
# Installs every Debian package pointmaml needs to build, test, benchmark and render.
# Idempotent and non-interactive: packages already present are not fetched again.
set -euo pipefail

build_pkgs=(
  build-essential cmake ninja-build pkg-config
  libtorch-dev libopenblas0-openmp
  libhdf5-dev libcli11-dev nlohmann-json3-dev libfmt-dev
  libpng-dev liblzf-dev libnanoflann-dev libeigen3-dev libxml2-dev
  libgtest-dev libgmock-dev libbenchmark-dev
  libgoogle-perftools-dev libgloo-dev libdnnl-dev
  # import pointmaml (python/, cmake/python.cmake) for Debian's /usr/bin/python3
  pybind11-dev python3-dev python3-numpy
)
# The viewer's and label page's JavaScript is bundled at build time (cmake/web.cmake, npm ci +
# esbuild): Node.js and npm from Debian, unless the machine has them already (a NodeSource nodejs
# carries its own npm, which Debian's npm package would conflict with).
if ! command -v node >/dev/null 2>&1 || ! command -v npm >/dev/null 2>&1; then
  build_pkgs+=(nodejs npm)
fi
# Reference scripts in ../shared/bench run with Debian's interpreter; bench/python_sampler.py reads h5 with h5py.
bench_pkgs=(python3-torch python3-numpy python3-pandas python3-h5py)
# The HTML report, the viewer and the label page are checked in a real headless browser.
browser_pkgs=(chromium)
# `make test` checks the tree's formatting.
format_pkgs=(clang-format)
# `make fuzz`: clang with libFuzzer's runtime, and the seed generator's interpreter.
fuzz_pkgs=(clang-14 libclang-rt-14-dev python3)

want=("${build_pkgs[@]}")
case "${1:-}" in
  --all) want+=("${bench_pkgs[@]}" "${browser_pkgs[@]}" "${format_pkgs[@]}") ;;
  --bench) want+=("${bench_pkgs[@]}") ;;
  --test) want+=("${browser_pkgs[@]}" "${format_pkgs[@]}") ;;
  --fuzz) want+=("${fuzz_pkgs[@]}") ;;
  "") ;;
  *) echo "install-deps.sh: expected no argument, --test, --bench, --fuzz or --all, got '$1'" >&2; exit 2 ;;
esac

missing=()
for p in "${want[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -eq 0 ]; then
  exit 0
fi
echo "install-deps: installing ${missing[*]}"
SUDO=""
[ "$(id -u)" -eq 0 ] || SUDO="sudo"
export DEBIAN_FRONTEND=noninteractive
$SUDO apt-get update -qq
$SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}"
