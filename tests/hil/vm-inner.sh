#!/usr/bin/env bash
# vm-inner.sh JOB - first thing run inside the run-vcan.sh VM (as root, via vng --exec).
#
# JOB is the job file run-vcan.sh wrote into the results directory: the
# environment to restore, the caller's cwd, and the command. This script marks
# the end of the boot (a file created over 9p carries the host's clock, so the
# host can time the boot), then hands over to run-vcan.sh, which inside the VM
# takes path 1 (modprobe vcan, create vcan0, mtu 72 with --fd) and runs the
# command. The command's exit status is written next to JOB, where the host
# reads it, and is also this script's exit status.
set -u
job=${1:?usage: vm-inner.sh JOBFILE}
jobdir=$(dirname -- "$job")
: >"$jobdir/booted"
# shellcheck source=/dev/null
. "$job"
# Faster Python: the interpreter and venv trees from a read-only 9p share with
# cache=loose (run-vcan.sh adds the device; FRAC_VCAN_FASTFS=0 turns it off).
if [ -n "${RV_FAST_TAG:-}" ] && [ "${#RV_FAST_DIRS[@]}" -gt 0 ]; then
    ro=/run/frac-hostro
    if mkdir -p "$ro" && mount -t 9p -o ro,trans=virtio,version=9p2000.L,access=any,msize=512000,cache=loose \
            "$RV_FAST_TAG" "$ro" 2>/dev/null; then
        for d in "${RV_FAST_DIRS[@]}"; do
            [ -d "$ro$d" ] && mount --bind "$ro$d" "$d"
        done
    else
        echo "vm-inner: cached read-only share '$RV_FAST_TAG' not mounted, Python will be slower" >&2
    fi
fi
export FRAC_VCAN_IN_VM=1
cd -- "$RV_CWD" 2>/dev/null || cd -- "$RV_REPO" || exit 1
"$RV_REPO/tests/hil/run-vcan.sh" "${RV_OPTS[@]}" -- "${RV_CMD[@]}"
rc=$?
echo "$rc" >"$jobdir/rc"
sync
exit "$rc"
