#!/usr/bin/env bash
# run-hil-tests.sh - the `hil` stage of .ci/test.sh: the HIL tests over a REAL vcan0.
#
#   bash tests/hil/run-hil-tests.sh [PYTEST_ARG...]
#
# 1. On the host: build frac-ecu (CMake, build/host), libfrac_sil.so (build/sil), tests/hil/attack_vcan.c and the numba cache
#    (generic CPU, in the results folder), so nothing is compiled inside the VM; the paths go in as
#    FRAC_ECU, FRAC_SIL_LIBRARY, FRAC_ATTACK_VCAN, NUMBA_CACHE_DIR (with NUMBA_CPU_NAME=generic).
# 2. ONE tests/hil/run-vcan.sh call (one VM boot where the kernel has no vcan) running ONE pytest
#    session over tests/hil/test_hil_vcan.py (PYTEST_ARG... are appended, e.g. -k realtime).
# 3. Verdict: the session must have written its marker $RESULTS/hil-vcan-session.json with a real
#    vcan path, at least one passed test and no failed or skipped one. A skip of the whole run
#    (exit 77: no vcan and no VM) passes only without FRAC_REQUIRE_VCAN=1; CI sets it.
#
# Environment: FRAC_REQUIRE_VCAN=1 (CI), FRAC_HIL_RESULTS (default build/hil-tests; emptied first),
# FRAC_HIL_TIMEOUT (backstop seconds for the whole VM run, default 3600; a stuck run is ended much
# earlier by run-vcan.sh's progress watchdog: one progress line per finished test, limits scaled by the
# measured pace, see FRAC_VCAN_STALL_* there), and everything run-vcan.sh reads.
# Exit: 0 passed, 1 failed, 77 skipped.
set -uo pipefail
ROOT=$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd -P)
cd "$ROOT" || exit 1
PY=$ROOT/.venv/bin/python
[ -x "$PY" ] || PY=python3
RESULTS=${FRAC_HIL_RESULTS:-$ROOT/build/hil-tests}
MARKER=$RESULTS/hil-vcan-session.json
REQUIRE=${FRAC_REQUIRE_VCAN:-0}

say() { printf 'run-hil-tests: %s\n' "$*" >&2; }
fail() { say "FAIL: $*"; exit 1; }

t0=$(date +%s)
rm -rf -- "$RESULTS" && mkdir -p -- "$RESULTS" || fail "cannot create $RESULTS"

# ---------------------------------------------------------------- 1. build on the host
# The numba kernels are compiled here too, for a GENERIC x86-64 CPU into the results folder, where
# the VM finds them (same paths, same sources): under TCG compiling them costs about a minute.
export NUMBA_CACHE_DIR=${NUMBA_CACHE_DIR:-$RESULTS/numba-cache} NUMBA_CPU_NAME=${NUMBA_CPU_NAME:-generic}
paths=$("$PY" - <<'EOF'
from frac.calibration import load_calibration
from frac.sil.library import find_library
from frac.hil import HilConfig, run_hil
from frac.hil.ecu_process import find_ecu
from frac.road import make_road
from frac.simulate import simulate

print(find_ecu())
print(find_library())
cal = load_calibration()
simulate(cal, "frac-fixed", make_road("ramp", cal.vehicle), 0.01)
run_hil(cal, HilConfig(road=make_road("ramp", cal.vehicle), duration_s=0.01))
EOF
) || fail "building frac-ecu / libfrac_sil.so / the numba cache failed (see above)"
FRAC_ECU=$(sed -n 1p <<<"$paths")
FRAC_SIL_LIBRARY=$(sed -n 2p <<<"$paths")
# the attack tool of the vcan tests (C: timed work in the VM must not be Python), built here too
FRAC_ATTACK_VCAN=$RESULTS/attack_vcan
cc -O2 -std=c99 -Ifirmware/include -Ifirmware/generated tests/hil/attack_vcan.c firmware/src/frac_e2e.c \
    firmware/src/frac_aes.c firmware/src/frac_cmac.c firmware/src/frac_secoc.c firmware/keys/frac_secoc_dev_key.c \
    -o "$FRAC_ATTACK_VCAN" || fail "building tests/hil/attack_vcan.c failed"
export FRAC_ECU FRAC_SIL_LIBRARY FRAC_ATTACK_VCAN
say "frac-ecu $FRAC_ECU, SIL library $FRAC_SIL_LIBRARY, attack tool $FRAC_ATTACK_VCAN, numba cache $NUMBA_CACHE_DIR (ready in $(($(date +%s) - t0)) s)"

# ---------------------------------------------------------------- 2. one VM (or host) run, one pytest session
tests/hil/run-vcan.sh --fd --results "$RESULTS" --timeout "${FRAC_HIL_TIMEOUT:-3600}" -- \
    python -m pytest -q -p no:cacheprovider -o addopts="" -rfEs \
    --junitxml="$RESULTS/junit.xml" tests/hil/test_hil_vcan.py "$@"
rc=$?

# ---------------------------------------------------------------- 3. verdict
if [ "$rc" = 77 ]; then
    [ "$REQUIRE" = 1 ] && fail "the vcan HIL tests were skipped (no vcan, no VM) but FRAC_REQUIRE_VCAN=1"
    say "SKIP: no vcan and no VM here; the vcan HIL tests did not run"
    exit 77
fi
[ -f "$MARKER" ] || fail "pytest exit $rc and no $MARKER: the vcan HIL tests did not run"
verdict=$("$PY" - "$MARKER" "$rc" <<'EOF'
import json
import sys

doc = json.load(open(sys.argv[1], encoding="utf-8"))
rc = int(sys.argv[2])
problems = []
if doc.get("vcan_path") not in ("host", "vm") or not doc.get("vcan_present"):
    problems.append(f"no real vcan in the session (FRAC_VCAN_PATH={doc.get('vcan_path')!r})")
if doc.get("passed", 0) < 1:
    problems.append("no test passed")
if doc.get("failed", 0):
    problems.append(f"{doc['failed']} failed")
if doc.get("skipped", 0):
    problems.append(f"{doc['skipped']} skipped")
if rc != 0:
    problems.append(f"pytest exit status {rc}")
summary = f"{doc.get('passed', 0)} passed on vcan ({doc.get('vcan_path')}, kernel {doc.get('kernel')}) in {doc.get('duration_s')} s"
print(("FAIL: " + "; ".join(problems) + f" [{summary}]") if problems else summary)
EOF
) || fail "cannot read $MARKER"
case $verdict in
    FAIL:*) fail "${verdict#FAIL: }" ;;
esac
say "ok: $verdict; stage $(($(date +%s) - t0)) s; results in $RESULTS"
exit 0
