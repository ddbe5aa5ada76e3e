"""Fault and tester specifications: parsing, windows, and what the injector does to each frame."""

from __future__ import annotations

import re
from typing import cast

import can
import pytest

from frac.controllers import Controller
from frac.crc8 import frame_crc
from frac.hil import faults as faults_module
from frac.hil import tester as tester_mod
from frac.hil.errors import SpecError
from frac.hil.faults import FaultInjector, Window, parse_fault
from frac.hil.frames import CONTRACT_IDS, SensorValues, sensor_frame
from frac.hil.tester import TesterAction, parse_tester_action, schedule, sil_commands

T = 1e-3


def sensor(corner: str = "FL", counter: int = 0) -> can.Message:
    return sensor_frame(corner, SensorValues(0.01, 0.2, -0.1), counter)


def test_every_example_of_the_module_docstring_parses() -> None:
    doc = faults_module.__doc__ or ""
    examples = re.findall(r"^\s{4}([a-z_]+:\S+)", doc, flags=re.M)
    assert len(examples) >= 13
    kinds = {parse_fault(e).kind for e in examples}
    assert kinds == set(faults_module.FAULT_KINDS), "the docstring shows every kind"


@pytest.mark.parametrize(
    ("spec", "message"),
    [
        ("explode:corner=FL,t=1", "unknown kind 'explode'"),
        ("drop:corner=FL", "needs a window"),
        ("drop:t=1-2", "needs corner="),
        ("drop:corner=XX,t=1", "corner 'XX'"),
        ("drop:corner=FL,t=2-1", "START < END"),
        ("drop:corner=FL,t=1,cycles=3-4", "one window"),
        ("delay:corner=FL,t=1,by=0", "by=0 outside 1..1000"),
        ("wrong_dlc:corner=FL,t=1,length=8", "other than 8"),
        ("wrong_dlc:corner=FL,t=1,length=10", "not a CAN FD length"),
        ("out_of_range:corner=FL,t=1,signal=Speed", "signal=Speed must be one of"),
        ("out_of_range:message=TesterCmd,t=1", "needs corner="),
        ("flood:corner=FL,t=1", "no corner="),
        ("flood:t=1,ids=0x100-0x100", "only contract IDs"),
        ("drop:corner=FL,t=1,colour=red", "unknown option(s) colour"),
        ("drop:corner=FL,t=1,every=0", "every must be >= 1"),
        ("drop:corner=FL,t=1,oops", "is not key=value"),
    ],
)
def test_bad_fault_specs_give_one_line_errors(spec: str, message: str) -> None:
    with pytest.raises(SpecError) as info:
        parse_fault(spec)
    assert message in str(info.value) and "\n" not in str(info.value)


def test_windows_in_seconds_and_cycles() -> None:
    assert Window(start_s=1.0, end_s=1.5).cycles(T, 5000) == range(1000, 1500)
    assert parse_fault("drop:corner=FL,t=2.0").window.cycles(T, 5000) == range(2000, 2001)
    assert parse_fault("drop:corner=FL,t=2.0-").window.cycles(T, 5000) == range(2000, 5000)
    assert parse_fault("drop:corner=FL,cycles=5-10").window.cycles(T, 5000) == range(5, 10)
    assert parse_fault("drop:corner=FL,t=4-9").window.cycles(T, 5000) == range(4000, 5000), "clipped to the run"
    f = parse_fault("drop:corner=FL+RR,message=SensorFR,t=1")
    assert f.corners == ("FL", "FR", "RR")


def test_drop_every_third_frame_of_one_corner_only() -> None:
    inj = FaultInjector([parse_fault("drop:corner=FL,cycles=10-40,every=3")], T, 100)
    sent = {c: sum(len(inj.frames(c, k, sensor(c))) for k in range(100)) for c in ("FL", "FR")}
    assert sent == {"FL": 90, "FR": 100}
    assert inj.summary()[0]["affected"] == 10


def test_delay_duplicate_bad_crc_wrong_dlc() -> None:
    specs = ["delay:corner=FR,cycles=5-6,by=2", "duplicate:corner=RL,cycles=5-6,copies=2",
             "bad_crc:corner=RR,cycles=5-6", "wrong_dlc:corner=FL,cycles=5-6,length=7"]  # fmt: skip
    inj = FaultInjector([parse_fault(s) for s in specs], T, 20)
    fr = sensor("FR")
    assert inj.frames("FR", 5, fr) == [] and inj.delayed(6) == [] and inj.delayed(7) == [fr]
    assert [bytes(m.data) for m in inj.frames("RL", 5, sensor("RL"))] == [bytes(sensor("RL").data)] * 3
    (rr,) = inj.frames("RR", 5, sensor("RR"))
    assert rr.data[0] != frame_crc(0x113, rr.data) and bytes(rr.data[1:]) == bytes(sensor("RR").data[1:])
    (fl,) = inj.frames("FL", 5, sensor("FL"))
    assert len(fl.data) == 7 and fl.is_fd
    assert [len(inj.frames(c, 6, sensor(c))) for c in ("FL", "FR", "RL", "RR")] == [1, 1, 1, 1], "window over"


