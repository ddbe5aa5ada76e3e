"""On-target tests: QEMU Cortex-M images vs their host twins, the Python SIL binding, and the firmware checks.

Not in the default pytest testpaths (tests/python); run explicitly (CI stage ``cross``):
    bash tests/target/run-all.sh          # = .venv/bin/python -m pytest -q tests/target
Skipped when the cross toolchain, QEMU or cmake is missing.

What must hold, bit for bit:

* every V line of every image (self-test, law vectors, ECU app cycle, AES/CMAC/SecOC, XCP slave, the ECU's XCP
  binding) is identical on the host
  twin, the Cortex-M4 (mps2-an386) and the Cortex-M0+ build (run on the microbit Cortex-M0);
* the law vectors replayed through the Python SIL binding (frac.firmware.FixedFracController,
  libfrac_sil.so) give the same V lines as the host twin: binding = host build = target;
* the cross builds link no float helper and no libm, and the controller / ECU app stay within the
  flash, RAM and stack budgets of firmware/ports/cortex-m/budgets.json (ctest of each cross build).
"""

from __future__ import annotations

import re
import shutil
import subprocess
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[2]
HERE = Path(__file__).resolve().parent
BUILD = ROOT / "build"
SUITES = ROOT / "firmware" / "ports" / "cortex-m" / "suites"

pytestmark = pytest.mark.skipif(
    not all(shutil.which(t) for t in ("arm-none-eabi-gcc", "qemu-system-arm", "cmake", "gcc")),
    reason="needs arm-none-eabi-gcc, qemu-system-arm, cmake and gcc",
)


def _run(cmd: list[str]) -> subprocess.CompletedProcess[str]:
    return subprocess.run(cmd, cwd=ROOT, capture_output=True, text=True, timeout=900)


@pytest.fixture(scope="module")
def built() -> str:
    """Build host twin + cm4 + cm0 and compare every image (one pass, reused below)."""
    res = _run(["bash", str(HERE / "compare-host-target.sh"), "-B", str(BUILD)])
    return res.stdout + res.stderr + f"\nexit status {res.returncode}\n"


def test_host_and_target_outputs_identical(built: str) -> None:
    assert "exit status 0" in built, built
    assert " 0 failed" in built, built
    # the law and ECU app suites ran on both targets (not just the harness images)
    for target in ("cm4", "cm0"):
        for image in ("frac_law_vectors", "frac_app_cycle", "frac_secoc", "frac_xcp_vectors", "frac_ecu_xcp_vectors"):
            assert re.search(rf"^ok +{target}/{image}: [1-9]\d* vectors identical", built, re.M), built


@pytest.mark.parametrize("target", ["cm4", "cm0"])
def test_ctest_on_target(built: str, target: str) -> None:
    # qemu runs, harness self-tests, no-float/libm check, size and stack budgets (required groups)
    res = _run(["ctest", "--test-dir", str(BUILD / f"target-{target}"), "--output-on-failure"])
    assert res.returncode == 0, res.stdout + res.stderr
    for name in (
        "frac_law_vectors.qemu",
        "frac_app_cycle.qemu",
        "frac_secoc.qemu",
        "frac_xcp_vectors.qemu",
        "frac_ecu_xcp_vectors.qemu",
        "frac_cm_size_budgets",
        "frac_cm_stack_budgets",
    ):
        assert re.search(rf"Test +#\d+: {re.escape(name)} \.+ +Passed", res.stdout), res.stdout


# --------------------------------------------------------------------------- SIL replay


def _fnv(h: int, word: int) -> int:
    return ((h ^ (word & 0xFFFFFFFF)) * 16777619) & 0xFFFFFFFF


#: frac_corner fields in struct order: what state_hash() of suites/law_vectors.c hashes
_HASH_FIELDS = (
    "q",
    "r",
    "rho_hat",
    "s_int",
    "status",
    "sigma",
    "lambda",
    "kd",
    "rho_d",
    "force_unsat",
    "z",
    "x_tilde",
    "x_tilde_dot",
    "xr_ddot",
    "force",
    "saturated",
    "index",
)


def _sil_replay() -> dict[str, list[str]]:
    """The law suite's V lines per case, computed through the Python SIL binding from the generator's data."""
    from frac.calibration import load_calibration
    from frac.codegen import target_vectors as tv_mod
    from frac.sil.law import FixedFracController

    cal = load_calibration()
    tv = tv_mod.build(cal)
    # the committed C vectors are exactly these (else the comparison below would be meaningless)
    committed = (SUITES / tv_mod.SOURCE_NAME).read_text(encoding="utf-8")
    assert committed == tv_mod.render_source(cal, tv), "stale suites/frac_target_vectors.c: run python -m frac.codegen"
    mode_names = {v: k for k, v in tv_mod.MODES.items()}
    out: dict[str, list[str]] = {}
    ctrl: FixedFracController | None = None
    for ci, case in enumerate(tv.cases):
        lines: list[str] = []
        n = 0
        for seg in (s for s in tv.segments if s.case_index == ci):
            if seg.action == tv_mod.ACTION_INIT or ctrl is None:
                ctrl = FixedFracController(cal, 1, mode=mode_names[seg.mode])
            elif seg.action == tv_mod.ACTION_RESET_ADAPTATION:
                ctrl.reset_adaptation()
            elif seg.action == tv_mod.ACTION_RESET:
                ctrl.reset()
            ctrl.set_mode(mode_names[seg.mode])
            for row in tv.raw[seg.first : seg.first + seg.steps]:
                force = ctrl.step_raw(row[None])[0]
                st = ctrl.raw_states()
                cols = np.stack([st[f][0].astype(np.int64) for f in _HASH_FIELDS], axis=1)  # (4, 17)
                h = 2166136261
                for w in cols.reshape(-1):
                    h = _fnv(h, int(w))
                h = _fnv(h, 0)  # controller status: no BAD_PARAMS / BAD_MODE in these cases
                h = _fnv(h, seg.mode)
                values = [*force.tolist(), *st["rho_hat"][0].tolist(), *st["status"][0].tolist(), h]
                lines.append(f"V {n} " + " ".join(str(int(v)) for v in values))
                n += 1
        out[case.name] = lines
    return out


def _v_lines_by_case(text: str) -> dict[str, list[str]]:
    out: dict[str, list[str]] = {}
    current: list[str] | None = None
    for line in text.splitlines():
        if line.startswith("T "):
            current = out.setdefault(line[2:], [])
        elif line.startswith("V ") and current is not None:
            current.append(line)
    return out


def test_sil_binding_equals_host_twin_on_law_vectors(built: str) -> None:
    host = BUILD / "target-host" / "frac_law_vectors"
    assert host.is_file(), built
    res = _run([str(host)])
    assert res.returncode == 0, res.stdout[-2000:]
    c_lines = _v_lines_by_case(res.stdout)
    sil = _sil_replay()
    compared = 0
    for case, lines in sil.items():
        assert case in c_lines, f"case {case} missing from the host twin's output"
        got = c_lines[case]
        assert len(got) == len(lines), f"{case}: {len(got)} V lines from C, {len(lines)} from the SIL replay"
        bad = [i for i, (a, b) in enumerate(zip(got, lines, strict=True)) if a != b]
        assert not bad, f"{case}: {len(bad)} steps differ, first {bad[0]}:\n  C   {got[bad[0]]}\n  SIL {lines[bad[0]]}"
        compared += len(lines)
    assert compared == 6300, compared
