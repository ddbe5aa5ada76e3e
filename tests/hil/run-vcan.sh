#!/usr/bin/env bash
# run-vcan.sh - run a command with a SocketCAN virtual bus (vcan0) up.
#
#   tests/hil/run-vcan.sh [--results DIR] [--fd] [--timeout S] [--vm|--no-vm] -- COMMAND [ARG...]
#
# Path 1 (host):  vcan0 already exists and is up, or can be created here
#                 (modprobe vcan; ip link add dev vcan0 type vcan; as root or
#                 via password-less sudo) -> COMMAND runs directly.
# Path 2 (vm):    otherwise, if virtme-ng (vng), qemu, busybox and a kernel
#                 image whose /lib/modules/<ver>/ holds vcan.ko exist -> a
#                 throwaway VM is booted with the host's root read-only, DIR
#                 read-write, and COMMAND runs inside it as root (same PATH,
#                 cwd and selected environment; vcan0 set up there by path 1).
# Otherwise:      "SKIP: <reason>" and exit 77, or - with FRAC_REQUIRE_VCAN=1
#                 (CI) - "FAIL: <reason>" and exit 1.
#
# The exit status is COMMAND's (124 if the run timed out). COMMAND sees
# FRAC_VCAN_CHANNEL=vcan0, FRAC_VCAN_FD=0|1, FRAC_VCAN_RESULTS=DIR (absolute,
# the place for anything that must survive the run) and FRAC_VCAN_PATH=host|vm.
# Progress and timing go to stderr, prefixed "run-vcan:". See docs/hil-vcan.md.
#
# Options:
#   --results DIR  results directory, the only host folder writable from the VM
#                  (default: <repo>/build/hil-vcan)
#   --fd           CAN FD: vcan0 gets mtu 72
#   --timeout S    backstop limit for the whole run (default 600 for the VM path,
#                  none on the host path unless given); the VM path also has the
#                  progress watchdog below, which is what normally ends a stuck run
#   --vm           skip path 1 (exercise the VM path on a box that has vcan)
#   --no-vm        never boot a VM (path 1 or skip)
# Environment:
#   FRAC_REQUIRE_VCAN=1       no vcan is a failure, not a skip
#   FRAC_VCAN_PASS_ENV="A B"  extra variable names to carry into the VM
#   FRAC_VCAN_KERNEL=PATH     kernel image for the VM (default: the running
#                             kernel's, else the newest /boot/vmlinuz-* with vcan.ko)
#   FRAC_VCAN_VNG=PATH        vng executable (default: PATH, then <repo>/.venv/bin)
#   FRAC_VCAN_KVM=1           let qemu use KVM (default: TCG, KVM hangs on some hosts)
#   FRAC_VCAN_CPUS / FRAC_VCAN_MEMORY   VM size (default 2 / 2G)
#   FRAC_VCAN_OVERLAY_REPO=0  keep the repo read-only in the VM (default: a
#                             throwaway overlay makes it writable, changes are lost)
#   FRAC_VCAN_VNG_OPTS="..."  extra vng options (word-split)
# Progress watchdog (VM path): COMMAND may append one line per step of work to
# $FRAC_VCAN_PROGRESS (a file in DIR; tests/hil/conftest.py writes one line per
# finished test). The VM is stopped, with a message naming the last step, when
#   - it has not booted after FRAC_VCAN_BOOT_TIMEOUT s (default 900),
#   - no progress line came FRAC_VCAN_FIRST_TIMEOUT s after the boot (default
#     600: interpreter start-up, imports and collection under TCG), or
#   - after that, no new line for max(FRAC_VCAN_STALL_MIN (default 180),
#     FRAC_VCAN_STALL_FACTOR (default 4) x the longest gap seen so far) s.
# A loaded machine makes every step slower by the same factor, so the limits
# scale with the measured pace instead of being a tight wall clock.

set -u

SELF=$(readlink -f -- "${BASH_SOURCE[0]}")
HIL_DIR=$(dirname -- "$SELF")
REPO=$(cd -- "$HIL_DIR/../.." && pwd -P)
IFACE=vcan0