def test_value_faults_and_frozen_counter() -> None:
    inj = FaultInjector([parse_fault("freeze:corner=FL,cycles=3-6"), parse_fault("out_of_range:corner=FR,cycles=3-4"),
                         parse_fault("sensor_fault:corner=RL,cycles=3-4"),
                         parse_fault("frozen_counter:corner=RR,cycles=3-5")], T, 10)  # fmt: skip
    first = SensorValues(0.01, 0.0, 0.0)
    assert inj.sensor_values("FL", 3, first) is first
    assert inj.sensor_values("FL", 5, SensorValues(0.02, 0.0, 0.0)) == first
    assert inj.sensor_values("FL", 6, SensorValues(0.02, 0.0, 0.0)).deflection_m == 0.02
    oor = inj.sensor_values("FR", 3, first)
    assert oor.deflection_m == pytest.approx(0.176) and sensor_frame("FR", oor, 0).data[2:4] == b"\xff\x7f"
    assert inj.sensor_values("RL", 3, first) == SensorValues(0.0, 0.0, 0.0, fault=True)
    assert [inj.counter_frozen("RR", k) for k in range(2, 6)] == [False, True, True, False]


def test_flood_ids_are_unrelated_and_counted() -> None:
    inj = FaultInjector([parse_fault("flood:cycles=0-3,per_cycle=7,ids=0x0FE-0x114")], T, 10)
    frames = [m for k in range(5) for m in inj.flood(k)]
    assert len(frames) == 21 == inj.flood_frames
    assert not {m.arbitration_id for m in frames} & CONTRACT_IDS


def test_ecu_kill_events_and_fault_affected_cycles() -> None:
    inj = FaultInjector([parse_fault("ecu_kill:cycles=10-20")], T, 100)
    events = {k: inj.ecu_events(k) for k in range(100) if inj.ecu_events(k)}
    assert events == {10: ["kill"], 20: ["restart"]}
    assert [inj.affects(k) for k in (9, 10, 23, 24)] == [False, True, True, False]
    open_ended = FaultInjector([parse_fault("ecu_kill:t=0.05-")], T, 100)
    assert [e for k in range(100) for e in open_ended.ecu_events(k)] == ["kill"]


def test_tester_actions_parse_merge_and_keep_the_minimum_gap() -> None:
    assert parse_tester_action("2.0:mode=passive") == TesterAction(2.0, "passive", False)
    assert parse_tester_action("3:reset") == TesterAction(3.0, None, True)
    assert parse_tester_action(" 4.5 : mode=fuzzy , reset ") == TesterAction(4.5, "fuzzy", True)
    merged = schedule([TesterAction(1.0, "constant-gains"), TesterAction(1.0002, None, True)], T)
    assert merged == {1000: TesterAction(1.0, "constant-gains", True)}
    for bad, text in [("2.0", "want TIME_S:"), ("x:reset", "not a time"), ("1:mode=sport", "choose one of"),
                      ("1:jump", "is not mode="), ("-1:reset", ">= 0 s"), ("1:", "does nothing")]:  # fmt: skip
        with pytest.raises(SpecError, match=re.escape(text)):
            parse_tester_action(bad)
    with pytest.raises(SpecError, match="minimum gap of 10 ms"):
        schedule([TesterAction(1.0, "passive"), TesterAction(1.005, "fuzzy")], T)
    tester = tester_mod.Tester([TesterAction(0.010, "passive"), TesterAction(0.020, None, True)], T)
    frames = [tester.frame(k) for k in range(30)]
    sent = [(k, m) for k, m in enumerate(frames) if m is not None]
    assert [k for k, _ in sent] == [10, 20] and [m.data[1] & 0x0F for _, m in sent] == [0, 1]


