#!/usr/bin/env bash
# run-qemu.sh - run a FRAC bare-metal test image under qemu-system-arm with
# semihosting; the image's semihosting stdout is this script's stdout and its
# SYS_EXIT_EXTENDED code is this script's exit status.
#
#   tests/target/run-qemu.sh [-m MACHINE] [-s SHIFT] [-t SECONDS] [-a ARGS] [-n] IMAGE.elf [-- QEMU ARGS...]
#
#   -m MACHINE  QEMU machine (default: from the ELF's CPU attribute:
#               ARMv6-M -> microbit, otherwise mps2-an386; env FRAC_QEMU_MACHINE)
#   -s SHIFT    -icount shift (default 3, env FRAC_ICOUNT_SHIFT); must match the
#               FRAC_ICOUNT_SHIFT the image was built with
#   -t SECONDS  wall-clock timeout (default 60, env FRAC_QEMU_TIMEOUT)
#   -a ARGS     arguments for the image (semihosting SYS_GET_CMDLINE, via
#               QEMU -append), e.g. case names for the FRAC runner
#   -x STATUS   expect this exit status: exit 0 if the image exits with it, else 1
#   -n          print the QEMU command line to stderr before running
#
# Exit status: the image's (0 pass, 1 check failed, 2 fault), 124 timeout,
# 125 usage/setup error.
set -u

machine="${FRAC_QEMU_MACHINE:-}"
shift_="${FRAC_ICOUNT_SHIFT:-3}"
timeout_s="${FRAC_QEMU_TIMEOUT:-60}"
show=0
img_args=""
expect=""
qemu="${QEMU_SYSTEM_ARM:-qemu-system-arm}"

usage() { sed -n '2,21p' "$0" >&2; exit 125; }

while getopts "m:s:t:a:x:nh" opt; do
    case "$opt" in
        m) machine="$OPTARG" ;;
        s) shift_="$OPTARG" ;;
        t) timeout_s="$OPTARG" ;;
        a) img_args="$OPTARG" ;;
        x) expect="$OPTARG" ;;
        n) show=1 ;;
        *) usage ;;
    esac
done
shift $((OPTIND - 1))
[ $# -ge 1 ] || usage
image="$1"
shift
[ "${1:-}" = "--" ] && shift
[ -f "$image" ] || { echo "run-qemu.sh: no such image: $image" >&2; exit 125; }
command -v "$qemu" >/dev/null 2>&1 || { echo "run-qemu.sh: $qemu not found" >&2; exit 125; }

if [ -z "$machine" ]; then
    arch="$(arm-none-eabi-readelf -A "$image" 2>/dev/null | sed -n 's/^ *Tag_CPU_arch: *//p' | head -n1)"
    case "$arch" in
        v6S-M|v6-M) machine=microbit ;;
        *) machine=mps2-an386 ;;
    esac
fi
case "$machine" in
    mps2-an386) cpu=cortex-m4 ;;
    mps2-an385) cpu=cortex-m3 ;;
    microbit) cpu=cortex-m0 ;;
    *) cpu="" ;;
esac

cmd=("$qemu" -machine "$machine")
[ -n "$cpu" ] && cmd+=(-cpu "$cpu")
cmd+=(-nodefaults -display none -monitor none -serial null
      -semihosting-config enable=on,target=native
      -icount "shift=$shift_"
      -kernel "$image")
[ -n "$img_args" ] && cmd+=(-append "$img_args")
cmd+=("$@")

[ "$show" = 1 ] && echo "+ ${cmd[*]}" >&2
# The mps2 boards always create their LAN9118 NIC; drop QEMU's warning about it.
timeout "$timeout_s" "${cmd[@]}" </dev/null 2> >(grep -v 'nic lan9118.0 has no peer' >&2)
rc=$?
if [ $rc -eq 124 ]; then
    echo "run-qemu.sh: timeout after ${timeout_s}s: $image" >&2
fi
if [ -n "$expect" ]; then
    if [ "$rc" = "$expect" ]; then
        exit 0
    fi
    echo "run-qemu.sh: exit status $rc, expected $expect: $image" >&2
    exit 1
fi
exit $rc
