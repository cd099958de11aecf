#!/usr/bin/env bash
# cisim quick start: installs the Debian packages that are missing, configures and builds
# (Release, portable, Ninja), then runs what was asked.
#
#   bash cmake/cisim.sh study [study.toml] [-o out.h5] [-j N]  # the main job: a study and its plots
#                                                      # (no study: the built-in study)
#   bash cmake/cisim.sh run [scene.toml] [-o out.h5]   # one insertion (no scene: the built-in one)
#   bash cmake/cisim.sh test                           # the whole test suite (ctest)
#   bash cmake/cisim.sh bench [benchmark args]         # the Google Benchmark suite
#
# CISIM_PRESET=native selects the -march=native build (results differ bitwise from portable).
# Idempotent: with everything installed and built it only checks and re-runs.
set -euo pipefail

here="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
preset="${CISIM_PRESET:-release}"
packages=(
  g++ cmake ninja-build
  libeigen3-dev libtbb-dev libxsimd-dev libhdf5-dev hdf5-tools
  libcli11-dev libtomlplusplus-dev libspdlog-dev libfmt-dev
  catch2 libbenchmark-dev libembree-dev libassimp-dev libboost-dev libpcg-cpp-dev
  python3-matplotlib python3-h5py python3-numpy
)

missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if ((${#missing[@]})); then
  if [[ $(id -u) -ne 0 ]]; then
    echo "cisim: missing Debian packages: ${missing[*]}" >&2
    echo "cisim: install them as root: apt-get install ${missing[*]}" >&2
    exit 1
  fi
  echo "cisim: installing ${missing[*]}" >&2
  export DEBIAN_FRONTEND=noninteractive
  apt-get update -qq
  apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null
fi

cd "$here"
if [[ ! -f "build/$preset/build.ninja" ]]; then
  cmake --preset "$preset" >/dev/null
fi
cmake --build --preset "$preset"

what="${1:-run}"
shift || true
case "$what" in
  run) exec "build/$preset/studies/cisim" run "$@" ;;
  study)
    cisim="build/$preset/studies/cisim"
    out="$("$cisim" sweep "$@" --print-output)"  # also checks the study file
    "$cisim" sweep "$@"
    exec /usr/bin/python3 studies/plots/plot_study.py "$out" -o "${out%.h5}_plots"
    ;;
  test) exec ctest --preset "$preset" -j "$(nproc)" ;;
  bench) exec "build/$preset/bench/cisim_bench" "$@" ;;
  *) echo "usage: bash cmake/cisim.sh study|run|test|bench [args]" >&2; exit 2 ;;
esac