def test_sil_commands_hook_acts_at_the_same_cycles() -> None:
    calls: list[tuple[int, str]] = []

    class Recorder:
        k = 0

        def set_mode(self, mode: str) -> None:
            calls.append((self.k, f"mode={mode}"))

        def reset_adaptation(self) -> None:
            calls.append((self.k, "reset"))

    hook = sil_commands([TesterAction(0.5, "passive", True), TesterAction(0.75, "fuzzy")], T)
    ctrl = Recorder()
    for k in range(1000):
        ctrl.k = k
        hook(k, cast(Controller, ctrl))
    assert calls == [(500, "mode=passive"), (500, "reset"), (750, "mode=fuzzy")]


def test_tester_mode_fixed_is_the_deprecated_name_of_constant_gains() -> None:
    from frac import FracDeprecationWarning

    with pytest.warns(FracDeprecationWarning, match="'fixed' is now called 'constant-gains'"):
        assert parse_tester_action("1.5:mode=fixed") == TesterAction(1.5, "constant-gains")
    with pytest.raises(SpecError, match="tester mode 'sport': choose one of passive, constant-gains, fuzzy"):
        parse_tester_action("1.5:mode=sport")


# ------------------------------------------------------------------ issue 13: options that inject what they name


@pytest.mark.parametrize(
    ("spec", "message"),
    [
        ("drop:corner=FL,t=nan", "t='nan': want START-END in seconds, finite"),  # was ValueError from round()
        ("drop:corner=FL,t=inf", "t='inf': want START-END in seconds, finite"),  # was OverflowError
        ("drop:corner=FL,t=1-inf", "t='1-inf': want START-END in seconds, finite"),
        ("out_of_range:corner=FL,t=1,value=0.1", "value=0.1 is inside Deflection's DBC range -0.16 .. 0.16 once "
                                                 "encoded, so nothing would be injected: give |value| > 0.16"),
        ("out_of_range:corner=FL,t=1,value=0.1600012", "value=0.1600012 is inside"),  # rounds to 0.16 on the wire
        ("out_of_range:corner=FL,t=1,signal=Velocity,value=-2.5", "inside Velocity's DBC range -2.5 .. 2.5"),
        ("out_of_range:corner=FL,t=1,value=nan", "value=nan must be a finite number"),
        ("flood:t=1,per_cycle=10001", "per_cycle=10001 outside 1..10000"),
    ],
)  # fmt: skip
def test_fault_options_that_would_not_inject_the_fault_are_refused(spec: str, message: str) -> None:
    with pytest.raises(SpecError) as info:
        parse_fault(spec)
    assert message in str(info.value) and "\n" not in str(info.value)


def test_the_smallest_value_outside_the_range_is_accepted_and_beyond_the_bits_too() -> None:
    assert parse_fault("out_of_range:corner=FL,t=1,value=0.160003").out_of_range_value() == 0.160003
    assert parse_fault("out_of_range:corner=FL,t=1,value=-7").out_of_range_value() == -7.0  # saturates: still out


@pytest.mark.parametrize(
    ("spec", "message"),
    [
        ("drop:corner=FL,t=5-6", "window t 5-6 s starts at or after the run's end (3000 cycles, 3 s)"),
        ("drop:corner=FL,t=2-4", "window t 2-4 s ends after the run's end (3000 cycles, 3 s); end it earlier, or "
                                 "write START- for 'to the end'"),
        ("drop:corner=FL,cycles=2999-3001", "ends after the run's end"),
        ("drop:corner=FL,cycles=3000", "starts at or after the run's end"),
        ("drop:corner=FL,t=1-1.0004", "window t 1-1.0004 s covers no control cycle (period 1 ms)"),
    ],
)  # fmt: skip
def test_fault_windows_beyond_the_run_are_refused_in_one_line(spec: str, message: str) -> None:
    with pytest.raises(SpecError, match="fault ") as info:
        parse_fault(spec).check_in_run(T, 3000)
    assert message in str(info.value)


def test_open_ended_and_inside_windows_are_accepted() -> None:
    for window in ("t=2-", "cycles=2999-", "t=2.999", "t=0-3"):
        parse_fault(f"drop:corner=FL,{window}").check_in_run(T, 3000)


def test_every_kind_has_a_row_whose_defaults_parse() -> None:
    for kind, row in faults_module.FAULT_KINDS.items():
        target = "" if row.targets == faults_module.BUS else "corner=FL,"
        fault = parse_fault(f"{kind}:{target}t=1")
        assert set(fault.options) == set() and all(fault.value(name) is not None or name == "value"
                                                    for name in row.options)  # fmt: skip
        assert row.does and row.targets in (faults_module.FRAMES, faults_module.SENSORS, faults_module.BUS)
