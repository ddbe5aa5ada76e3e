"""The numba kernels as written (JIT disabled: CPython and numpy run the source) equal the compiled ones, bit for bit.

numba compiles the plant (RK4, sensors, derived outputs), the fuzzy sets and centroids, the float law,
FLC, PID and the compiled closed loop (passive, float law, the C law over ctypes). What the compiled code
does must be what the source says: no fast-math reassociation, no integer/float typing surprise, no
branch numba types differently from Python. A child process runs the workload of
tests/python/interpreted_kernels.py with ``NUMBA_DISABLE_JIT=1``; this process runs it compiled; every
recorded signal of every closed loop and every fuzzy gain must be EQUAL (``np.array_equal``).

Under pytest-cov the child is measured too (``coverage run --parallel-mode`` into the same data file,
which pytest-cov combines at the end): the kernels' lines are otherwise invisible to coverage, since
compiled code never runs their Python lines.
"""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from interpreted_kernels import CONTROLLERS, LAW_RHO_MAX, workload

import coverage
from frac import plant

DRIVER = Path(__file__).resolve().with_name("interpreted_kernels.py")


def _child_command(out: Path) -> list[str]:
    """``python DRIVER out --fixed``, under ``coverage run`` into this run's data when coverage measures us."""
    cov = coverage.Coverage.current()
    if cov is None:
        return [sys.executable, str(DRIVER), str(out), "--fixed"]
    cmd = [sys.executable, "-m", "coverage", "run", "--parallel-mode",
           f"--data-file={os.path.abspath(cov.config.data_file)}"]  # fmt: skip
    if cov.config.source:
        cmd.append(f"--source={','.join(cov.config.source)}")
    if cov.config.branch:
        cmd.append("--branch")
    if isinstance(cov.config.config_file, str):
        cmd.append(f"--rcfile={cov.config.config_file}")
    return [*cmd, str(DRIVER), str(out), "--fixed"]


@pytest.fixture(scope="module")
def interpreted(tmp_path_factory: pytest.TempPathFactory) -> dict[str, np.ndarray]:
    out = tmp_path_factory.mktemp("interpreted") / "interpreted.npz"
    env = os.environ | {"NUMBA_DISABLE_JIT": "1"}
    res = subprocess.run(_child_command(out), env=env, capture_output=True, text=True, timeout=600, check=False)
    assert res.returncode == 0, res.stderr[-2000:]
    with np.load(out) as data:
        return {k: data[k] for k in data.files}


@pytest.fixture(scope="module")
def compiled() -> dict[str, np.ndarray]:
    assert hasattr(plant.rk4_step, "py_func"), "this process must run the compiled kernels"
    return workload(fixed=True)


def _assert_equal(a: dict[str, np.ndarray], b: dict[str, np.ndarray], prefixes: tuple[str, ...]) -> None:
    keys = [k for k in b if k.startswith(prefixes)]
    assert keys and [k for k in a if k.startswith(prefixes)] == keys
    for k in keys:
        assert a[k].shape == b[k].shape, k
        assert np.array_equal(a[k], b[k]), f"{k}: max |interpreted - compiled| {np.max(np.abs(a[k] - b[k]))}"


def test_the_child_really_ran_interpreted(interpreted: dict[str, np.ndarray]) -> None:
    assert not bool(interpreted["jit/compiled"][0]), "NUMBA_DISABLE_JIT=1 left the kernels compiled"
    assert str(interpreted["loop/frac"][0]) == "compiled"  # the compiled loop's code path, run as Python


@pytest.mark.parametrize("controller", CONTROLLERS)
def test_interpreted_closed_loop_equals_compiled_bit_for_bit(
    interpreted: dict[str, np.ndarray], compiled: dict[str, np.ndarray], controller: str
) -> None:
    _assert_equal(interpreted, compiled, (f"{controller}/", f"loop/{controller}"))
    force = compiled[f"{controller}/force_applied_n"]
    peak = float(np.max(np.abs(force)))
    assert peak == 0.0 if controller == "passive" else peak > 1.0, "the loop must exercise the law"
    # the two cars differ (friction, payload, weak damper): the per-car parameter rows are used
    bounce = compiled[f"{controller}/bounce_m"]
    assert not np.array_equal(bounce[:, 0], bounce[:, 1])


@pytest.mark.firmware
def test_interpreted_fixed_point_loop_equals_compiled_bit_for_bit(
    interpreted: dict[str, np.ndarray], compiled: dict[str, np.ndarray]
) -> None:
    _assert_equal(interpreted, compiled, ("frac-fixed/", "loop/frac-fixed"))
    assert float(np.max(np.abs(compiled["frac-fixed/force_applied_n"]))) > 1.0


def test_interpreted_fuzzy_sets_equal_compiled_bit_for_bit(
    interpreted: dict[str, np.ndarray], compiled: dict[str, np.ndarray]
) -> None:
    _assert_equal(interpreted, compiled, ("fam/", "flc/", "centroid"))
    kp = compiled["fam/kp"]
    assert np.ptp(kp) > 0.0 and np.all(np.isfinite(kp)), "the schedule must vary over the grid"
    # the clipped union of the symmetric sets with heights (a, 1-a, a^2) has its centroid in the support
    assert np.all(np.abs(compiled["centroid"]) <= 1.0)


def test_interpreted_law_kernel_equals_compiled_in_every_mode(
    interpreted: dict[str, np.ndarray], compiled: dict[str, np.ndarray], calibration
) -> None:
    _assert_equal(interpreted, compiled, ("law/",))
    limit = calibration.actuator.force_limit_n
    passive, constant, fuzzy = (compiled[f"law/frac/{m}"] for m in ("passive", "constant-gains", "fuzzy"))
    assert np.all(passive[..., -2] == 0.0), "passive mode commands no force"
    assert np.all(passive[..., -1] == 0.0), "passive mode adapts nothing"
    for rec in (constant, fuzzy, compiled["law/frac-dense/fuzzy"]):
        force, rho_hat = rec[..., -2], rec[..., -1]
        assert np.max(np.abs(force)) == limit, "beyond the travel the force saturates at the limit, exactly"
        assert np.max(rho_hat) == LAW_RHO_MAX and np.min(rho_hat) >= 0.0, "rho_hat is projected onto its bound"
    assert np.ptp(constant[..., 1]) == 0.0 < np.ptp(fuzzy[..., 1]), "lambda is constant, or scheduled by the FAM"


def test_interpreted_plant_kernels_equal_compiled(
    interpreted: dict[str, np.ndarray], compiled: dict[str, np.ndarray]
) -> None:
    _assert_equal(interpreted, compiled, ("plant/",))
    # one period of one sub-step is one RK4 step; a non-finite force or road is refused with its code
    assert np.array_equal(compiled["plant/advance"], compiled["plant/rk4_step"])
    assert list(compiled["plant/advance_codes"]) == [0, 1, 2]
