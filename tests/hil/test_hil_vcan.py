"""HIL over a real SocketCAN vcan0: ``frac-ecu`` (the ECU application as a Linux process) against the plant.

Run through the runner, which provides vcan0 (here or in a VM); one pytest session for all of it:

    tests/hil/run-vcan.sh --fd -- python -m pytest -q tests/hil          (tests/hil/run-hil-tests.sh does this)

:class:`TestVcanBus` runs the shared cases of tests/python/test_hil_cases.py (bit-identity with SIL, the
ECU's reactions to faults) on vcan0; the attacks of issue 10 are made in C by tests/hil/attack_vcan.c
against frac-ecu on its own clock (the ``test_frac_ecu_*`` tests). The other tests check what only a
real bus has: the virtual and the SocketCAN runs give the same frames and the same bus log, the CLI's
error exits, and the real-time figures (recorded in the session marker, asserted only as bookkeeping:
inside a VM nothing is real time).
"""

from __future__ import annotations

import os
import subprocess
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from test_hil_cases import FAULT_END_S, FAULT_START_S, ROAD, ROAD_OPTIONS, HilBusCases, cycle

from frac import cli
from frac.calibration import Calibration
from frac.hil import HilConfig, parse_fault, parse_tester_action, run_hil
from frac.road import make_road

pytestmark = [pytest.mark.vcan, pytest.mark.firmware]
CHANNEL = os.environ.get("FRAC_VCAN_CHANNEL", "vcan0")
MIXED_FAULTS = (
    f"drop:corner=FL,t={FAULT_START_S}-{FAULT_END_S}",
    f"bad_crc:corner=RR,cycles={cycle(0.3)}-{cycle(0.3) + 13},every=2",
    f"delay:corner=FR,cycles={cycle(0.8)}-{cycle(0.85)}",
)
MIXED_TESTER = ("0.2:mode=constant-gains", "0.25:mode=fuzzy,reset")


class TestVcanBus(HilBusCases):
    """The shared cases on vcan0 against the harness-started frac-ecu (with its in-process reference)."""

    interface = "socketcan"

    def config(self, cal: Calibration, **kwargs: Any) -> HilConfig:
        cfg = super().config(cal, **kwargs)
        cfg.channel = CHANNEL
        return cfg


#: both runs' logs start at this wall-clock time (2026-01-01), so they can be compared byte for byte
LOG_START_S = 1767225600.0


def _scenario(cal: Calibration, interface: str, log: Path | None = None) -> HilConfig:
    return HilConfig(road=make_road(ROAD, cal.vehicle, **ROAD_OPTIONS), duration_s=1.0, interface=interface,
                     channel=CHANNEL, faults=[parse_fault(f) for f in MIXED_FAULTS],
                     tester=[parse_tester_action(t) for t in MIXED_TESTER], log_path=log,
                     log_start_s=LOG_START_S)  # fmt: skip


def test_virtual_and_vcan_give_the_same_frames_and_the_same_log(
    calibration: Calibration, results: Path, figures: dict[str, Any]
) -> None:
    logs = results / "logs"
    logs.mkdir(exist_ok=True)
    v = run_hil(calibration, _scenario(calibration, "virtual", logs / "virtual"))
    s = run_hil(calibration, _scenario(calibration, "socketcan", logs / "socketcan"))
    assert s.settings["ecu"] == "process" and v.settings["ecu"] == "in-process"
    assert np.array_equal(v.forces_raw, s.forces_raw), "ActuatorCmd forces differ between the buses"
    assert np.array_equal(v.commands_per_cycle, s.commands_per_cycle)
    assert v.status == s.status and len(s.status) >= 90
    assert s.harness["reference_mismatches"] == 0 and s.first_mismatch == ""
    # frac-ecu's own counters (printed at SIGTERM) = the in-process ECU's = the reference's
    app_keys = [k for k in v.ecu_counters if k not in ("tx_overflow", "restarts")]
    assert {k: s.ecu_counters[k] for k in app_keys} == {k: v.ecu_counters[k] for k in app_keys}
    assert {k: s.reference_counters[k] for k in app_keys} == {k: v.ecu_counters[k] for k in app_keys}
    assert v.ecu_counters["corner_faults"] == 2 and v.ecu_counters["mode_changes"] == 2
    # lockstep logs carry start + simulated time: from the same start the two buses give byte-identical logs
    text_v = (logs / "virtual.log").read_text()
    assert text_v == (logs / "socketcan.log").read_text()
    assert len(text_v.splitlines()) == s.harness["logged_frames"] > 5000
    figures["virtual_vs_vcan"] = {"cycles": s.completed_cycles, "status_frames": len(s.status),
                                  "vcan_run_s": s.timings_s.get("run_s"), "virtual_run_s": v.timings_s.get("run_s"),
                                  "ecu_start_s": s.timings_s.get("ecu_start_s")}  # fmt: skip


