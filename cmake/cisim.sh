#!/usr/bin/env bash
# cisim quick start: installs the Debian packages that are missing, configures and builds
# (Release, portable, Ninja), then runs what was asked.
#
#   bash cmake/cisim.sh study [study.toml] [-o out.h5] [-j N]  # the main job: a study and its plots
#                                                      # (no study: the built-in study)
#   bash cmake/cisim.sh run [scene.toml] [-o out.h5]   # one insertion (no scene: the built-in one)
#   bash cmake/cisim.sh test                           # the whole test suite (ctest), MPI's included
#   bash cmake/cisim.sh bench [benchmark args]         # the Google Benchmark suite
#   bash cmake/cisim.sh pareto [case ...]              # run time against error: each case's study
#                                                      # and its CSV, PNG and tables in results/
#                                                      # (wall sofa knobs membrane slice; about 2 h on 2 cores)
#   bash cmake/cisim.sh paraview                       # installs ParaView, opens the frames in pvbatch
#   bash cmake/cisim.sh fuzz [runs]                    # a libFuzzer smoke of every fuzz target
#                                                      # (clang, ASan, UBSan; CI runs it)
#   bash cmake/cisim.sh sanitize                       # the test suite under ASan + UBSan, and the
#                                                      # study runner's tests under TSan (CI runs it)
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
  python3-matplotlib python3-h5py python3-numpy python3-openturns
)