log() { printf 'run-vcan: %s\n' "$*" >&2; }
die() { log "error: $*"; exit 2; }
usage() { sed -n '2,/^$/{s/^# \{0,1\}//;p}' "$SELF" >&2; exit "${1:-2}"; }

# ---------------------------------------------------------------- arguments
RESULTS=""
FD=0
TIMEOUT=""
MODE=auto
while [ $# -gt 0 ]; do
    case $1 in
        --results) [ $# -ge 2 ] || die "--results needs a directory"; RESULTS=$2; shift 2 ;;
        --results=*) RESULTS=${1#*=}; shift ;;
        --timeout) [ $# -ge 2 ] || die "--timeout needs seconds"; TIMEOUT=$2; shift 2 ;;
        --timeout=*) TIMEOUT=${1#*=}; shift ;;
        --fd) FD=1; shift ;;
        --vm) MODE=vm; shift ;;
        --no-vm) MODE=host; shift ;;
        -h|--help) usage 0 ;;
        --) shift; break ;;
        -*) die "unknown option $1 (see --help)" ;;
        *) break ;;
    esac
done
[ $# -gt 0 ] || die "no command given (usage: run-vcan.sh [options] -- COMMAND [ARG...])"
if [ -n "$TIMEOUT" ]; then
    [[ $TIMEOUT =~ ^[0-9]+$ && $TIMEOUT -gt 0 ]] || die "--timeout wants a positive whole number of seconds, not '$TIMEOUT'"
fi

IN_VM=${FRAC_VCAN_IN_VM:-0}
[ "$IN_VM" = 1 ] && MODE=host

RESULTS=${RESULTS:-$REPO/build/hil-vcan}
mkdir -p -- "$RESULTS" || die "cannot create results directory $RESULTS"
RESULTS=$(cd -- "$RESULTS" && pwd -P)

# Same tools on both paths: the repo's venv (if any) comes first on PATH.
if [ -x "$REPO/.venv/bin/python" ]; then
    case ":$PATH:" in
        *":$REPO/.venv/bin:"*) ;;
        *) PATH="$REPO/.venv/bin:$PATH" ;;
    esac
    export VIRTUAL_ENV="${VIRTUAL_ENV:-$REPO/.venv}"
fi
export PATH
export FRAC_VCAN_CHANNEL=$IFACE FRAC_VCAN_FD=$FD FRAC_VCAN_RESULTS=$RESULTS
export FRAC_VCAN_PROGRESS=${FRAC_VCAN_PROGRESS:-$RESULTS/progress.log}

now() { date +%s.%N; }
secs() { awk -v a="$1" -v b="$2" 'BEGIN { printf "%.1f", b - a }'; }

# ---------------------------------------------------------------- path 1: vcan on this machine
as_root() {
    if [ "$(id -u)" = 0 ]; then
        "$@"
    elif command -v sudo >/dev/null 2>&1 && sudo -n true 2>/dev/null; then
        sudo -n "$@"
    else
        echo "not root and no password-less sudo for: $*" >&2
        return 1
    fi
}

