"""HIL contracts that must hold on every bus: :class:`HilBusCases` is run here on python-can's ``virtual``
bus (in-process ECU, no kernel CAN) and by tests/hil/test_hil_vcan.py on a real vcan0 against the
``frac-ecu`` process; :class:`HilAttackCases` (the attacks through the plant's fault kinds) here only
(on vcan0, tests/hil/attack_vcan.c makes them in C). Numbers asserted come from docs/ecu.md (timeouts
after 3 missed steps, recovery after 10 good frames, leaky bucket +2/-1 up to 8, status every 10th step)
and from the SIL run of the same scenario (``simulate(cal, "frac-fixed", road, T)``).
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any, ClassVar

import numpy as np
import pytest

from frac.calibration import Calibration
from frac.hil import HilConfig, HilResult, parse_fault, parse_tester_action, run_hil, sil_commands
from frac.road import make_road
from frac.simulate import SimulationResult, simulate

pytestmark = pytest.mark.firmware

DURATION_S = 1.0
ROAD = "ramp"
ROAD_OPTIONS = {"start_m": 2.0}  # the ramp starts at 0.1 s (20 m/s): the actuators work from then on
FAULT_START_S = 0.5
FAULT_END_S = 0.65
PERIOD_S = 1e-3
TIMEOUT_STEPS = 3
RECOVERY_FRAMES = 10
STATUS_EVERY = 10
RAMP_N = 200  # FRAC_OUTPUT_RAMP_N (firmware/include/frac_output.h): N per step on a ramp
STUCK_STEPS = 25  # FRAC_APP_STUCK_STEPS
FL, FR, RL, RR = range(4)

_SIL_CACHE: dict[tuple[float, tuple[str, ...]], SimulationResult] = {}


def sil_run(cal: Calibration, duration_s: float, tester: Sequence[str] = ()) -> SimulationResult:
    """``frac simulate --controller frac-fixed`` of the scenario (cached per process)."""
    key = (duration_s, tuple(tester))
    if key not in _SIL_CACHE:
        actions = [parse_tester_action(t) for t in tester]
        road = make_road(ROAD, cal.vehicle, **ROAD_OPTIONS)
        _SIL_CACHE[key] = simulate(cal, "frac-fixed", road, duration_s, commands=sil_commands(actions, PERIOD_S))
    return _SIL_CACHE[key]


def cycle(t_s: float) -> int:
    return round(t_s / PERIOD_S)


#: a held sample is stepped again: the law's filters and adaptation run on (issue 9's damping state b too), so the
#: force moves by a few newtons per step (measured: 1 N at 240 N, 8-15 N at 450 N), not by what a bad sample gives
HELD_DRIFT_N = 10
HELD_DRIFT_REL = 0.05


def assert_held(segment: np.ndarray, before: int, what: str) -> None:
    """The forces of steps on a held sample: still controlled, within max(HELD_DRIFT_N, 5 %) of the force before."""
    assert before != 0 and np.all(segment != 0), what
    assert np.all(np.abs(segment - before) <= max(HELD_DRIFT_N, HELD_DRIFT_REL * abs(int(before)))), what


def assert_ramps_to_zero(force: np.ndarray, start: int) -> int:
    """From cycle ``start`` the force moves towards 0 N by at most RAMP_N per cycle, reaching 0 within 20 cycles;
    returns the first cycle at 0 N."""
    prev = force[start - 1]
    for k in range(start, start + 21):
        assert abs(force[k]) <= abs(prev) and abs(force[k] - prev) <= RAMP_N, f"cycle {k}: {prev} -> {force[k]} N"
        if force[k] == 0:
            return k
        prev = force[k]
    raise AssertionError(f"no 0 N within 20 cycles of {start}")


def status_in(result: HilResult, first_cycle: int, end_cycle: int) -> list[Any]:
    """Status records whose CycleCounter (ECU steps) lies in [first_cycle, end_cycle)."""
    return [r for r in result.status if first_cycle <= r.cycle_counter < end_cycle]


class HilBusCases:
    """The same cases for every bus; subclasses set ``interface`` and may override :meth:`config`."""

    interface: ClassVar[str] = "virtual"
    duration_s: ClassVar[float] = DURATION_S

    def config(self, cal: Calibration, **kwargs: Any) -> HilConfig:
        road = make_road(ROAD, cal.vehicle, **ROAD_OPTIONS)
        faults = [parse_fault(f) for f in kwargs.pop("faults", ())]
        tester = [parse_tester_action(t) for t in kwargs.pop("tester", ())]
        return HilConfig(road=road, duration_s=kwargs.pop("duration_s", self.duration_s), interface=self.interface,
                         faults=faults, tester=tester, **kwargs)  # fmt: skip

    def run(self, cal: Calibration, **kwargs: Any) -> HilResult:
        return run_hil(cal, self.config(cal, **kwargs))

    # ------------------------------------------------------------------ equivalence with SIL
    def test_lockstep_forces_are_bit_identical_to_sil(self, calibration: Calibration) -> None:
        hil = self.run(calibration)
        sil = sil_run(calibration, self.duration_s)
        f_sil = sil.signals["force_commanded_n"][:, 0]
        f_hil = hil.simulation.signals["force_commanded_n"][:, 0]
        assert f_hil.shape == f_sil.shape == (cycle(self.duration_s), 4)
        assert np.max(np.abs(f_hil)) >= 100.0, "scenario must load the actuators, else equality says nothing"
        differing = np.flatnonzero(np.any(f_hil != f_sil, axis=1))
        assert differing.size == 0, f"{differing.size} cycles differ, first {differing[:1]}"
        for name in ("bounce_m", "pitch_rad", "deflection_m", "dynamic_tyre_force_n"):
            assert np.array_equal(hil.simulation.signals[name], sil.signals[name]), name
        assert hil.harness["cycles_without_command"] == 0
        assert hil.harness["cycles_with_extra_commands"] == 0
        assert hil.harness["reference_mismatches"] == 0
        # status triple after every 10th step, CycleCounter 10, 20, ...
        n = cycle(self.duration_s)
        assert [r.cycle_counter for r in hil.status] == list(range(STATUS_EVERY, n + 1, STATUS_EVERY))
        assert all(r.mode == 2 and r.rho_hat is not None and r.rho_hat_d_n is not None for r in hil.status)

    def test_tester_mode_change_and_reset_match_sil(self, calibration: Calibration) -> None:
        tester = ("0.3:mode=passive", "0.4:mode=fuzzy", "0.75:reset")
        hil = self.run(calibration, tester=tester)
        sil = sil_run(calibration, self.duration_s, tester)  # frac-fixed ramps on the same commands
        f_hil = hil.simulation.signals["force_commanded_n"][:, 0]
        assert np.array_equal(f_hil, sil.signals["force_commanded_n"][:, 0])
        untouched = sil_run(calibration, self.duration_s).signals["force_commanded_n"][:, 0]
        assert np.min(np.abs(untouched[cycle(0.3) : cycle(0.4)])) > 50.0, "without the tester the law pushes"
        for j in range(4):  # PASSIVE: a ramp to 0 N (never a step), then 0 N
            zero = assert_ramps_to_zero(hil.forces_raw[:, j], cycle(0.3))
            assert np.all(hil.forces_raw[zero : cycle(0.4), j] == 0), "PASSIVE mode commands 0 N"
        assert np.max(np.abs(np.diff(hil.forces_raw[cycle(0.4) - 1 : cycle(0.42)], axis=0))) <= RAMP_N, "ramp up"
        assert np.min(np.abs(f_hil[cycle(0.4) : cycle(0.45)])) > 50.0, "FUZZY again controls"
        modes = {r.cycle_counter: r.mode for r in hil.status}
        assert modes[cycle(0.3) + STATUS_EVERY] == 0 and modes[cycle(0.4) + STATUS_EVERY] == 2
        (after_passive,) = status_in(hil, cycle(0.3) + 1, cycle(0.3) + STATUS_EVERY + 1)
        assert after_passive.mode_reason == "TESTER_CMD" and after_passive.tester_verdict == "ACCEPTED"
        assert any(after_passive.ramp), "the status shows the ramp"
        around_reset = status_in(hil, cycle(0.75) - 9, cycle(0.75) + STATUS_EVERY + 1)
        assert [r.adaptation_reset for r in around_reset] == [False, True]
        rho = {r.cycle_counter: max(r.rho_hat or (0,)) for r in hil.status}
        before, after = rho[cycle(0.75)], rho[cycle(0.75) + STATUS_EVERY]
        assert before >= 0.01 and after <= before / 2, f"rho_hat {before} before the reset, {after} after"
        assert hil.ecu_counters.get("tester_commands", 3) == 3

    # ------------------------------------------------------------------ documented reactions to faults
    # Virtual clock (docs/hil.md): cycle k's frames are stamped k*T, its step runs at (k+1)*T; a sample held for
    # 2 steps is 3 ms old (used), for a 3rd 4 ms (> the 3 ms timeout). Every cycle brings exactly one command.

    def test_dropped_corner_times_out_ramps_to_zero_and_recovers(self, calibration: Calibration) -> None:
        hil = self.run(calibration, faults=[f"drop:corner=FL,t={FAULT_START_S}-{FAULT_END_S}"])
        f = hil.forces_raw
        a, b = cycle(FAULT_START_S), cycle(FAULT_END_S)
        assert np.all(hil.commands_per_cycle == 1), "one step per cycle whatever the faults: the ECU's own tick"
        assert_held(f[a : a + TIMEOUT_STEPS - 1, FL], f[a - 1, FL], "2 held samples")
        assert hil.ecu_counters["held_samples"] >= TIMEOUT_STEPS - 1
        zero = assert_ramps_to_zero(f[:, FL], a + TIMEOUT_STEPS - 1)
        assert np.all(f[zero : b + RECOVERY_FRAMES - 1, FL] == 0), "FL at 0 N until its 10th good frame"
        assert np.count_nonzero(f[b + RECOVERY_FRAMES - 1 : b + 100, FL]) >= 90, "FL controlled after 10 good frames"
        assert np.all(np.abs(np.diff(f[b + RECOVERY_FRAMES - 2 : b + 30, FL])) <= RAMP_N), "and ramps back up"
        for j in (FR, RL, RR):
            assert np.count_nonzero(f[a:b, j]) >= 0.95 * (b - a), "the other corners keep controlling"
        during = status_in(hil, a + TIMEOUT_STEPS + STATUS_EVERY, b)
        assert during and all(r.corner_fault == (True, False, False, False) for r in during)
        assert all(r.degrade[FL] == "TIMEOUT" and r.e2e_status[FL] == "NOT_AVAILABLE" for r in during)
        after = status_in(hil, b + RECOVERY_FRAMES + STATUS_EVERY, cycle(self.duration_s) + 1)
        assert after and not any(any(r.corner_fault) for r in after)
        self._assert_bounded(hil)
        counters = hil.ecu_counters or hil.reference_counters
        assert counters["timeout"] == 1 and counters["corner_recoveries"] == 1 and counters["held_samples"] == 2

    def test_two_bad_frames_are_bridged_by_held_samples(self, calibration: Calibration) -> None:
        s = cycle(FAULT_START_S)
        hil = self.run(calibration, faults=[f"bad_crc:corner=RR,cycles={s}-{s + 2}"])
        counters = hil.ecu_counters or hil.reference_counters
        assert counters["bad_crc"] == 2 and counters["timeout"] == 0 and counters["corner_faults"] == 0
        assert counters["held_samples"] == 2
        assert np.all(hil.forces_raw[s - 1 : s + 40, RR] != 0)
        assert not any(r.corner_fault[RR] for r in hil.status)
        assert any(r.e2e_status[RR] == "ERROR" for r in status_in(hil, s, s + STATUS_EVERY + 1))

    def test_three_consecutive_bad_frames_time_the_corner_out(self, calibration: Calibration) -> None:
        # 2 held samples, the 3rd step without a valid frame is the timeout (before the bucket's 4th frame)
        s = cycle(FAULT_START_S)
        hil = self.run(calibration, faults=[f"bad_crc:corner=RR,cycles={s}-{s + 3}"])
        f = hil.forces_raw
        counters = hil.ecu_counters or hil.reference_counters
        assert counters["bad_crc"] == 3 and counters["timeout"] == 1 and counters["corner_faults"] == 1
        zero = assert_ramps_to_zero(f[:, RR], s + 2)
        # RR resumes at s+3 (the first frame after the timeout resynchronises): its 10th good frame is s+12
        assert np.all(f[zero : s + 3 + RECOVERY_FRAMES - 1, RR] == 0)
        assert np.all(f[s + 3 + RECOVERY_FRAMES - 1 : s + 60, RR] != 0)
        assert counters["corner_recoveries"] == 1
        assert np.all(f[s : s + 40, FL] != 0), "the other corners keep controlling"
        self._assert_bounded(hil)

    def test_interleaved_bad_frames_fault_through_the_leaky_bucket_at_the_7th(self, calibration: Calibration) -> None:
        # bad/good alternating: level 2,1,3,2,...,8 at the 7th bad frame (docs/ecu.md); no timeout
        s = cycle(FAULT_START_S)
        last_bad = s + 12
        hil = self.run(calibration, faults=[f"bad_crc:corner=RR,cycles={s}-{last_bad + 1},every=2"])
        f = hil.forces_raw
        counters = hil.ecu_counters or hil.reference_counters
        assert counters["bad_crc"] == 7 and counters["timeout"] == 0 and counters["corner_faults"] == 1
        assert np.all(f[s:last_bad, RR] != 0)
        zero = assert_ramps_to_zero(f[:, RR], last_bad)
        assert np.all(f[zero : last_bad + RECOVERY_FRAMES, RR] == 0)
        assert np.all(f[last_bad + RECOVERY_FRAMES : s + 60, RR] != 0), "recovered on the 10th good frame"
        records = status_in(hil, last_bad, last_bad + 20)
        assert any(r.corner_fault == (False, False, False, True) and r.degrade[RR] == "BAD_FRAMES" for r in records)

    def test_one_bad_frame_in_three_never_faults(self, calibration: Calibration) -> None:
        s = cycle(FAULT_START_S)
        hil = self.run(calibration, faults=[f"bad_crc:corner=FR,cycles={s}-{s + 60},every=3"])
        counters = hil.ecu_counters or hil.reference_counters
        assert counters["bad_crc"] == 20 and counters["corner_faults"] == 0 and counters["timeout"] == 0
        assert not any(r.corner_fault[FR] for r in hil.status)

    def test_out_of_range_and_sensor_fault_fault_the_corner_at_once(self, calibration: Calibration) -> None:
        k = cycle(FAULT_START_S)
        hil = self.run(calibration, faults=[f"out_of_range:corner=FR,cycles={k}-{k + 1}",
                                            f"sensor_fault:corner=RL,cycles={k}-{k + 1}"])  # fmt: skip
        f = hil.forces_raw
        assert f[k - 1, FR] != 0 and f[k - 1, RL] != 0
        # faulted by the first such frame (its step ramps down); the 10th good frame after it (cycle k + 10) recovers
        for j in (FR, RL):
            zero = assert_ramps_to_zero(f[:, j], k)
            assert np.all(f[zero : k + RECOVERY_FRAMES, j] == 0) and np.all(f[k + RECOVERY_FRAMES : k + 40, j] != 0)
        assert np.all(f[k : k + 20, FL] != 0)
        (record,) = status_in(hil, k + 1, k + STATUS_EVERY + 1)
        assert record.corner_fault == (False, True, True, False)
        assert record.degrade == ("NONE", "OUT_OF_RANGE", "SENSOR_FAULT", "NONE")
        counters = hil.ecu_counters or hil.reference_counters
        assert counters["out_of_range"] == 1 and counters["sensor_fault"] == 1

    def test_duplicated_frames_are_too_fast_and_degrade_the_corner(self, calibration: Calibration) -> None:
        # a copy 0 us after each frame: two senders on one ID. Neither frame of a pair is used (held samples), so the
        # corner has no usable sample at its 3rd step: degraded TOO_FAST; back 10 good frames after the last copy
        s = cycle(FAULT_START_S)
        hil = self.run(calibration, faults=[f"duplicate:corner=FR,cycles={s}-{s + 21}"])
        f = hil.forces_raw
        counters = hil.ecu_counters or hil.reference_counters
        assert counters["too_fast"] == 21 and counters["corner_faults"] == 1 and counters["timeout"] == 0
        assert_held(f[s : s + 2, FR], f[s - 1, FR], "the pair's sample is not trusted: held")
        zero = assert_ramps_to_zero(f[:, FR], s + 2)
        assert np.all(f[zero : s + 30, FR] == 0) and np.all(f[s + 30 : s + 60, FR] != 0)
        assert counters["corner_recoveries"] == 1
        assert any(r.degrade[FR] == "TOO_FAST" for r in status_in(hil, s, s + 30))

    def test_frozen_counter_is_rejected_until_the_corner_times_out(self, calibration: Calibration) -> None:
        s = cycle(FAULT_START_S)
        hil = self.run(calibration, faults=[f"frozen_counter:corner=FL,cycles={s}-{s + 5}"])
        f = hil.forces_raw
        counters = hil.ecu_counters or hil.reference_counters
        # repeats rejected; the 3rd step without a valid frame times FL out; the 4th frozen frame resynchronises (after
        # a timeout any counter is accepted), the 5th repeats it, then 10 good frames recover FL (cycle s + 14)
        assert counters["counter_repeated"] == 4 and counters["timeout"] == 1 and counters["corner_recoveries"] == 1
        zero = assert_ramps_to_zero(f[:, FL], s + 2)
        assert np.all(f[zero : s + 14, FL] == 0) and np.all(f[s + 14 : s + 50, FL] != 0)
        (record,) = status_in(hil, s + 1, s + STATUS_EVERY + 1)  # steps of cycles s .. s+9: worst = NOT_AVAILABLE
        # the sensor kept sending, every frame refused (3 repeats at the timeout): the reason is the refusal, not
        # silence (frac_app.c message_timed_out)
        assert record.e2e_status[FL] == "NOT_AVAILABLE" and record.degrade[FL] == "BAD_FRAMES"

    def test_delayed_frames_are_used_one_period_late_without_a_fault(self, calibration: Calibration) -> None:
        a, b = cycle(FAULT_START_S), cycle(FAULT_END_S)
        hil = self.run(calibration, faults=[f"delay:corner=FL,cycles={a}-{b},by=1"])
        sil = sil_run(calibration, self.duration_s).signals["force_commanded_n"][:, 0]
        assert np.all(hil.commands_per_cycle == 1), "a late frame never runs or skips a step"
        assert np.array_equal(hil.forces_raw[:a], sil[:a])
        counters = hil.ecu_counters or hil.reference_counters
        # cycle a has no FL frame (held); at b the last late frame and b's own arrive together: the 2nd is too fast
        assert counters["held_samples"] == 1 and counters["too_fast"] == 1 and counters["suspect_samples"] == 1
        assert counters["corner_faults"] == 0 and counters["timeout"] == 0

    def test_wrong_length_frames_are_rejected_and_bridged(self, calibration: Calibration) -> None:
        s = cycle(FAULT_START_S)
        hil = self.run(calibration, faults=[f"wrong_dlc:corner=RL,cycles={s}-{s + 2},length=12"])
        counters = hil.ecu_counters or hil.reference_counters
        assert counters["wrong_length"] == 2 and counters["corner_faults"] == 0 and counters["held_samples"] == 2
        assert np.all(hil.forces_raw[s : s + 20, RL] != 0)

    def test_frozen_sensor_is_detected_as_stuck_while_the_others_move(self, calibration: Calibration) -> None:
        # the three values bit-identical while another corner moves >= 0.1 m/s for 25 steps: STUCK, ramped to 0 N,
        # no recovery while frozen (docs/ecu.md, plausibility)
        s = cycle(FAULT_START_S)
        hil = self.run(calibration, faults=[f"freeze:corner=FL,t={FAULT_START_S}-{self.duration_s}"])
        f = hil.forces_raw
        counters = hil.ecu_counters or hil.reference_counters
        assert counters["stuck"] == 1 and counters["corner_faults"] == 1 and counters["corner_recoveries"] == 0
        detected = s + STUCK_STEPS
        assert np.all(f[s:detected, FL] != 0), "a constant reading is not stuck at once"
        zero = assert_ramps_to_zero(f[:, FL], detected)
        assert np.all(f[zero:, FL] == 0)
        assert all(r.degrade[FL] == "STUCK" for r in status_in(hil, detected + STATUS_EVERY, cycle(self.duration_s)))
        self._assert_bounded(hil)

    def test_flood_of_unrelated_ids_changes_nothing(self, calibration: Calibration) -> None:
        hil = self.run(calibration, faults=["flood:t=0.3-0.6,per_cycle=10"])
        sil = sil_run(calibration, self.duration_s)
        assert hil.harness["flood_frames"] == 10 * cycle(0.3)
        assert np.array_equal(hil.simulation.signals["force_commanded_n"], sil.signals["force_commanded_n"])

    def test_ecu_kill_and_restart(self, calibration: Calibration) -> None:
        hil = self.run(calibration, faults=[f"ecu_kill:t={FAULT_START_S}-{FAULT_END_S}"])
        a, b = cycle(FAULT_START_S), cycle(FAULT_END_S)
        f = hil.forces_raw
        assert np.all(hil.commands_per_cycle[a:b] == 0), "a dead ECU sends nothing"
        assert np.all(f[a : a + 2] == f[a - 1]), "actuators hold the last command for 2 cycles ..."
        assert np.all(f[a + 2 : b] == 0), "... then their own timeout gives 0 N"
        assert np.all(hil.commands_per_cycle[b:] == 1), "the restarted ECU answers every cycle"
        assert np.count_nonzero(f[b : b + 50]) >= 150, "and controls all corners again"
        assert hil.harness["ecu_kills"] == 1 and hil.harness["ecu_restarts"] == 1
        assert hil.harness["actuator_timeouts"] == 1
        self._assert_bounded(hil)

    @staticmethod
    def _assert_bounded(hil: HilResult) -> None:
        s = hil.simulation.signals
        assert np.max(np.abs(s["bounce_m"])) < 0.15, "bounce stays within 15 cm"
        assert np.max(np.abs(s["deflection_m"])) < 0.12, "deflection stays inside the 0.16 m sensor range"


class HilAttackCases(HilBusCases):
    """The attack cases of issue 10 through the plant's fault kinds (docs/security.md, docs/hil.md).

    Run on the virtual bus only: on vcan0 the same attacks are made in C by tests/hil/attack_vcan.c against
    frac-ecu on its own clock (Python inside the test VM is ~20x slower, and the hil stage must stay short).
    """

    def test_rate_flood_on_one_id_never_steps_faster_and_degrades_only_that_corner(
        self, calibration: Calibration
    ) -> None:
        s = cycle(FAULT_START_S)
        hil = self.run(calibration, faults=[f"rate_flood:corner=FL,cycles={s}-{s + 20},per_cycle=4"])
        f = hil.forces_raw
        counters = hil.ecu_counters or hil.reference_counters
        assert np.all(hil.commands_per_cycle == 1), "4 frames per period on FL: still one step per period"
        assert counters["too_fast"] == 3 * 20 and counters["corner_faults"] == 1
        zero = assert_ramps_to_zero(f[:, FL], s + 2)
        assert np.all(f[zero : s + 20, FL] == 0)
        for j in (FR, RL, RR):
            assert np.all(f[s : s + 40, j] != 0), "the other corners are not touched"
        assert all(r.degrade[j] == "NONE" for r in hil.status for j in (FR, RL, RR))

    def test_forged_sensor_frame_racing_the_genuine_one_is_never_used(self, calibration: Calibration) -> None:
        # a plausible forged RR frame (0.3 mm off) with the right counter before each genuine one: the pair is too
        # close, neither sample is used, RR degrades TOO_FAST at its 3rd step; the forged values never reach the law
        s = cycle(FAULT_START_S)
        hil = self.run(calibration, faults=[f"forged_sensor:corner=RR,cycles={s}-{s + 10},offset=0.0003"])
        f = hil.forces_raw
        counters = hil.ecu_counters or hil.reference_counters
        assert counters["too_fast"] == 10 and counters["implausible_step"] + counters["implausible_rate"] == 0
        assert counters["suspect_samples"] >= 2, "the pairs' samples were refused at the steps, not used"
        assert_held(f[s : s + 2, RR], f[s - 1, RR], "held, not the forged sample")
        zero = assert_ramps_to_zero(f[:, RR], s + 2)
        assert np.all(f[zero : s + 10, RR] == 0)

    def test_implausible_alternating_deflection_gives_no_chatter(self, calibration: Calibration) -> None:
        # issue 10: +-0.16 m every 1 ms gave +-2 kN at 500 Hz. Now rejected as implausible: 2 held samples, then no
        # usable sample for the timeout (the reason: IMPLAUSIBLE), FL ramps down and never back up while it lasts
        s = cycle(FAULT_START_S)
        hil = self.run(calibration, faults=[f"implausible:corner=FL,cycles={s}-{s + 60}"])
        f = hil.forces_raw[:, FL]
        counters = hil.ecu_counters or hil.reference_counters
        assert counters["implausible_step"] >= 30 and counters["corner_faults"] == 1
        assert_held(f[s : s + 2], f[s - 1], "held, the implausible sample never used")
        zero = assert_ramps_to_zero(f, s + 2)
        assert all(r.degrade[FL] == "IMPLAUSIBLE" for r in status_in(hil, s + STATUS_EVERY, s + 60))
        assert np.all(f[zero : s + 60] == 0)
        assert np.max(np.abs(np.diff(f[s - 1 : s + 60]))) <= RAMP_N

    def test_forged_commands_change_nothing_and_lock_the_command_out(self, calibration: Calibration) -> None:
        # a node without the key asks for PASSIVE every 7 ms: each is verified (BAD_MAC), the 8th locks TesterCmd out
        # for 1 s (the 9th and 10th are refused unverified); asked every 1 ms, only the first is verified at all
        hil = self.run(calibration, faults=["forged_command:t=0.3-0.37,mode=passive,every=7",
                                            "forged_command:t=0.6-0.65,mode=passive"])  # fmt: skip
        sil = sil_run(calibration, self.duration_s)
        assert np.array_equal(hil.simulation.signals["force_commanded_n"], sil.signals["force_commanded_n"])
        counters = hil.ecu_counters or hil.reference_counters
        assert counters["tester_bad_mac"] == 8 and counters["tester_lockouts"] == 1
        assert counters["tester_locked_out"] == 2 + 1 and counters["too_fast"] == 49
        assert counters["tester_commands"] == 0
        verdicts = {r.tester_verdict for r in status_in(hil, cycle(0.3), cycle(0.38))}
        assert {"BAD_MAC", "LOCKED_OUT"} <= verdicts and all(r.mode == 2 for r in hil.status)
        assert any(r.tester_lockout for r in status_in(hil, cycle(0.35), cycle(0.38)))

    def test_replayed_and_stale_commands_are_refused(self, calibration: Calibration) -> None:
        tester = ("0.3:mode=passive", "0.4:mode=fuzzy")
        hil = self.run(calibration, tester=tester, faults=["replay:t=0.5", "replay:t=0.6,frame=first"])
        sil = sil_run(calibration, self.duration_s, tester)
        assert np.array_equal(hil.simulation.signals["force_commanded_n"], sil.signals["force_commanded_n"])
        counters = hil.ecu_counters or hil.reference_counters
        assert counters["tester_replay"] == 1 and counters["tester_stale"] == 1 and counters["tester_commands"] == 2
        assert {"REPLAY", "STALE"} <= {r.tester_verdict for r in hil.status}
        assert hil.status[-1].mode == 2 and hil.status[-1].mode_reason == "TESTER_CMD"

    def test_masquerade_of_the_ecus_own_id_is_counted_and_flagged(self, calibration: Calibration) -> None:
        hil = self.run(calibration, faults=["masquerade:t=0.3-0.31,id=0x100"])
        sil = sil_run(calibration, self.duration_s)
        assert np.array_equal(hil.simulation.signals["force_commanded_n"], sil.signals["force_commanded_n"])
        counters = hil.ecu_counters or hil.reference_counters
        assert counters["masquerade"] == 10
        flagged = [r.cycle_counter for r in hil.status if r.masquerade]
        assert flagged == [cycle(0.31), cycle(0.31) + STATUS_EVERY][: len(flagged)] and flagged


class TestVirtualBus(HilAttackCases):
    """python-can ``virtual`` bus, the ECU's C application in this process."""

    interface = "virtual"
