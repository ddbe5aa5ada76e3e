"""The progress watchdog of tests/hil/run-vcan.sh (VM path), with a stand-in for vng that does not boot a VM.

The stand-in marks the boot, appends progress lines at a given pace like tests/hil/conftest.py does per
test, then either finishes (writes the exit status run-vcan.sh reads) or hangs. A slow but steady run must
pass however long its steps take; a run that stops making progress must end with exit 124 and a message
naming the last step, long before the backstop --timeout.
"""

from __future__ import annotations

import os
import shutil
import subprocess
import time
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
RUN_VCAN = ROOT / "tests" / "hil" / "run-vcan.sh"

FAKE_VNG = r"""#!/usr/bin/env bash
# stand-in for vng: no VM; marks the boot, writes progress, then finishes or hangs
while [ $# -gt 0 ]; do case $1 in --exec) cmd=$2; shift 2 ;; *) shift ;; esac; done
job=${cmd##* }
jobdir=$(dirname -- "$job")
: >"$jobdir/booted"
for i in $(seq 1 "$FAKE_STEPS"); do sleep "$FAKE_PACE"; echo "$i done: step$i passed" >>"$FRAC_VCAN_PROGRESS"; done
if [ "$FAKE_END" = hang ]; then sleep 600; fi
echo 0 >"$jobdir/rc"
"""


def _vm_prerequisites() -> bool:
    kernels = list(Path("/boot").glob("vmlinuz-*"))
    return bool(shutil.which("qemu-system-x86_64") and shutil.which("busybox") and kernels)


pytestmark = pytest.mark.skipif(not _vm_prerequisites(), reason="run-vcan.sh's VM checks need qemu, busybox, a kernel")


def _run(tmp_path: Path, steps: int, pace: float, end: str, **limits: str) -> tuple[int, str, float]:
    bin_dir = tmp_path / "bin"
    bin_dir.mkdir(exist_ok=True)
    vng = bin_dir / "vng"
    vng.write_text(FAKE_VNG)
    (bin_dir / "virtme-run").write_text("#!/bin/sh\nexit 1\n")
    for f in (vng, bin_dir / "virtme-run"):
        f.chmod(0o755)
    env = {**os.environ, "FRAC_VCAN_VNG": str(vng), "FAKE_STEPS": str(steps), "FAKE_PACE": str(pace),
           "FAKE_END": end, "FRAC_VCAN_FASTFS": "0", **limits}  # fmt: skip
    env.pop("FRAC_VCAN_IN_VM", None)
    t0 = time.monotonic()
    res = subprocess.run([str(RUN_VCAN), "--vm", "--results", str(tmp_path / "res"), "--timeout", "300", "--", "true"],
                         capture_output=True, text=True, env=env, timeout=120)  # fmt: skip
    return res.returncode, res.stderr, time.monotonic() - t0


def test_a_slow_but_steady_run_passes(tmp_path: Path) -> None:
    # steps of 2.5 s against a minimum stall limit of 2 s: the limit grows with the measured gap
    rc, err, _ = _run(tmp_path, 4, 2.5, "finish", FRAC_VCAN_STALL_MIN="2", FRAC_VCAN_STALL_FACTOR="3",
                      FRAC_VCAN_FIRST_TIMEOUT="10")  # fmt: skip
    assert rc == 0, err
    assert "TIMEOUT" not in err


def test_a_stalled_run_is_stopped_with_the_last_step_named(tmp_path: Path) -> None:
    rc, err, elapsed = _run(tmp_path, 3, 0.5, "hang", FRAC_VCAN_STALL_MIN="3", FRAC_VCAN_FIRST_TIMEOUT="10")
    assert rc == 124, err
    assert "TIMEOUT (progress watchdog): no progress for" in err
    assert "after 3 progress lines; last: 3 done: step3 passed" in err
    assert elapsed < 60  # the watchdog, not the 300 s backstop


def test_no_first_progress_is_its_own_limit(tmp_path: Path) -> None:
    rc, err, _ = _run(tmp_path, 0, 0, "hang", FRAC_VCAN_FIRST_TIMEOUT="3")
    assert rc == 124, err
    assert "FRAC_VCAN_FIRST_TIMEOUT" in err and "last: none yet" in err
