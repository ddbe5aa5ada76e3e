"""The compiled closed loop (frac.compiled_loop) against the Python loop of simulate: bit for bit.

Every recorded signal (states, derived outputs, forces, controller diagnostics) must be EQUAL
(``np.array_equal``), not close: the compiled loop calls the same kernels in the same order.
"""

from __future__ import annotations

import numpy as np
import pytest

from frac.calibration import load_calibration
from frac.compiled_loop import CompiledStep, compiled_step_of
from frac.controllers import make_controller
from frac.plant import Imperfections
from frac.road import make_road
from frac.simulate import ALL_SIGNALS, SimulationError, simulate

CAL = load_calibration()
ROAD = make_road("iso8608", CAL.vehicle, road_class="D")
IMPERFECT = [
    Imperfections(),
    Imperfections(coulomb_friction_n=(60.0, 60.0, 40.0, 40.0), friction_regularising_speed_m_per_s=0.05),
    Imperfections(payload_kg=120.0, payload_forward_m=-0.6, damper_scale=(0.5, 1.0, 1.0, 1.0)),
]


def _assert_identical(a: dict[str, np.ndarray], b: dict[str, np.ndarray]) -> None:
    assert list(a) == list(b)
    for name in a:
        assert a[name].shape == b[name].shape, name
        assert np.array_equal(a[name], b[name]), f"{name}: max |diff| {np.max(np.abs(a[name] - b[name]))}"


FIXED = pytest.param("frac-fixed", marks=pytest.mark.firmware)
CONTROLLERS = ["passive", "frac", "frac-dense", "frac-const-gains", FIXED]


@pytest.mark.parametrize("controller", CONTROLLERS)
def test_compiled_loop_is_bit_identical_to_the_python_loop(controller: str) -> None:
    fast = simulate(CAL, controller, ROAD, 0.4, imperfections=IMPERFECT)
    ref = simulate(CAL, controller, ROAD, 0.4, imperfections=IMPERFECT, loop="python")
    assert fast.settings["loop"] == "compiled"
    assert str(ref.settings["loop"]).startswith("python")
    assert set(ALL_SIGNALS) <= set(fast.signals)
    assert any(name.startswith("ctrl_") for name in fast.signals) == (controller != "passive")
    peak_force = np.max(np.abs(fast.signals["force_applied_n"]))
    assert peak_force == 0.0 if controller == "passive" else peak_force > 1.0
    _assert_identical(fast.signals, ref.signals)


@pytest.mark.parametrize("controller", ["frac", FIXED])
def test_per_car_roads_signal_subsets_and_no_diagnostics(controller: str) -> None:
    roads = [make_road("iso8608", CAL.vehicle, road_class="C", seed=s) for s in (1, 2)]
    record = ["roll_rad", "force_commanded_n", "pitch_acc_rad_s2", "bounce_m", "dynamic_tyre_force_n"]
    fast = simulate(CAL, controller, roads, 0.3, record=record, record_diagnostics=False)
    ref = simulate(CAL, controller, roads, 0.3, record=record, record_diagnostics=False, loop="python")
    assert list(fast.signals) == record
    _assert_identical(fast.signals, ref.signals)
    # the two cars drove different roads
    assert not np.array_equal(fast.signals["bounce_m"][:, 0], fast.signals["bounce_m"][:, 1])


def test_state_carries_over_like_the_python_loop() -> None:
    """A controller object run twice (reset in between) gives the same run: no state hides in the loop."""
    ctrl = make_controller("frac", CAL, 1)
    first = simulate(CAL, ctrl, ROAD, 0.2, record=["force_applied_n"])
    second = simulate(CAL, ctrl, ROAD, 0.2, record=["force_applied_n"])
    _assert_identical(first.signals, second.signals)


def test_progress_is_reported_up_to_the_end() -> None:
    seen: list[float] = []
    simulate(CAL, "passive", ROAD, 0.1, record=None, progress=seen.append)
    assert len(seen) >= 10
    assert seen == sorted(seen)
    assert seen[-1] == 1.0


def test_controllers_without_a_compiled_step_and_commands_run_in_python() -> None:
    assert str(simulate(CAL, "pid", ROAD, 0.05, record=None).settings["loop"]).startswith("python")
    run = simulate(CAL, "frac", ROAD, 0.05, record=None, commands=lambda k, c: None)
    assert run.settings["loop"] == "python (commands are called per period)"


def test_the_float_law_state_is_found() -> None:
    """Every state array of frac_law_step is found on FracController (else the loop would fall back)."""
    step = compiled_step_of(make_controller("frac", CAL, 2))
    assert isinstance(step, CompiledStep), step
    assert all(s.shape == (2, 4) for s in step.states)


def test_unknown_loop_and_signal_are_one_line_errors() -> None:
    with pytest.raises(SimulationError, match="loop must be"):
        simulate(CAL, "passive", ROAD, 0.05, loop="numba")
    with pytest.raises(SimulationError, match="unknown signal"):
        simulate(CAL, "passive", ROAD, 0.05, record=["bounce"])