LOCAL_REASON=""
# Leaves vcan0 up (mtu 72 with --fd) or sets LOCAL_REASON and fails.
setup_local() {
    local err mtu flags
    if ! command -v ip >/dev/null 2>&1; then
        LOCAL_REASON="no 'ip' command (iproute2)"; return 1
    fi
    if ! ip link show dev "$IFACE" >/dev/null 2>&1; then
        as_root modprobe vcan >/dev/null 2>&1 || true   # may be built in, or already loaded
        if ! err=$(as_root ip link add dev "$IFACE" type vcan 2>&1); then
            if ! ip link show dev "$IFACE" >/dev/null 2>&1; then   # lost a race? fine
                LOCAL_REASON="cannot create $IFACE: ${err//$'\n'/ } (kernel without CONFIG_CAN_VCAN, or not root)"
                return 1
            fi
        else
            log "created $IFACE"
        fi
    fi
    if ! ip -d link show dev "$IFACE" 2>/dev/null | grep -qw vcan; then
        LOCAL_REASON="$IFACE exists but is not a vcan device"; return 1
    fi
    mtu=$(cat "/sys/class/net/$IFACE/mtu")
    if [ "$FD" = 1 ] && [ "$mtu" != 72 ]; then
        if ! err=$( { as_root ip link set dev "$IFACE" down && as_root ip link set dev "$IFACE" mtu 72; } 2>&1); then
            LOCAL_REASON="cannot set $IFACE mtu 72 for CAN FD: ${err//$'\n'/ }"; return 1
        fi
        log "set $IFACE mtu 72 (CAN FD)"
    fi
    flags=$(cat "/sys/class/net/$IFACE/flags")
    if (( (flags & 1) == 0 )); then
        if ! err=$(as_root ip link set dev "$IFACE" up 2>&1); then
            LOCAL_REASON="cannot bring $IFACE up: ${err//$'\n'/ }"; return 1
        fi
    fi
    return 0
}

run_local() {
    local where=host t0 rc
    [ "$IN_VM" = 1 ] && where=vm
    export FRAC_VCAN_PATH=$where
    log "path=$where: $IFACE up, mtu $(cat "/sys/class/net/$IFACE/mtu"), running: $*"
    t0=$(now)
    if [ -n "$TIMEOUT" ]; then
        timeout --kill-after=10 "$TIMEOUT" "$@" <&0 &
        local child=$!
        trap 'kill -TERM "$child" 2>/dev/null' INT TERM HUP
        wait "$child"; rc=$?
        while kill -0 "$child" 2>/dev/null; do wait "$child"; rc=$?; done
        trap - INT TERM HUP
        [ "$rc" = 124 ] && log "TIMEOUT: command still running after ${TIMEOUT}s, killed"
    else
        "$@"; rc=$?
    fi
    log "path=$where: command exit $rc after $(secs "$t0" "$(now)")s"
    return "$rc"
}

if [ "$MODE" != vm ]; then
    if setup_local; then
        run_local "$@"
        exit $?
    fi
    if [ "$IN_VM" = 1 ]; then
        log "FAIL: inside the VM, but $LOCAL_REASON"
        exit 1
    fi
else
    LOCAL_REASON="--vm given"
fi

# ---------------------------------------------------------------- path 2: a throwaway VM
VM_REASON=""
VNG="" KERNEL="" KVER=""

