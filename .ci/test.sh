#!/usr/bin/env bash
# Every test of FRAC, in one command: set-up, lint, mypy, generated-file freshness, cppcheck + MISRA,
# C unit tests (gcc with coverage, clang, sanitizers), Python tests (with coverage), the coverage gates,
# a sample of the mutation tests, state fault injection, cross builds and on-target tests, vcan HIL
# tests, fuzzing.
#
#   .ci/test.sh                 everything
#   .ci/test.sh STAGE...        only the named stages (see `stages` below; `coverage` reads what the
#                               c_gcc and python stages measured, so name them too)
#
# Each stage's output goes to build/ci-logs/<stage>.log and, on failure, to the terminal. Each stage's
# time is printed and written to build/ci-logs/stage-times.json ({"stages": {name: {"seconds", "ok"}},
# "total_seconds"}). The last line is "N passed, N failed" over stages. Exit status 0 only when every
# stage passed.
set -uo pipefail
ROOT=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
cd "$ROOT"

bash .ci/setup.sh || { echo "setup failed"; exit 1; }
PY=.venv/bin/python
export PYTHONDONTWRITEBYTECODE=1
JOBS=${FRAC_JOBS:-2}
LOGS=build/ci-logs
mkdir -p "$LOGS"

stage_lint() {
  .venv/bin/ruff check host tests benchmarks
}

stage_mypy() {
  .venv/bin/mypy host
}

# cppcheck's own checks + the MISRA C:2012 addon over the firmware, against the deviation record
# tests/static/misra-deviations.toml (docs/misra.md): any finding beyond the record fails.
stage_static() {
  "$PY" tests/static/run_cppcheck.py --jobs "$JOBS"
}

stage_generated() {
  "$PY" -m frac.codegen --check
}

cmake_build_and_test() { # dir, extra cmake args...
  local dir=$1; shift
  cmake -S . -B "$dir" -DCMAKE_BUILD_TYPE=RelWithDebInfo "$@" >/dev/null &&
    cmake --build "$dir" -j "$JOBS" &&
    ctest --test-dir "$dir" --output-on-failure -j "$JOBS" ${CTEST_EXCLUDE:+-E "^(${CTEST_EXCLUDE})\$"}
}

# gcc, -O0 with --coverage. The counters of the C tests here and of the Python tests (stage python, which
# loads this build's libfrac_sil.so) add up in build/ci-gcc; the coverage stage reads them.
stage_c_gcc() {
  [[ -d build/ci-gcc ]] && find build/ci-gcc -name '*.gcda' -delete
  cmake_build_and_test build/ci-gcc -DCMAKE_C_COMPILER=gcc -DCMAKE_BUILD_TYPE=Debug -DCMAKE_C_FLAGS=--coverage
}
stage_c_clang() { cmake_build_and_test build/ci-clang -DCMAKE_C_COMPILER=clang; }

stage_c_sanitize() {
  cmake_build_and_test build/ci-sanitize -DCMAKE_C_COMPILER=gcc -DFRAC_SANITIZE=ON || return 1
  # the Python tests that drive the C library, against the sanitized build
  local lib asan ubsan
  lib=$(find build/ci-sanitize -name 'libfrac_sil.so' | head -n 1)
  [[ -n $lib ]] || { echo "no libfrac_sil.so in the sanitized build"; return 1; }
  asan=$(gcc -print-file-name=libasan.so)
  ubsan=$(gcc -print-file-name=libubsan.so)
  FRAC_SIL_LIBRARY=$lib LD_PRELOAD="$asan $ubsan" ASAN_OPTIONS=detect_leaks=0:abort_on_error=1 \
    UBSAN_OPTIONS=halt_on_error=1:print_stacktrace=1 "$PY" -m pytest -q -p no:cacheprovider -m firmware tests/python
}