# Installs the Debian packages named that are missing (as root), or says which to install.
ensure_packages() {
  local missing=() p
  for p in "$@"; do
    dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
  done
  ((${#missing[@]})) || return 0
  if [[ $(id -u) -ne 0 ]]; then
    echo "cisim: missing Debian packages: ${missing[*]}" >&2
    echo "cisim: install them as root: apt-get install ${missing[*]}" >&2
    exit 1
  fi
  echo "cisim: installing ${missing[*]}" >&2
  export DEBIAN_FRONTEND=noninteractive
  apt-get update -qq
  apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null
}
what="${1:-run}"
shift || true
ensure_packages "${packages[@]}"

cd "$here"
if [[ "$what" == test ]]; then
  # The tests include mpirun -np 2 and 3 (README, "On a cluster"): the test build has MPI. Without
  # mpirun it behaves as the default build, which has none.
  ensure_packages openmpi-bin libopenmpi-dev
  cmake --preset "$preset" -DCISIM_MPI=ON >/dev/null
elif [[ ! -f "build/$preset/build.ninja" ]]; then
  cmake --preset "$preset" >/dev/null
fi
cmake --build --preset "$preset"

case "$what" in
  run) exec "build/$preset/studies/cisim" run "$@" ;;
  study)
    cisim="build/$preset/studies/cisim"
    out="$("$cisim" sweep "$@" --print-output)"  # also checks the study file
    "$cisim" sweep "$@"
    /usr/bin/python3 studies/plots/plot_study.py "$out" -o "${out%.h5}_plots"
    # A saltelli study also gets its Sobol indices (into its file) and their bar charts.
    exec /usr/bin/python3 studies/plots/sensitivity.py "$out" --if-saltelli --plots "${out%.h5}_plots"
    ;;
  test) exec ctest --preset "$preset" -j "$(nproc)" ;;
  bench) exec "build/$preset/bench/cisim_bench" "$@" ;;
  pareto)
    # The cases of results/pareto.md: the built-in insertion over elements x the wall's rings
    # (wall), SOFA's scene (sofa), the search margin x the contact tolerance (knobs), one run that
    # presses the membrane over its mesh (membrane), and the 36-run slice of the built-in study at
    # both presets (slice). Each study runs one run a core;
    # its runs' own wall times are what the plots show.
    cisim="build/$preset/studies/cisim"
    mkdir -p build/pareto
    for case in "${@:-wall sofa knobs membrane slice}"; do
      for c in $case; do
        if [[ "$c" == slice ]]; then
          for r in fast accurate; do
            "$cisim" sweep "studies/scenes/pareto_slice_${r}_study.toml" -q -o "build/pareto/slice_$r.h5"
          done
          mkdir -p results/pareto_slice
          /usr/bin/python3 studies/plots/slice_error.py build/pareto/slice_accurate.h5 build/pareto/slice_fast.h5 \
            -o results/pareto_slice --label slice_accurate.h5=accurate --label slice_fast.h5=fast |
            tee results/pareto_slice/tables.md
        else
          "$cisim" sweep "studies/scenes/pareto_${c}_study.toml" -q -o "build/pareto/$c.h5"
          mkdir -p "results/pareto_$c"
          /usr/bin/python3 studies/plots/pareto.py "build/pareto/$c.h5" -o "results/pareto_$c" |
            tee "results/pareto_$c/tables.md"
        fi
      done
    done
    ;;
  fuzz)
    # Each target from its seed corpus and every input that ever crashed one (tests/fuzz/), a
    # fixed number of runs with a fixed seed: the same inputs every time.
    ensure_packages clang libclang-rt-14-dev
    [[ -f build/fuzz/build.ninja ]] || cmake --preset fuzz >/dev/null
    cmake --build --preset fuzz
    runs="${1:-20000}"
    work="$(mktemp -d)"
    trap 'rm -rf "$work"' EXIT
    for target in scene_toml:scene study_toml:study mesh_load:mesh journal:journal; do
      name="${target%%:*}" kind="${target##*:}"
      mkdir -p "$work/$kind"
      cp tests/fuzz/corpus/"$kind"/* "$work/$kind/"  # libFuzzer adds what it finds to the first folder
      n="$runs" extra=()
      # assimp's importer takes ~30 ms a file under ASan; it also allocates what a file's indices
      # say (a release build refuses such a file: "cannot read mesh: ... more memory"), which ASan
      # reports as out of memory: forked jobs go on past those.
      [[ "$kind" == mesh ]] && n=$((runs / 50)) extra=(-fork=1 -ignore_ooms=1)
      echo "cisim: fuzz_$name, $n runs" >&2
      LSAN_OPTIONS="suppressions=$here/tests/fuzz/lsan.supp" \
        "build/fuzz/tests/fuzz/fuzz_$name" "$work/$kind" $(ls -d "tests/fuzz/regressions/$kind" 2>/dev/null) \
        -seed=1 -runs="$n" -max_len=8192 -timeout=20 -rss_limit_mb=3000 -artifact_prefix="$work/" \
        -print_final_stats=1 "${extra[@]}" 2>&1 | grep -E "^(stat::number_of_executed_units|==|SUMMARY|INFO: fuzzed for)|ERROR" || true
      if ls "$work"/crash-* "$work"/leak-* "$work"/timeout-* "$work"/oom-* >/dev/null 2>&1; then
        echo "cisim: fuzz_$name failed; the input is kept in tests/fuzz/found/" >&2
        mkdir -p tests/fuzz/found && cp "$work"/crash-* "$work"/leak-* "$work"/timeout-* "$work"/oom-* tests/fuzz/found/ 2>/dev/null || true
        exit 1
      fi
    done
    ;;
  sanitize)
    # The test suite built with clang, ASan and UBSan (the fuzz preset's build, so the fuzz
    # targets' objects serve both), then the study runner's tests built with TSan. A sanitizer's
    # report fails the test that caused it (UBSan does not recover; ASan and TSan exit non-zero).
    # Left out under ASan, for CI's time: the built-in study's slice (220 s in the release build,
    # which checks its bits) and the runs of SOFA's scene (README, "Sanitizers").
    ensure_packages clang libclang-rt-14-dev
    [[ -f build/fuzz/build.ninja ]] || cmake --preset fuzz >/dev/null
    cmake --build --preset sanitize
    # tests/sanitize_skip.txt (why, there): exact names, as one ctest regex.
    slow="$(grep -v -e '^#' -e '^$' tests/sanitize_skip.txt | sed -e 's/[][\.|$(){}?+*^]/\\&/g' -e 's/^/^/' -e 's/$/$/' | paste -sd'|')"
    ASAN_OPTIONS="detect_leaks=1:abort_on_error=0" UBSAN_OPTIONS="print_stacktrace=1" \
      LSAN_OPTIONS="suppressions=$here/tests/fuzz/lsan.supp" \
      ctest --test-dir build/fuzz -j "$(nproc)" --output-on-failure -E "$slow"
    [[ -f build/tsan/build.ninja ]] || cmake --preset tsan >/dev/null
    cmake --build --preset tsan
    # Under TSan: the runner's tests that run threads or resume. Not the built-in study's slice
    # (220 s in the release build), the plots (Python), the shards (one thread each), and, for
    # CI's time, the single kill and the full disk (125 s and 79 s under TSan): the 300-run test's
    # 20 kills resume on 2 threads, and the release and ASan suites run both.
    # The reports of the cisim processes the tests start go to files, printed if a test fails.
    reports="$(mktemp -d)"
    trap 'rm -rf "$reports"' EXIT
    if ! TSAN_OPTIONS="halt_on_error=1:second_deadlock_stack=1:log_path=$reports/tsan:suppressions=$here/tests/tsan.supp" \
      ctest --test-dir build/tsan -j "$(nproc)" --output-on-failure \
      -E 'every run of the built-in study|plot script|drawn one picture|shard|killed part-way|full disk'; then
      cat "$reports"/tsan* 2>/dev/null || true
      exit 1
    fi

    ;;
  paraview)
    # ParaView (about 600 MB) is not part of the default set: this installs it and runs the test
    # that opens cisim's frames in pvbatch (skipped, and saying so, where it is missing).
    ensure_packages paraview python3-paraview xvfb xauth
    exec ctest --preset "$preset" -R "ParaView reads every block"
    ;;
  *) echo "usage: bash cmake/cisim.sh study|run|test|bench|fuzz|sanitize|paraview [args]" >&2; exit 2 ;;
esac