def test_cli_on_vcan_writes_results_and_a_log_can_utils_read(results: Path) -> None:
    out = results / "cli-run"
    rc = cli.main(["hil", "--interface", "socketcan", "--channel", CHANNEL, "--duration", "0.3", "--out", str(out),
                   "--no-plots", "--quiet", "--tester", "0.1:mode=passive"])  # fmt: skip
    assert rc == 0
    for name in ("metrics.json", "hil.json", "timeseries_frac-fixed.npz", "bus.log"):
        assert (out / name).is_file(), name
    asc = subprocess.run(["log2asc", "-I", str(out / "bus.log"), CHANNEL], capture_output=True, text=True, check=True)
    frames = [ln for ln in asc.stdout.splitlines() if " CANFD " in ln]
    assert len(frames) == 300 * 6 + 30 * 3 + 1, "4 sensor + TestClock + command per cycle, 3 status per 10, 1 TesterCmd"


def _cli_error(args: list[str], capsys: pytest.CaptureFixture[str]) -> str:
    rc = cli.main(["hil", "--quiet", "--no-plots", *args])
    err = capsys.readouterr().err.strip().splitlines()
    assert rc == 2
    return err[-1]


def test_missing_interface_is_one_line_and_exit_2(results: Path, capsys: pytest.CaptureFixture[str]) -> None:
    line = _cli_error(["--interface", "socketcan", "--channel", "vcan9", "--out", str(results / "e1")], capsys)
    assert line.startswith("frac: error: no CAN interface 'vcan9'")


