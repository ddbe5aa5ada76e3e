"""The in-process ECU: frac_sil_ecu.c's entry points, the bus adapter, and sameness with frac-ecu."""

from __future__ import annotations

import re

import can
import pytest

from frac.calibration import Calibration
from frac.codegen import REPO_ROOT
from frac.corners import CORNERS
from frac.hil.bus import open_bus
from frac.hil.frames import SensorValues, sensor_frame, virtual_clock_frame
from frac.hil.inprocess_ecu import InProcessEcuNode
from frac.sil.ecu import InProcessEcu, InProcessEcuError
from frac.sil.params import make_params

pytestmark = pytest.mark.firmware


def sensor_set(k: int, counter: int, scale: float = 1.0) -> list[can.Message]:
    """Four in-range, physically plausible sensor frames (a slow triangle wave per corner, rate consistent)."""
    out = []
    for i, c in enumerate(CORNERS):
        phase = (k + 37 * i) % 400
        up = phase < 200
        d = scale * (40 * (phase if up else 400 - phase) - 4000) * 5e-6
        r = scale * (0.2 if up else -0.2)
        v = scale * (((k * 7 + i * 331) % 2000) - 1000) * 1e-4
        out.append(sensor_frame(c, SensorValues(d, r, v), counter))
    return out


def test_counter_names_are_the_x_macro_list_frac_ecu_prints() -> None:
    text = (REPO_ROOT / "firmware/include/frac_app.h").read_text()
    listed = re.findall(r"^\s+X\((\w+), ([01]), \"", text, flags=re.M)
    ecu = InProcessEcu()
    assert len(listed) == 42 and ecu.counter_names == tuple(name for name, _ in listed)
    assert ecu.rejection_counters == tuple(name for name, rejection in listed if rejection == "1")
    # frac-ecu prints the same list (firmware/ports/linux/frac_ecu_main.c), in the same order
    assert "FRAC_APP_COUNTERS(PRINT_APP_COUNTER)" in (REPO_ROOT / "firmware/ports/linux/frac_ecu_main.c").read_text()


def test_one_command_per_tick_and_status_every_tenth_step() -> None:
    ecu = InProcessEcu()
    sent: list[list[int]] = []
    for k in range(30):
        for i, msg in enumerate(sensor_set(k, k % 16)):
            ecu.on_frame(msg, k * 1000 + 100 * i)
            assert ecu.pop_tx() == [], "a received frame never runs a step"
        assert ecu.tick((k + 1) * 1000)
        sent.append([m.arbitration_id for m in ecu.pop_tx()])
    assert all(ids == ([0x100, 0x300, 0x301, 0x302] if (k + 1) % 10 == 0 else [0x100]) for k, ids in enumerate(sent))
    c = ecu.counters()
    got = (c["rx_frames"], c["rx_accepted"], c["tx_frames"], c["cycle_counter"], c["tx_overflow"], c["ticks"])
    assert got == (120, 120, 30 + 3 * 3, 30, 0, 30)
    assert ecu.corner_states() == ("OK",) * 4 and ecu.mode == 2


def test_restart_is_a_power_cycle() -> None:
    ecu = InProcessEcu()
    for msg in sensor_set(0, 0):
        ecu.on_frame(msg, 0)
    ecu.pop_tx()
    ecu.restart()
    c = ecu.counters()
    assert c["rx_frames"] == 0 and c["cycle_counter"] == 0 and c["restarts"] == 1
    assert ecu.corner_states() == ("INIT",) * 4 and ecu.pop_tx() == []


def test_runtime_params_equal_the_generated_calibration(calibration: Calibration) -> None:
    """frac-ecu runs frac_default_params; the in-process ECU the calibration built at run time: same bytes."""
    built, generated = InProcessEcu(make_params(calibration)), InProcessEcu(None)
    frames_a, frames_b = [], []
    for k in range(400):
        for msg in sensor_set(k, k % 16, scale=0.5):
            built.on_frame(msg, k * 1000)
            generated.on_frame(msg, k * 1000)
        built.tick(k * 1000 + 1000)
        generated.tick(k * 1000 + 1000)
        frames_a += [bytes(m.data) for m in built.pop_tx()]
        frames_b += [bytes(m.data) for m in generated.pop_tx()]
    assert len(frames_a) == 400 + 3 * 40 and frames_a == frames_b
    forces = [int.from_bytes(f[1:8], "little") >> 4 for f in frames_a if len(f) == 8]
    assert len(set(forces)) > 100, "the law produced varying forces"


def test_bad_restored_freshness_is_refused() -> None:
    with pytest.raises(InProcessEcuError, match="restored_freshness -1"):
        InProcessEcu(restored_freshness=-1)