coverage_sil_library() { # the --coverage libfrac_sil.so of build/ci-gcc (built when missing)
  local lib
  lib=$(find build/ci-gcc -name 'libfrac_sil.so' 2>/dev/null | head -n 1)
  if [[ -z $lib ]]; then
    cmake -S . -B build/ci-gcc -DCMAKE_C_COMPILER=gcc -DCMAKE_BUILD_TYPE=Debug -DCMAKE_C_FLAGS=--coverage >/dev/null &&
      cmake --build build/ci-gcc -j "$JOBS" --target frac_sil >&2 || return 1
    lib=$(find build/ci-gcc -name 'libfrac_sil.so' | head -n 1)
  fi
  echo "$ROOT/$lib"
}

stage_python() {
  local lib
  lib=$(coverage_sil_library) || return 1
  mkdir -p build/coverage && rm -f build/coverage/python.json build/coverage/.coverage
  FRAC_SIL_LIBRARY=$lib COVERAGE_FILE=build/coverage/.coverage "$PY" -m pytest -q -p no:cacheprovider \
    --cov=frac --cov-report=json:build/coverage/python.json --cov-report=html:build/coverage/python-html \
    --ignore=tests/python/test_wheel.py tests/python
}

# FRAC outside its checkout (issue 12): sdist -> wheel -> a fresh venv, the commands that need C. Its own
# stage (about 3 min of mostly compiling and installing) so that it can run beside the others.
stage_package() {
  "$PY" -m pytest -q -p no:cacheprovider tests/python/test_wheel.py
}

# gcovr over firmware/src (C + Python tests together) and pytest-cov of host/frac, against
# tests/coverage/gates.toml; reports in build/coverage/.
stage_coverage() {
  "$PY" tests/coverage/check_coverage.py --build build/ci-gcc --python build/coverage/python.json
}

# A random sample of the generated mutants of the C safety logic (tests/mutation/targets.toml); a survivor
# not recorded in tests/mutation/survivors.toml fails. The whole set: benchmarks/bench_mutation.py. The
# sample changes with the seed (the date).
stage_mutation() {
  "$PY" tests/mutation/auto_mutate.py --sample "${FRAC_MUTATION_SAMPLE:-8}" \
    --seed "${FRAC_MUTATION_SEED:-$(date +%Y%m%d)}" --jobs "$JOBS" --report build/mutation/ci-sample.json
}

# Bit flips in the controller context, with and without the run-time guard (frac_guard.h): no harmful
# injection with the guard on. CI runs a part; the script's default is the full 10 000 per setting.
stage_faults() {
  "$PY" tests/faults/inject_faults.py --injections "${FRAC_FAULT_INJECTIONS:-2000}" --out build/faults/ci.json
}

stage_cross() {
  bash tests/target/run-all.sh
}

stage_hil() {
  FRAC_REQUIRE_VCAN=${FRAC_REQUIRE_VCAN:-${CI:+1}} bash tests/hil/run-hil-tests.sh
}

stage_fuzz() {
  bash tests/fuzz/run-fuzz.sh "${FRAC_FUZZ_SECONDS:-60}"
}