find_kernel() {
    local img v cands=()
    if [ -n "${FRAC_VCAN_KERNEL:-}" ]; then
        cands=("$FRAC_VCAN_KERNEL")
    else
        for img in /boot/vmlinuz-*; do [ -e "$img" ] && cands+=("$img"); done
        [ ${#cands[@]} -gt 1 ] && mapfile -t cands < <(printf '%s\n' "${cands[@]}" | sort -rV)
        [ -e "/boot/vmlinuz-$(uname -r)" ] && cands=("/boot/vmlinuz-$(uname -r)" "${cands[@]}")
    fi
    for img in "${cands[@]}"; do
        v=${img##*/vmlinuz-}
        [ -r "$img" ] || continue
        if [ -d "/lib/modules/$v" ] && [ -n "$(find "/lib/modules/$v" -name 'vcan.ko*' -print -quit 2>/dev/null)" ]; then
            KERNEL=$img KVER=$v
            return 0
        fi
    done
    if [ ${#cands[@]} -eq 0 ]; then
        VM_REASON="no kernel image /boot/vmlinuz-* (apt install linux-image-amd64)"
    else
        VM_REASON="no readable kernel image with /lib/modules/<ver>/…/vcan.ko among: ${cands[*]}"
    fi
    return 1
}

check_vm() {
    local q
    if [ -n "${FRAC_VCAN_VNG:-}" ]; then
        VNG=$FRAC_VCAN_VNG
    else
        VNG=$(command -v vng 2>/dev/null || true)
        [ -z "$VNG" ] && [ -x "$REPO/.venv/bin/vng" ] && VNG=$REPO/.venv/bin/vng
    fi
    if [ -z "$VNG" ] || [ ! -x "$VNG" ]; then
        VM_REASON="vng (virtme-ng) not found (pip install virtme-ng into $REPO/.venv)"; return 1
    fi
    if [ ! -x "$(dirname -- "$VNG")/virtme-run" ] && ! command -v virtme-run >/dev/null 2>&1; then
        VM_REASON="virtme-run (part of virtme-ng) not found next to $VNG"; return 1
    fi
    q="qemu-system-$(uname -m)"
    command -v "$q" >/dev/null 2>&1 || { VM_REASON="$q not found (apt install qemu-system-x86)"; return 1; }
    command -v busybox >/dev/null 2>&1 || { VM_REASON="busybox not found (apt install busybox-static)"; return 1; }
    find_kernel || return 1
    case $RESULTS in
        *[,=[:space:]]*) VM_REASON="results directory '$RESULTS' has a comma, '=' or blank, which vng/qemu cannot share"; return 1 ;;
    esac
    return 0
}

if [ "$MODE" = host ] || ! check_vm; then
    [ "$MODE" = host ] && VM_REASON="--no-vm given"
    reason="no vcan on this machine ($LOCAL_REASON) and no VM fallback ($VM_REASON)"
    if [ "${FRAC_REQUIRE_VCAN:-0}" = 1 ]; then
        echo "FAIL: $reason [FRAC_REQUIRE_VCAN=1]" >&2
        exit 1
    fi
    echo "SKIP: $reason"
    exit 77
fi

# Variables carried into the VM. Deliberately a list, not the whole
# environment: the job file lands in the results directory, and CI secrets
# must not. Add names with FRAC_VCAN_PASS_ENV.
pass_var() {
    case $1 in
        PATH|VIRTUAL_ENV|HOME|USER|LOGNAME|LANG|LANGUAGE|TZ|TERM|COLUMNS|NO_COLOR|FORCE_COLOR) return 0 ;;
        CI|GITHUB_ACTIONS|GITHUB_WORKSPACE|CC|CXX|CFLAGS|CXXFLAGS|LDFLAGS|CMAKE_*|MAKEFLAGS) return 0 ;;
        PYTHONPATH|PYTHONHASHSEED|PYTHONUNBUFFERED|PYTHONWARNINGS|PYTHONFAULTHANDLER|PYTEST_ADDOPTS) return 0 ;;
        LC_*|FRAC_*|NUMBA_*|HYPOTHESIS_*|CAN_*) return 0 ;;
    esac
    case " ${FRAC_VCAN_PASS_ENV:-} " in *" $1 "*) return 0 ;; esac
    return 1
}

# Trees that get the cached read-only mount in the VM: the venv and the real
# interpreter prefix behind it (not /usr: the VM's /usr overlay stays writable).
fast_dirs=()
if [ -d "$REPO/.venv" ]; then
    fast_dirs+=("$(readlink -f -- "$REPO/.venv")")
    home=$(sed -n 's/^home *= *//p' "$REPO/.venv/pyvenv.cfg" 2>/dev/null | head -n 1)
    if [ -n "$home" ]; then
        prefix=$(readlink -f -- "$home/..")
        case $prefix in /|/usr|/usr/local|"") ;; *) fast_dirs+=("$prefix") ;; esac
    fi
fi

JOBDIR=$(mktemp -d "$RESULTS/.run-vcan.XXXXXX") || die "cannot write to $RESULTS"
# shellcheck disable=SC2329  # used by the trap
cleanup_job() { rm -rf -- "$JOBDIR"; }
trap cleanup_job EXIT
JOB=$JOBDIR/job.sh
{
    echo "# generated by run-vcan.sh; sourced by vm-inner.sh inside the VM"
    for name in $(compgen -e); do
        pass_var "$name" && printf 'export %s=%q\n' "$name" "${!name}"
    done
    printf 'export PYTHONDONTWRITEBYTECODE=1\n'
    [ -z "${NUMBA_CACHE_DIR:-}" ] && printf 'export NUMBA_CACHE_DIR=%q\n' "$RESULTS/numba-cache"
    printf 'RV_REPO=%q\n' "$REPO"
    printf 'RV_CWD=%q\n' "$PWD"
    printf 'RV_OPTS=(--results %q' "$RESULTS"
    [ "$FD" = 1 ] && printf ' --fd'
    printf ')\n'
    printf 'RV_CMD=('; printf ' %q' "$@"; printf ' )\n'
    if [ "${FRAC_VCAN_FASTFS:-1}" = 1 ]; then
        printf 'RV_FAST_TAG=frac_hostro\nRV_FAST_DIRS=('; printf ' %q' "${fast_dirs[@]}"; printf ' )\n'
    fi
} >"$JOB"