def test_ecu_that_never_answers_is_a_timeout_naming_the_cycle(
    results: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    line = _cli_error(["--interface", "socketcan", "--channel", CHANNEL, "--external-ecu", "--response-timeout", "1",
                       "--out", str(results / "e2")], capsys)  # fmt: skip
    assert line.startswith("frac: error: no answer from the ECU for cycle 0 (t = 0.000 s)")
    logged = (results / "e2" / "bus.log").read_text().count(" T\n")
    assert logged == 5, "the cycle's 4 sensor frames and its TestClock are in the log"


def test_crashing_ecu_is_reported_and_results_so_far_are_kept(
    results: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    from frac.hil.ecu_process import find_ecu

    wrapper = tmp_path / "crashing-ecu"
    wrapper.write_text(f'#!/bin/sh\n(sleep 3; kill -SEGV $$) &\nexec "{find_ecu()}" "$@"\n')
    wrapper.chmod(0o755)
    out = results / "e3"
    line = _cli_error(["--interface", "socketcan", "--channel", CHANNEL, "--ecu", str(wrapper), "--duration", "60",
                       "--out", str(out)], capsys)  # fmt: skip
    assert line.startswith("frac: error: crashing-ecu exited with signal SIGSEGV at cycle ")
    import json

    doc = json.loads((out / "hil.json").read_text())
    assert doc["error"] and doc["completed_cycles"] > 0
    with np.load(out / "timeseries_frac-fixed.npz") as ts:
        assert len(ts["t_s"]) == doc["completed_cycles"]


def test_realtime_on_vcan_reports_latency_jitter_and_misses(calibration: Calibration, figures: dict[str, Any]) -> None:
    for scale in (0.1, 1.0):
        cfg = HilConfig(road=make_road(ROAD, calibration.vehicle, **ROAD_OPTIONS), duration_s=0.3,
                        interface="socketcan", channel=CHANNEL, timing="realtime", time_scale=scale,
                        response_timeout_s=5.0)  # fmt: skip
        r = run_hil(calibration, cfg).realtime
        assert r is not None and r.cycles == 300
        assert r.latency is not None and r.jitter is not None and r.jitter.n == 299
        assert r.lateness is not None and r.lateness.n == 300
        assert r.latency.n == r.cycles - r.missing_commands, "every cycle is answered in time, late or never"
        assert r.latency.median_ms <= r.latency.p99_ms <= r.latency.max_ms
        figures[f"realtime_scale_{scale:g}"] = r.as_dict()


# ------------------------------------------------------------------ attacks on frac-ecu itself (C, timed in the VM)

ATTACK_SOURCES = ("tests/hil/attack_vcan.c", "firmware/src/frac_e2e.c", "firmware/src/frac_aes.c",
                  "firmware/src/frac_cmac.c", "firmware/src/frac_secoc.c", "firmware/keys/frac_secoc_dev_key.c")


@pytest.fixture(scope="session")
def attack_tool(results: Path) -> Path:
    """tests/hil/attack_vcan.c, built on the host by run-hil-tests.sh (FRAC_ATTACK_VCAN) or here with cc."""
    built = os.environ.get("FRAC_ATTACK_VCAN")
    if built and Path(built).is_file():
        return Path(built)
    out = results / "attack_vcan"
    root = Path(__file__).resolve().parents[2]
    subprocess.run(["cc", "-O2", "-std=c99", f"-I{root / 'firmware/include'}", f"-I{root / 'firmware/generated'}",
                    *(str(root / s) for s in ATTACK_SOURCES), "-o", str(out)], check=True)  # fmt: skip
    return out


#: frac-ecu's clock and the tool's sensor periods, x wall time: under qemu TCG (the CI VM) neither process holds a
#: 1 ms period, so both run at 0.1 (10 ms periods; frac-ecu --test-time-scale); on a host with vcan at 1
_IN_VM = os.environ.get("FRAC_VCAN_PATH") == "vm"
ATTACK_SCALE = float(os.environ.get("FRAC_ATTACK_TIME_SCALE", "0.1" if _IN_VM else "1"))


def _attack(tool: Path, scenario: str, *ecu_args: str) -> tuple[dict[str, Any], dict[str, int]]:
    """Start frac-ecu (its own tick unless told otherwise), run one scenario, stop it: (tool's JSON, counters)."""
    import json

    from frac.hil.ecu_process import EcuProcess, find_ecu

    scaled = ATTACK_SCALE != 1.0 and "--test-virtual-clock" not in ecu_args
    if scaled:
        ecu_args = (*ecu_args, "--test-time-scale", repr(ATTACK_SCALE))
    ecu = EcuProcess(find_ecu(), CHANNEL, ready_timeout_s=20.0, extra_args=ecu_args)
    ecu.start()
    try:
        cmd = [str(tool), CHANNEL, scenario, *([repr(ATTACK_SCALE)] if scaled else [])]
        out = subprocess.run(cmd, capture_output=True, text=True, timeout=240, check=True)
    finally:
        counters = ecu.close()
    doc = json.loads(out.stdout.strip().splitlines()[-1])
    print(f"attack_vcan {scenario} (time scale {ATTACK_SCALE:g}):", doc, {k: v for k, v in counters.items() if v})
    return doc, counters


def test_frac_ecu_steps_on_its_own_tick_and_a_flood_of_1000_frames_gives_no_extra_command(
    attack_tool: Path, figures: dict[str, Any]
) -> None:
    doc, c = _attack(attack_tool, "rate")
    figures["attack_rate"] = {**doc, "time_scale": ATTACK_SCALE, "ecu_ticks": c.get("ticks"),
                              "deadline_misses": c.get("port.deadline_misses")}  # fmt: skip
    # 150 periods of >= 1 ms of the ECU's clock: one command per ms of it (VM scheduling: +-40 %), never per frame
    ecu_ms = doc["phase_a_ms"] * ATTACK_SCALE
    assert 0.6 * ecu_ms <= doc["cmds_a"] <= 1.4 * ecu_ms + 5
    # issue 10: 1000 valid FL frames in 1 ms gave 1000 ActuatorCmds; now the tick's count over the window
    assert doc["cmds_flood"] <= doc["flood_window_ms"] * ATTACK_SCALE * 1.4 + 5 and doc["cmds_flood"] < 200
    # every frame sent is received or counted as dropped by the kernel's queue (SO_RXQ_OVFL: a loaded VM dropped 56)
    dropped = c.get("port.rx_queue_dropped", 0)
    assert c["too_fast"] + dropped >= 900 and c["rx_frames"] + dropped >= 4 * 275 + 1000
    assert doc["degrade_seen"][0] & (1 << 5), "FL degraded TOO_FAST"
    assert c["tester_commands"] == 0 and c["masquerade"] == 0


def test_frac_ecu_acts_only_on_authentic_fresh_commands(attack_tool: Path) -> None:
    doc, c = _attack(attack_tool, "tester")
    assert doc["passive_after_cmd"] == 1 and doc["passive_after_replay"] == 0 and doc["passive_after_forgery"] == 0
    assert doc["mode_reason_last"] == 1 and doc["devkey_seen"] == 1
    assert c["tester_stale"] == 1 and c["tester_bad_mac"] == 1
    # 100 commands microseconds apart: one verified per minimum gap (6 ms of the ECU's clock) of the burst's span;
    # sent in well under a gap that is exactly one, but a loaded VM can stop the sender mid-burst
    extra = c["tester_commands"] - 3
    assert 0 <= extra <= doc["burst_ms"] * ATTACK_SCALE / 6.0, (extra, doc["burst_ms"])
    assert c["too_fast"] >= 99 - extra
    if extra == 0:
        assert doc["mode_after_burst"] == 2, "the burst's first command (FUZZY) is the one verified"
    verdicts = {"ACCEPTED": 1, "TOO_FAST": 3, "BAD_MAC": 8, "STALE": 10}
    assert all(doc["verdict_seen"] & (1 << v) for v in verdicts.values()), doc["verdict_seen"]


def test_frac_ecu_flags_a_masquerade_of_its_own_id(attack_tool: Path) -> None:
    doc, c = _attack(attack_tool, "masquerade")
    assert c["masquerade"] == 20 and doc["masquerade_seen"] >= 1


def _attack_undisturbed(tool: Path, scenario: str, *ecu_args: str) -> tuple[dict[str, Any], dict[str, int]]:
    """:func:`_attack`, run once more when every corner timed out: then the VM stopped the genuine senders for at
    least 3 periods, and what the run shows is that stall (and what the ECU did after it), not its reaction to the
    attack. The second run's result is asserted whatever it shows."""
    doc, c = _attack(tool, scenario, *ecu_args)
    if c.get("timeout", 0) >= 4:
        print(f"attack_vcan {scenario}: every corner timed out (the VM stalled the genuine senders); running it again")
        doc, c = _attack(tool, scenario, *ecu_args)
    return doc, c


def test_frac_ecu_never_uses_a_forged_or_implausible_sensor_sample(attack_tool: Path, figures: dict[str, Any]) -> None:
    doc, c = _attack_undisturbed(attack_tool, "sensor")
    figures["attack_sensor"] = {k: doc[k] for k in ("fl_max_step_implausible", "fl_force_end_implausible")}
    # a forged FL frame racing each genuine one: the pair is too close, neither is used, FL degrades TOO_FAST (a
    # genuine frame the VM delayed past the minimum gap after its forgery is refused as a repeated counter instead)
    assert c["too_fast"] + c["counter_repeated"] >= 10 and c["too_fast"] >= 5 and doc["degrade_seen"][0] & (1 << 5)
    # +-0.16 m every period (issue 10: +-2 kN chatter): rejected as implausible, FL ramps down, no chatter
    assert c["implausible_step"] >= 30 and doc["degrade_seen"][0] & (1 << 6)
    assert doc["fl_max_step_implausible"] <= 1000, "never more than the slew limit per step"
    assert doc["fl_force_end_implausible"] == 0
    # the implausible frames are E2E-valid: every rejection is the rate or the plausibility check, never E2E (the
    # status frame's E2eStatusFL is the worst of 10 steps, so under a loaded TCG VM it may never read VALID)
    assert not doc["e2e_seen"][0] & (1 << 4), "E2E-valid: plausibility rejects"
    assert c["rx_frames"] - c["rx_accepted"] == c["too_fast"] + c.get("counter_repeated", 0) + c["implausible_step"]
    assert all(d & ~((1 << 0) | (1 << 1) | (1 << 8)) == 0 for d in doc["degrade_seen"][1:]), "others untouched"


def test_frac_ecu_counts_frames_the_kernel_dropped(attack_tool: Path, figures: dict[str, Any]) -> None:
    _, c = _attack(attack_tool, "overflow", "--rcvbuf", "4096")
    figures["rx_queue_dropped"] = c["port.rx_queue_dropped"]
    assert c["port.rx_queue_dropped"] > 0, "SO_RXQ_OVFL drops were never counted before issue 10"
    assert c["port.rx_frames"] + c["port.rx_queue_dropped"] <= 20000 + 4 * 60 + 10
    assert c["port.rx_kernel_timestamps"] == c["port.rx_frames"]


def test_frac_ecu_test_virtual_clock_steps_only_on_testclock(attack_tool: Path) -> None:
    doc, c = _attack(attack_tool, "virtual", "--test-virtual-clock")
    assert doc["one_cmd_per_tick"] == 1 and doc["cmds_flood"] == 0
    assert c["port.test_clock_frames"] == 50 and c["ticks"] == 50


def test_frac_ecu_reopens_a_lost_interface_and_refuses_a_classic_one(results: Path) -> None:
    """Link supervision (docs/ecu.md section 5): down/up is counted and survived; a classic-MTU interface is exit 2."""
    import time

    from frac.hil.ecu_process import EcuProcess, find_ecu

    ecu = EcuProcess(find_ecu(), CHANNEL, ready_timeout_s=20.0)
    ecu.start()
    try:
        time.sleep(0.3)
        subprocess.run(["ip", "link", "set", CHANNEL, "down"], check=True)
        time.sleep(0.3)
        subprocess.run(["ip", "link", "set", CHANNEL, "up"], check=True)
        time.sleep(2.0)
    finally:
        c = ecu.close()
    assert c["port.link_lost"] >= 1 and c["port.reopened"] >= 1 and c["ticks"] > 100
    subprocess.run(["ip", "link", "add", "dev", "fraccl0", "type", "vcan"], check=True)
    try:
        subprocess.run(["ip", "link", "set", "fraccl0", "mtu", "16", "up"], check=True)  # vcan's default is 72
        res = subprocess.run([str(find_ecu()), "--channel", "fraccl0"], capture_output=True, text=True, timeout=20)
        assert res.returncode == 2 and "is not CAN FD" in res.stderr
    finally:
        subprocess.run(["ip", "link", "del", "fraccl0"], check=False)


# ------------------------------------------------------------------ XCP on frac-ecu (pyxcp over vcan0)

#: a test key (no key is in the repository; `frac xcp --key-file` reads the same 32 hex digits)
XCP_KEY = bytes.fromhex("00112233445566778899aabbccddeeff")


def test_frac_ecu_xcp_session_daq_refused_write_and_stored_page(tmp_path: Path, figures: dict[str, Any]) -> None:
    """frac-ecu's XCP slave through the project's pyxcp client: CONNECT, GET_STATUS, SHORT_UPLOAD, GET_SEED/UNLOCK,
    DOWNLOAD + read-back, a refused out-of-limits write, ~1 s of DAQ on the control-step event, STORE_CAL_REQ; then
    two power-ons: the stored page is loaded, and a corrupted one is refused (reference kept, said and counted)."""
    import struct
    import time

    from frac.hil.ecu_process import EcuProcess, find_ecu
    from frac.xcp import layout
    from frac.xcp.client import XcpError, XcpSession, XcpTarget, signal_by_name

    key_file, store = tmp_path / "cal.key", tmp_path / "cal.bin"
    key_file.write_text(XCP_KEY.hex() + "\n")
    args = ("--xcp-key-file", str(key_file), "--cal-store", str(store),
            *(("--test-time-scale", repr(ATTACK_SCALE)) if ATTACK_SCALE != 1.0 else ()))  # fmt: skip
    target = XcpTarget(interface="socketcan", channel=CHANNEL, timeout_s=2.0, key=XCP_KEY)
    fmax = layout.characteristic("force_limit")
    cycle = signal_by_name("cycle_counter")

    def start() -> EcuProcess:
        ecu = EcuProcess(find_ecu(), CHANNEL, ready_timeout_s=20.0, extra_args=args)
        ecu.start()
        return ecu

    t0 = time.monotonic()
    ecu = start()
    try:
        t_session = time.monotonic()
        with XcpSession(target) as s:  # CONNECT, GET_COMM_MODE_INFO, GET_STATUS + GET_SEED/UNLOCK of both resources
            connect_s = time.monotonic() - t_session
            status = s.master.getStatus()
            assert not status.resourceProtectionStatus.calpag and not status.resourceProtectionStatus.daq
            c1 = struct.unpack("<I", bytes(s.master.shortUpload(4, cycle.address))[:4])[0]
            reference_fmax = s.read("force_limit")
            s.write("force_limit", [1500.0])  # one DOWNLOAD, range-checked by the ECU
            assert s.read("force_limit") == [1500.0]
            with pytest.raises(XcpError, match="ERR_OUT_OF_RANGE"):  # 4001 N, past the tool's own check
                s.download(fmax.address, struct.pack("<i", 4001 * 2**16))
            assert s.read("force_limit") == [1500.0], "a refused write changes nothing"
            c2 = struct.unpack("<I", bytes(s.master.shortUpload(4, cycle.address))[:4])[0]
            assert c2 > c1, "the ECU steps on its own tick during the session"
            t_daq_setup = time.monotonic()
            stop = s.start_daq([cycle, signal_by_name("force_cmd_FL"), signal_by_name("mode")])
            t_daq = time.monotonic()
            time.sleep(1.0)
            rec = stop()
            daq_wall_s = time.monotonic() - t_daq
            daq_setup_s = t_daq - t_daq_setup
            s.store(timeout_s=10.0)  # SET_REQUEST STORE_CAL_REQ, polled by GET_STATUS until the file is written
        session_s = time.monotonic() - t_session
    finally:
        c = ecu.close()
    n = len(rec.timestamps_us)
    steps = rec.raw[:, 0]
    span_s = (int(rec.timestamps_us[-1]) - int(rec.timestamps_us[0])) / 1e6
    ecu_rate = (n - 1) / span_s  # samples per second of the ECU's (scaled) clock: its control rate, 1 kHz
    wall_rate = n / daq_wall_s
    figures["xcp_vcan"] = {"session_s": round(session_s, 2), "connect_unlock_s": round(connect_s, 2),
                           "daq_setup_s": round(daq_setup_s, 2), "ecu_start_s": round(t_session - t0, 2),
                           "daq_samples": n, "daq_wall_s": round(daq_wall_s, 2),
                           "daq_rate_ecu_clock_hz": round(ecu_rate, 1), "daq_rate_wall_hz": round(wall_rate, 1),
                           "time_scale": ATTACK_SCALE, "deadline_misses": c.get("port.deadline_misses")}  # fmt: skip
    print("xcp on vcan:", figures["xcp_vcan"])
    assert np.array_equal(steps, np.arange(steps[0], steps[0] + n)), "one sample per control step, none lost"
    assert 600.0 <= ecu_rate <= 1400.0, "DAQ at the control rate (1 kHz of the ECU's clock; VM scheduling +-40 %)"
    assert 0.5 * 1000.0 * ATTACK_SCALE <= wall_rate <= 1.5 * 1000.0 * ATTACK_SCALE + 5
    assert c["xcp.xcp_writes_committed"] == 1 and c["xcp.writes_out_of_limits"] == 1
    assert c["xcp.xcp_key_failures"] == 0 and c["xcp.seeds"] == 2
    assert c["xcp.xcp_dto_dropped"] == 0 and c["xcp.tx_failed"] == 0 and c["xcp.xcp_dto_sent"] >= n
    assert c["xcp.stores"] == 1 and c["port.cal_store_writes"] == 1 and c["port.cal_store_loaded"] == 0
    assert c["rx_frames"] == 0 and c["unknown_id"] == 0, "no XCP frame reached the application"

    # power-on with the stored page: F_max = 1500 N from the file
    t_restart = time.monotonic()
    ecu = start()
    try:
        assert any("stored calibration page loaded" in ln for ln in ecu.stderr_lines())
        with XcpSession(target) as s:
            assert s.read("force_limit") == [1500.0]
    finally:
        c = ecu.close()
    assert c["port.cal_store_loaded"] == 1 and c["xcp.nvm_loaded"] == 1
    figures["xcp_vcan"]["power_on_and_read_s"] = round(time.monotonic() - t_restart, 2)
    # power-on with a corrupted page (one bit of F_max): refused, the built-in reference, one line, counted
    image = bytearray(store.read_bytes())
    image[16 + fmax.offset + 2] ^= 0x01
    store.write_bytes(bytes(image))
    ecu = start()
    try:
        refused = [ln for ln in ecu.stderr_lines() if "stored calibration page refused" in ln]
        assert len(refused) == 1 and "CRC-32 mismatch" in refused[0]
        with XcpSession(target) as s:
            assert s.read("force_limit") == reference_fmax
    finally:
        c = ecu.close()
    assert c["port.cal_store_refused"] == 1 and c["xcp.nvm_refused"] == 1 and c["port.cal_store_loaded"] == 0
    figures["xcp_vcan"]["test_s"] = round(time.monotonic() - t0, 1)
