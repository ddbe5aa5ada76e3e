#!/usr/bin/env bash
# compare-host-target.sh - run each FRAC test image on target (QEMU) and its
# host twin (same runner and suite built with the host gcc) and require the
# T/V/E/R lines of both outputs to be identical, byte for byte.
#
#   tests/target/compare-host-target.sh [-B BUILD_ROOT] [-n] [-j JOBS] [TARGET...]
#       TARGET: cm4 (Cortex-M4, mps2-an386) and/or cm0 (Cortex-M0+ code on the
#       microbit Cortex-M0); default: cm4 cm0. Builds, unless -n, with cmake into
#       BUILD_ROOT/target-host and BUILD_ROOT/target-<TARGET> (default BUILD_ROOT: build).
#   tests/target/compare-host-target.sh --pair HOST_EXE TARGET_ELF [ARGS]
#       compare one pair of already built images (ARGS: case selection for both).
#
# Images: frac_selftest (harness), frac_law_vectors (the FRAC law on the
# recorded vectors of suites/frac_target_vectors.c), frac_app_cycle (the ECU
# application's receive + step + transmit cycle on the same frames), frac_secoc
# (AES/CMAC/SecOC), frac_xcp_vectors (the XCP slave), frac_ecu_xcp_vectors (the
# ECU's XCP binding on the app: pages, writes, seed & key, DAQ, NVM image).
# Also passes only if every run exits 0. Prints one line per comparison and the
# summary line "N passed, N failed". Outputs are kept in BUILD_ROOT/target-compare/
# (NAME.host.txt / NAME.target.txt: the full outputs, C/S/K lines included).
set -u

here="$(cd "$(dirname "$0")" && pwd)"
root="$(cd "$here/../.." && pwd)"
run_qemu="$here/run-qemu.sh"
build_root="$root/build"
do_build=1
jobs=2
images=(frac_selftest frac_law_vectors frac_app_cycle frac_secoc frac_xcp_vectors frac_ecu_xcp_vectors)

filter() { grep -E '^[TVER]( |$)' "$1" || true; }

# compare_one NAME HOST_EXE TARGET_ELF OUTDIR [ARGS]
compare_one() {
    local name="$1" host="$2" elf="$3" out="$4" args="${5:-}"
    local h="$out/$name.host.txt" t="$out/$name.target.txt" hrc trc
    mkdir -p "$(dirname "$h")"
    # shellcheck disable=SC2086
    "$host" $args >"$h" 2>"$h.err"
    hrc=$?
    "$run_qemu" ${args:+-a "$args"} "$elf" >"$t" 2>"$t.err"
    trc=$?
    if [ $hrc -ne 0 ] || [ $trc -ne 0 ]; then
        echo "FAIL $name: exit status host=$hrc target=$trc (see $h, $t)"
        return 1
    fi
    if ! diff -u <(filter "$h") <(filter "$t") >"$out/$name.diff"; then
        echo "FAIL $name: outputs differ ($(grep -c '^[-+][TVER]' "$out/$name.diff") lines, see $out/$name.diff)"
        return 1
    fi
    echo "ok   $name: $(filter "$t" | grep -c '^V') vectors identical; $(grep -c '^C ' "$t") cost lines on target"
    return 0
}

if [ "${1:-}" = "--pair" ]; then
    [ $# -ge 3 ] || { sed -n '2,20p' "$0" >&2; exit 2; }
    out="$build_root/target-compare"
    if compare_one "$(basename "$3")" "$2" "$3" "$out" "${4:-}"; then
        echo "1 passed, 0 failed"; exit 0
    fi
    echo "0 passed, 1 failed"; exit 1
fi

while getopts "B:j:nh" opt; do
    case "$opt" in
        B) build_root="$(cd "$OPTARG" 2>/dev/null && pwd || echo "$OPTARG")" ;;
        j) jobs="$OPTARG" ;;
        n) do_build=0 ;;
        *) sed -n '2,20p' "$0" >&2; exit 2 ;;
    esac
done
shift $((OPTIND - 1))
targets=("$@")
[ ${#targets[@]} -gt 0 ] || targets=(cm4 cm0)

src="$root/firmware/ports/cortex-m"
build() { # build DIR [cmake args...]
    local dir="$1"
    shift
    if [ ! -f "$dir/CMakeCache.txt" ]; then
        cmake -S "$src" -B "$dir" "$@" >"$dir.configure.log" 2>&1 || {
            mkdir -p "$dir"; echo "configure failed: $dir (see $dir.configure.log)"; return 1; }
    fi
    cmake --build "$dir" -j "$jobs" >"$dir.build.log" 2>&1 || { echo "build failed: $dir (see $dir.build.log)"; return 1; }
}

passed=0
failed=0
mkdir -p "$build_root"
if [ $do_build = 1 ]; then
    build "$build_root/target-host" || exit 1
fi
for t in "${targets[@]}"; do
    case "$t" in
        cm4) tc="$root/firmware/cmake/toolchains/arm-none-eabi-cortex-m4.cmake" ;;
        cm0) tc="$root/firmware/cmake/toolchains/arm-none-eabi-cortex-m0plus.cmake" ;;
        *) echo "unknown target $t (cm4, cm0)"; exit 2 ;;
    esac
    tdir="$build_root/target-$t"
    if [ $do_build = 1 ]; then
        build "$tdir" -DCMAKE_TOOLCHAIN_FILE="$tc" || { failed=$((failed + 1)); continue; }
    fi
    for img in "${images[@]}"; do
        if compare_one "$t/$img" "$build_root/target-host/$img" "$tdir/$img.elf" "$build_root/target-compare"; then
            passed=$((passed + 1))
        else
            failed=$((failed + 1))
        fi
    done
done
echo "$passed passed, $failed failed"
[ $failed -eq 0 ]