all_stages=(lint mypy generated static c_gcc c_clang c_sanitize python package coverage mutation faults cross hil fuzz)
stages=("${all_stages[@]}")
(($# > 0)) && stages=("$@")
for s in "${stages[@]}"; do
  declare -F "stage_$s" >/dev/null || { echo "unknown stage '$s' (known: ${all_stages[*]})"; exit 2; }
done

# Two lanes. The hil stage is one TCG virtual machine (one emulated core): by default it runs BESIDE the
# other stages, started first, followed in the same lane by package; their results are printed when the
# rest are done. The machine is then busy for the whole HIL run - the condition the HIL tests must survive
# (issue 11) - and the run takes about the longer lane, not the sum. FRAC_CI_PARALLEL=0: one after the other.
PARALLEL=${FRAC_CI_PARALLEL:-1}
LANE2=(hil package)
background=()
if [[ $PARALLEL != 0 ]] && ((${#stages[@]} > 1)); then
  foreground=()
  for s in "${stages[@]}"; do
    if [[ " ${LANE2[*]} " == *" $s "* ]]; then background+=("$s"); else foreground+=("$s"); fi
  done
  stages=("${foreground[@]}")
fi

TIMES=$LOGS/stage-times.json
PIECES=$LOGS/stage-times.d
rm -rf "$PIECES" && mkdir -p "$PIECES"
write_times() { # total seconds: the pieces of the finished stages, in the order they finished
  local body="" f
  for f in $(ls -tr "$PIECES" 2>/dev/null); do body+=$'\n'"$(cat "$PIECES/$f"),"; done
  printf '{\n  "stages": {%s\n  },\n  "total_seconds": %s\n}\n' "${body%,}" "$1" >"$TIMES"
}

# One stage: its log, one summary line on stdout, its time piece; exit status 0 when it passed.
run_stage() {
  local s=$1 t0 log ok rc summary
  t0=$(date +%s)
  log="$LOGS/$s.log"
  if "stage_$s" >"$log" 2>&1; then
    ok=true rc=0
    summary=$(grep -E "passed|tests passed|no duplicates|All checks passed|Success:|new$|gates held|mutation score|^guard on" "$log" | tail -n 1)
    echo "== $s: ok ($(($(date +%s) - t0)) s) ${summary}"
  else
    ok=false rc=1
    echo "== $s: FAILED ($(($(date +%s) - t0)) s), last lines of $log:"
    tail -n 40 "$log" | sed 's/^/   | /'
  fi
  [[ $s == coverage ]] && grep -E " %  " "$log" | sed 's/^/   /' # the coverage figures, always shown
  echo "    \"$s\": {\"seconds\": $(($(date +%s) - t0)), \"ok\": $ok}" >"$PIECES/$s"
  return $rc
}

passed=0 failed=0 failed_names=()
start_all=$(date +%s)
lane_pid=""
if ((${#background[@]} > 0)); then
  # what the second lane builds on the host (frac-ecu, libfrac_sil.so) is built here first, so that no
  # stage of the first lane finds it stale and builds it into the same folder at the same time
  "$PY" -c "from frac.hil.ecu_process import find_ecu; from frac.sil.library import find_library; find_ecu(); find_library()" \
    >"$LOGS/prebuild.log" 2>&1 || { echo "building frac-ecu / libfrac_sil.so failed:"; tail -n 20 "$LOGS/prebuild.log"; }
  rm -f "$LOGS"/*.summary "$LOGS"/*.rc
  (
    for s in "${background[@]}"; do
      run_stage "$s" >"$LOGS/$s.summary"
      echo $? >"$LOGS/$s.rc"
    done
  ) &
  lane_pid=$!
  echo "== ${background[*]}: started beside the other stages (FRAC_CI_PARALLEL=0: one after the other)"
fi
for s in "${stages[@]}"; do
  if run_stage "$s"; then passed=$((passed + 1)); else failed=$((failed + 1)); failed_names+=("$s"); fi
  write_times "$(($(date +%s) - start_all))"
done
if [[ -n $lane_pid ]]; then
  wait "$lane_pid"
  for s in "${background[@]}"; do
    if [[ $(cat "$LOGS/$s.rc" 2>/dev/null) == 0 ]]; then passed=$((passed + 1)); else failed=$((failed + 1)); failed_names+=("$s"); fi
    cat "$LOGS/$s.summary" 2>/dev/null || echo "== $s: FAILED (no result: its lane ended early)"
  done
  write_times "$(($(date +%s) - start_all))"
fi
echo "stage times (s): $(sed -n 's/^    "\([a-z_0-9]*\)": {"seconds": \([0-9]*\).*/\1 \2/p' "$TIMES" | paste -sd, - | sed 's/,/, /g'); written to $TIMES"
echo "stages: ${passed} ok, ${failed} failed ${failed_names[*]:+(${failed_names[*]})} in $(($(date +%s) - start_all)) s"
echo "stages: ${passed} passed, ${failed} failed"
((failed == 0))