TIMEOUT=${TIMEOUT:-600}
vng_args=(--disable-microvm --force-9p --memory "${FRAC_VCAN_MEMORY:-2G}" --cpus "${FRAC_VCAN_CPUS:-2}"
          --user root --rwdir "$RESULTS" --run "$KERNEL")
[ "${FRAC_VCAN_KVM:-0}" = 1 ] || vng_args=(--disable-kvm "${vng_args[@]}")
# A throwaway overlay makes the repo writable inside the VM (pytest and
# hypothesis caches, scratch builds); only the results dir reaches the host.
[ "${FRAC_VCAN_OVERLAY_REPO:-1}" = 1 ] && vng_args+=(--overlay-rwdir "$REPO")
# Python under TCG spends much of its start-up in uncached 9p lookups: a second,
# read-only share of / with cache=loose is bind-mounted by vm-inner.sh over the
# interpreter and venv trees (they do not change during a run). ~2-4x faster imports.
if [ "${FRAC_VCAN_FASTFS:-1}" = 1 ]; then
    vng_args+=(--qemu-opts="-fsdev local,id=fracro,path=/,security_model=none,readonly=on,multidevs=remap -device virtio-9p-pci,fsdev=fracro,mount_tag=frac_hostro")
fi
# shellcheck disable=SC2206  # word splitting wanted
[ -n "${FRAC_VCAN_VNG_OPTS:-}" ] && vng_args+=(${FRAC_VCAN_VNG_OPTS})
inner=$(printf '%q %q' "$HIL_DIR/vm-inner.sh" "$JOB")

accel=TCG; [ "${FRAC_VCAN_KVM:-0}" = 1 ] && accel=KVM
log "path=vm: no local vcan ($LOCAL_REASON); booting kernel $KVER under $accel with $VNG (timeout ${TIMEOUT}s)"
T0=$(now)
# timeout(1) runs vng in its own process group and, on expiry or when we pass
# on SIGTERM, signals the whole group (vng, virtme-run, qemu): nothing is left.
# stdin is /dev/null: the VM's console must not fight the terminal.
# qemu reopens /proc/self/fd/1 and /2: were they one regular file (cmd >log 2>&1)
# the two opens would overwrite each other. Hand it pipes, copied on by cat.
exec 3> >(exec cat) ; CAT_OUT=$!
exec 4> >(exec cat >&2) ; CAT_ERR=$!
PATH="$(dirname -- "$VNG"):$PATH" timeout --kill-after=15 "$TIMEOUT" \
    "$VNG" "${vng_args[@]}" --exec "bash $inner" </dev/null >&3 2>&4 &
