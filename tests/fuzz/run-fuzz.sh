#!/usr/bin/env bash
# run-fuzz.sh - build and run the libFuzzer targets: the ECU's receive path and the XCP slave.
#
#   tests/fuzz/run-fuzz.sh [SECONDS]        (default 60, shared: 2/3 receive path, 1/3 XCP)
#
# Builds build/fuzz/fuzz_app_rx with clang -fsanitize=fuzzer,address,undefined
# (-fno-sanitize-recover=all) from tests/fuzz/fuzz_app_rx.c and the portable core,
# writes the seed corpus (tests/fuzz/make_seeds.py) to build/fuzz/seeds, and runs
# for 2/3 of SECONDS (-max_total_time) with -timeout=5 s per input and a 2 GB RSS limit;
# the growing corpus is kept in build/fuzz/corpus, crashes in build/fuzz/artifacts.
# Then build/fuzz/fuzz_xcp (tests/fuzz/fuzz_xcp.c: the XCP slave's invariants, docs/xcp.md
# section 8) for the remaining third, corpus build/fuzz/xcp_corpus.
# Then it rebuilds the target with source coverage and reports the line/branch
# coverage of firmware/src/frac_app.c reached by the corpus (skipped if llvm-cov
# or llvm-profdata is missing).
#
# Exit status: 0 = no crash, hang, leak or sanitizer report; libFuzzer's non-zero
# status otherwise (the input that triggered it is in build/fuzz/artifacts/).
# Environment: CC (default clang), FRAC_FUZZ_JOBS (default 1), FRAC_FUZZ_NO_COV=1.
# libFuzzer ships with clang's runtime (Debian: libclang-rt-14-dev / the clang package).

set -euo pipefail

DURATION=${1:-60}
[[ $DURATION =~ ^[0-9]+$ && $DURATION -gt 0 ]] || { echo "run-fuzz: SECONDS must be a positive integer, not '$DURATION'" >&2; exit 2; }
HERE=$(cd -- "$(dirname -- "${BASH_SOURCE[0]}")" && pwd -P)
REPO=$(cd -- "$HERE/../.." && pwd -P)
OUT="$REPO/build/fuzz"
CC=${CC:-clang}
PY=python3
[ -x "$REPO/.venv/bin/python" ] && PY="$REPO/.venv/bin/python"

SOURCES=(
    "$HERE/fuzz_app_rx.c"
    "$REPO/firmware/src/frac_app.c"
    "$REPO/firmware/src/frac_output.c"
    "$REPO/firmware/src/frac_aes.c"
    "$REPO/firmware/src/frac_cmac.c"
    "$REPO/firmware/src/frac_secoc.c"
    "$REPO/firmware/keys/frac_secoc_dev_key.c"
    "$REPO/firmware/src/frac_law.c"
    "$REPO/firmware/src/frac_fam.c"
    "$REPO/firmware/src/frac_fixed.c"
    "$REPO/firmware/src/frac_e2e.c"
    "$REPO/firmware/generated/frac_can.c"
    "$REPO/firmware/generated/frac_calibration.c"
    "$REPO/firmware/generated/frac_fam_tables.c"
)
CFLAGS=(-std=c99 -g -O1 -Wall -Wextra -Wconversion -Wshadow -Werror -pedantic
        -I"$REPO/firmware/include" -I"$REPO/firmware/generated")

mkdir -p "$OUT/corpus" "$OUT/seeds" "$OUT/artifacts"
echo "run-fuzz: building $OUT/fuzz_app_rx ($CC)" >&2
"$CC" "${CFLAGS[@]}" -fsanitize=fuzzer,address,undefined -fno-sanitize-recover=all -fno-omit-frame-pointer \
    "${SOURCES[@]}" -o "$OUT/fuzz_app_rx"
"$PY" "$HERE/make_seeds.py" "$OUT/seeds" >&2

XCP_SECONDS=$((DURATION / 3 > 0 ? DURATION / 3 : 1))
RX_SECONDS=$((DURATION - XCP_SECONDS > 0 ? DURATION - XCP_SECONDS : 1))
echo "run-fuzz: fuzzing the receive path for ${RX_SECONDS} s" >&2
JOBS=()
if [ "${FRAC_FUZZ_JOBS:-1}" -gt 1 ]; then
    JOBS=(-jobs="$FRAC_FUZZ_JOBS" -workers="$FRAC_FUZZ_JOBS") # worker logs: build/fuzz/fuzz-N.log