def test_constants_rx_ids_and_accessors_come_from_the_c_library() -> None:
    ecu = InProcessEcu()
    assert ecu.constants["FRAC_OUTPUT_RAMP_STEPS"] * ecu.constants["FRAC_OUTPUT_RAMP_N"] >= 4000
    assert ecu.constants["FRAC_CAN_TESTER_CMD_MIN_GAP_MS"] == 10
    assert len(ecu.rx_ids) == ecu.constants["FRAC_APP_RX_MESSAGES"] == 9
    assert ecu.corner_reasons() == ("NONE",) * 4 and ecu.corner_forces() == (0, 0, 0, 0) and ecu.tester_freshness == 0


def test_bus_adapter_serves_the_virtual_bus_filters_like_frac_ecu_and_can_be_killed() -> None:
    plant_bus = open_bus("virtual", "test-adapter")
    ecu_bus = open_bus("virtual", "test-adapter")
    try:
        node = InProcessEcuNode(ecu_bus, InProcessEcu())
        plant_bus.send(can.Message(arbitration_id=0x400, data=b"\x00" * 8, is_fd=True, is_extended_id=False))
        plant_bus.send(can.Message(arbitration_id=0x110, data=b"\x00" * 8, is_fd=True, is_extended_id=True))
        for msg in sensor_set(0, 0):
            plant_bus.send(msg)
        node.service()
        assert plant_bus.recv(0.0) is None, "sensor frames alone never run a step"
        plant_bus.send(virtual_clock_frame(1000, 0))
        node.service()
        answer = plant_bus.recv(0.0)
        assert answer is not None and answer.arbitration_id == 0x100 and answer.is_fd and answer.bitrate_switch
        assert plant_bus.recv(0.0) is None
        assert node.frames_filtered == 2 and node.ecu.counters()["unknown_id"] == 0
        bad_clock = virtual_clock_frame(2000, 1)
        plant_bus.send(can.Message(arbitration_id=bad_clock.arbitration_id, data=bytes([bad_clock.data[0] ^ 1])
                                   + bytes(bad_clock.data[1:]), is_fd=True, is_extended_id=False))  # fmt: skip
        node.service()
        assert plant_bus.recv(0.0) is None and node.port.bad_clock_frames == 1, "a corrupt TestClock runs no step"
        node.kill()
        for msg in [*sensor_set(1, 1), virtual_clock_frame(2000, 2)]:
            plant_bus.send(msg)
        node.service()
        assert plant_bus.recv(0.0) is None, "a killed ECU sends nothing"
        node.restart()
        for msg in [*sensor_set(2, 2), virtual_clock_frame(1000, 3)]:
            plant_bus.send(msg)
        node.service()
        assert plant_bus.recv(0.0) is not None and node.ecu.cycle_counter == 1
        node.start_thread(period_s=0.005)
        threaded = plant_bus.recv(2.0)
        assert threaded is not None and threaded.arbitration_id == 0x100, "the thread's own tick sends, frames or not"
        counters = node.close()
        assert counters["cycle_counter"] >= 2 and node.synchronous, "close() stops the thread"
    finally:
        plant_bus.shutdown()
        ecu_bus.shutdown()



@pytest.mark.parametrize(
    ("timing", "scale", "args"),
    [("lockstep", 1.0, ("--test-virtual-clock",)), ("lockstep", 0.1, ("--test-virtual-clock",)),
     ("realtime", 1.0, ()), ("realtime", 0.5, ("--test-time-scale", "0.5"))],
)  # fmt: skip
def test_frac_ecu_gets_the_bench_clock_only_in_test_set_ups(
    calibration: Calibration, timing: str, scale: float, args: tuple[str, ...]
) -> None:
    """Lockstep: the bench's TestClock; real time: frac-ecu's own tick (its clock scaled only for a scale != 1)."""
    import sys
    from pathlib import Path

    from frac.hil import HilConfig
    from frac.hil.errors import HilError
    from frac.hil.session import _ecu_endpoint
    from frac.road import make_road

    def endpoint(s: float) -> tuple[str, ...]:
        cfg = HilConfig(road=make_road("ramp", calibration.vehicle), duration_s=0.01, interface="socketcan",
                        timing=timing, time_scale=s, ecu_path=Path(sys.executable))  # fmt: skip
        proc, _ = _ecu_endpoint(cfg, calibration, "process", bus=None)  # type: ignore[arg-type]
        return tuple(proc.extra_args)

    assert endpoint(scale) == args
    if timing == "realtime":
        with pytest.raises(HilError, match=r"time scale of 0\.1 \.\. 10"):
            endpoint(20.0)