TPID=$!
INTERRUPTED=0
trap 'INTERRUPTED=1; log "interrupted, stopping the VM"; kill -TERM "$TPID" 2>/dev/null' INT TERM HUP
# ---- progress watchdog (see the header): limits from the measured pace, not a fixed wall
STALLED=""
watchdog() {
    local boot_limit=${FRAC_VCAN_BOOT_TIMEOUT:-900} first_limit=${FRAC_VCAN_FIRST_TIMEOUT:-1200}
    local stall_min=${FRAC_VCAN_STALL_MIN:-180} factor=${FRAC_VCAN_STALL_FACTOR:-4}
    local t_boot="" t_last="" lines=0 n gap max_gap=0 limit now_s last_line
    while kill -0 "$TPID" 2>/dev/null; do
        sleep 1
        now_s=$(date +%s)
        if [ -z "$t_boot" ]; then
            if [ -e "$JOBDIR/booted" ]; then
                t_boot=$now_s; t_last=$now_s
            elif (( now_s - ${T0%.*} > boot_limit )); then
                STALLED="the VM did not boot within ${boot_limit}s (FRAC_VCAN_BOOT_TIMEOUT)"; break
            fi
            continue
        fi
        n=0; [ -f "$FRAC_VCAN_PROGRESS" ] && n=$(wc -l <"$FRAC_VCAN_PROGRESS")
        if (( n > lines )); then
            if (( lines > 0 )); then gap=$(( now_s - t_last )); (( gap > max_gap )) && max_gap=$gap; fi
            lines=$n; t_last=$now_s
            continue
        fi
        if (( lines == 0 )); then
            limit=$first_limit
        else
            limit=$(( factor * max_gap )); (( limit < stall_min )) && limit=$stall_min
        fi
        if (( now_s - t_last > limit )); then
            last_line="none yet"; (( lines > 0 )) && last_line=$(tail -n 1 "$FRAC_VCAN_PROGRESS")
            STALLED="no progress for $(( now_s - t_last ))s (limit ${limit}s: "
            if (( lines == 0 )); then STALLED+="FRAC_VCAN_FIRST_TIMEOUT"; else STALLED+="${factor} x the longest gap ${max_gap}s, at least ${stall_min}s"; fi
            STALLED+=") after ${lines} progress lines; last: ${last_line}"
            break
        fi
    done
}
rm -f -- "$FRAC_VCAN_PROGRESS"
watchdog
if [ -n "$STALLED" ]; then
    log "TIMEOUT: $STALLED; stopping the VM"
    kill -TERM "$TPID" 2>/dev/null
fi
wait "$TPID"; VNG_RC=$?
while kill -0 "$TPID" 2>/dev/null; do wait "$TPID"; VNG_RC=$?; done
trap - INT TERM HUP
if ps -e -o pgid=,stat= | awk -v g="$TPID" '$1 == g && $2 !~ /^Z/ { found = 1 } END { exit !found }'; then
    kill -KILL -- "-$TPID" 2>/dev/null
    log "sent SIGKILL to VM processes still exiting"
fi
exec 3>&- 4>&-
wait "$CAT_OUT" "$CAT_ERR" 2>/dev/null
T_END=$(now)

mtime() { [ -e "$1" ] && stat -c %.9Y -- "$1"; }
T_BOOT=$(mtime "$JOBDIR/booted" || true)
T_RC=$(mtime "$JOBDIR/rc" || true)
timing="total $(secs "$T0" "$T_END")s"
if [ -n "$T_BOOT" ]; then
    timing="boot $(secs "$T0" "$T_BOOT")s, $timing"
    [ -n "$T_RC" ] && timing="$timing (command+vcan setup $(secs "$T_BOOT" "$T_RC")s, shutdown $(secs "$T_RC" "$T_END")s)"
fi

if [ -s "$JOBDIR/rc" ]; then
    RC=$(cat "$JOBDIR/rc")
    log "path=vm: command exit $RC; $timing"
    exit "$RC"
fi
if [ -n "$STALLED" ]; then
    log "TIMEOUT (progress watchdog): $STALLED; $timing"
    exit 124
fi
if [ "$INTERRUPTED" = 1 ]; then
    log "interrupted: VM stopped before the command finished; $timing"
    exit 130
fi
case $VNG_RC in
    124|137) log "TIMEOUT: VM run exceeded ${TIMEOUT}s and was killed; $timing"; exit 124 ;;
esac
if [ -z "$T_BOOT" ]; then
    log "FAIL: the VM did not come up (vng exit $VNG_RC); $timing"
else
    log "FAIL: the VM ended before the command finished (vng exit $VNG_RC); $timing"
fi
[ "$VNG_RC" = 0 ] && VNG_RC=1
exit "$VNG_RC"