fi
set +e
(cd "$OUT" && ./fuzz_app_rx -max_total_time="$RX_SECONDS" -timeout=5 -rss_limit_mb=2048 -max_len=4096 "${JOBS[@]}" \
    -print_final_stats=1 -artifact_prefix="$OUT/artifacts/" "$OUT/corpus" "$OUT/seeds") 2>&1 | tee "$OUT/fuzz.log"
status=${PIPESTATUS[0]}
set -e
if [ "$status" -ne 0 ]; then
    echo "run-fuzz: FINDING (libFuzzer exit $status); reproducer in $OUT/artifacts/" >&2
    exit "$status"
fi
execs=$(sed -n 's/^stat::number_of_executed_units: *//p' "$OUT/fuzz.log" | tail -1)
rate=$(sed -n 's/^stat::average_exec_per_sec: *//p' "$OUT/fuzz.log" | tail -1)
cov=$(grep -o 'cov: [0-9]*' "$OUT/fuzz.log" | tail -1)
echo "run-fuzz: no finding; ${execs:-?} executions, ${rate:-?} exec/s, final ${cov:-cov: ?} (libFuzzer edges), corpus $(ls "$OUT/corpus" | wc -l) inputs" >&2

# ---- the XCP slave (tests/fuzz/fuzz_xcp.c) --------------------------------------
mkdir -p "$OUT/xcp_corpus"
echo "run-fuzz: building $OUT/fuzz_xcp ($CC), fuzzing for ${XCP_SECONDS} s" >&2
"$CC" "${CFLAGS[@]}" -I"$REPO/tests/c" -fsanitize=fuzzer,address,undefined -fno-sanitize-recover=all \
    -fno-omit-frame-pointer "$HERE/fuzz_xcp.c" "$REPO/firmware/src/frac_xcp.c" "$REPO/firmware/src/frac_xcp_can.c" \
    -o "$OUT/fuzz_xcp"
set +e
(cd "$OUT" && ./fuzz_xcp -max_total_time="$XCP_SECONDS" -timeout=5 -rss_limit_mb=2048 -max_len=4096 \
    -print_final_stats=1 -artifact_prefix="$OUT/artifacts/xcp-" "$OUT/xcp_corpus") 2>&1 | tee "$OUT/fuzz_xcp.log"
status=${PIPESTATUS[0]}
set -e
if [ "$status" -ne 0 ]; then
    echo "run-fuzz: XCP FINDING (libFuzzer exit $status); reproducer in $OUT/artifacts/xcp-*" >&2
    exit "$status"
fi
execs=$(sed -n 's/^stat::number_of_executed_units: *//p' "$OUT/fuzz_xcp.log" | tail -1)
echo "run-fuzz: XCP no finding; ${execs:-?} executions, corpus $(ls "$OUT/xcp_corpus" | wc -l) inputs" >&2

# ---- source coverage of the corpus (informative) ------------------------------
if [ "${FRAC_FUZZ_NO_COV:-0}" != 1 ] && command -v llvm-profdata >/dev/null && command -v llvm-cov >/dev/null; then
    "$CC" "${CFLAGS[@]}" -fsanitize=fuzzer -fprofile-instr-generate -fcoverage-mapping \
        "${SOURCES[@]}" -o "$OUT/fuzz_app_rx_cov"
    rm -f "$OUT"/cov-*.profraw
    LLVM_PROFILE_FILE="$OUT/cov-%p.profraw" "$OUT/fuzz_app_rx_cov" -runs=0 "$OUT/corpus" "$OUT/seeds" >/dev/null 2>&1
    llvm-profdata merge -sparse "$OUT"/cov-*.profraw -o "$OUT/cov.profdata"
    llvm-cov report "$OUT/fuzz_app_rx_cov" -instr-profile="$OUT/cov.profdata" \
        "$REPO/firmware/src/frac_app.c" "$REPO/firmware/src/frac_e2e.c" | tee "$OUT/coverage.txt" >&2
fi
exit 0
