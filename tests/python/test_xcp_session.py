"""pyxcp against the ECU's XCP slave (firmware/src/frac_ecu_xcp.c) on python-can's virtual bus.

The in-process ECU is the C application of frac-ecu with its XCP binding; pyxcp 0.29.20 is the
master (through frac.xcp.client). Asserted: the documented answer to each request (docs/xcp.md
section 11) and that nothing XCP does moves the control outputs except an accepted write.
"""

from __future__ import annotations

import struct
import time
from collections.abc import Iterator
from pathlib import Path

import can
import numpy as np
import pytest

pytest.importorskip("pyxcp")

from pyxcp.checksum import check as crc_check

from frac.calibration import load_calibration
from frac.codegen.calibration_header import law_constants
from frac.codegen.fam_tables import fam_tables
from frac.hil.inprocess_ecu import InProcessEcuNode, wall_clock_us
from frac.hil.session import HilConfig, run_hil
from frac.road import make_road
from frac.sil.ecu import InProcessEcu
from frac.sil.xcp import InProcessXcp
from frac.xcp import layout
from frac.xcp.client import XcpError, XcpSession, XcpTarget
from frac.xcp.frames import xcp_ids
from frac.xcp.hil import XcpAttachment

pytestmark = pytest.mark.firmware
KEY = bytes.fromhex("000102030405060708090a0b0c0d0e0f")


class Rig:
    """An in-process ECU with XCP served from a thread on its own virtual channel (no car: no steps)."""

    def __init__(self, channel: str, nvm: Path | None = None) -> None:
        self.ecu = InProcessEcu()
        self.xcp = InProcessXcp(self.ecu, KEY, nvm_path=nvm)
        self.ecu_bus = can.Bus(interface="virtual", channel=channel, fd=True)
        self.node = InProcessEcuNode(self.ecu_bus, self.ecu, wall_clock_us(), xcp=self.xcp)
        self.node.start_thread(poll_s=0.002)
        self.channel = channel
        self.buses: list[can.BusABC] = []

    def bus(self) -> can.BusABC:
        b = can.Bus(interface="virtual", channel=self.channel, fd=True)
        self.buses.append(b)
        return b

    def session(self, key: bytes = KEY) -> XcpSession:
        return XcpSession(XcpTarget(bus=self.bus(), key=key, timeout_s=0.5))

    def close(self) -> None:
        self.node.stop_thread()
        for b in [*self.buses, self.ecu_bus]:
            b.shutdown()


@pytest.fixture
def rig(request: pytest.FixtureRequest, tmp_path: Path) -> Iterator[Rig]:
    r = Rig(f"xcp-{request.node.name}", nvm=tmp_path / "nvm.bin")
    yield r
    r.close()


def test_connect_unlock_identify(rig: Rig) -> None:
    with rig.session() as s:
        st = s.master.getStatus()
        assert not st.resourceProtectionStatus.calpag and not st.resourceProtectionStatus.daq
        assert s.master.slaveProperties.maxCto == 64 and s.master.slaveProperties.maxDto == 64
        assert str(s.master.identifier(1)) == "frac_ecu.a2l"
    c = rig.xcp.counters()
    assert c["seeds"] == 2 and c["xcp_key_failures"] == 0


def test_upload_is_the_reference_calibration(rig: Rig) -> None:
    cal = load_calibration()
    consts = law_constants(cal).as_dict()
    with rig.session() as s:
        for c in layout.CHARACTERISTICS:
            data = s.upload(c.address, c.size * c.count)
            fmt = {"SLONG": "<i", "A_INT64": "<q"}[c.datatype]
            raw = [struct.unpack_from(fmt, data, i * c.size)[0] for i in range(c.count)]
            if c.name == "fam_lambda":
                assert raw == list(fam_tables(cal).lambda_q24)
            elif c.name == "fam_kd":
                assert raw == list(fam_tables(cal).kd_q14)
            else:
                want = consts[c.name]
                assert raw == (list(want) if isinstance(want, tuple) else [want]), c.name


def test_download_upload_checksum_revert_store(rig: Rig, tmp_path: Path) -> None:
    with rig.session() as s:
        s.write("constant_kd", [1500.0])
        s.write("k0", [15000.0, 15500.0, 21000.0, 21500.0])
        assert s.read("constant_kd") == [1500.0]
        assert s.read("k0") == [15000.0, 15500.0, 21000.0, 21500.0]
        for region in range(layout.REGION_MEAS):  # BUILD_CHECKSUM = CRC of the uploaded bytes, whole regions
            addr, n = layout.region_address(region), layout.region_length(region)
            assert s.checksum(addr, n) == crc_check(s.upload(addr, n), "XCP_CRC_16_CITT")
        s.store()
        image = (tmp_path / "nvm.bin").read_bytes()  # the emulated NVM: header, the working page, CRC-32
        off = 16 + layout.characteristic("constant_kd").offset
        assert image[:4] == b"FRCL" and struct.unpack_from("<i", image, off)[0] == 1500 * 2**14
        assert len(image) == 16 + sum(layout.region_length(r) for r in range(layout.REGION_MEAS)) + 4
        assert image[16:-4] == rig.xcp.working_page()
        s.revert()
        assert s.read("constant_kd") == [326.5]  # the reference page: default.toml
    assert rig.xcp.counters()["xcp_writes_committed"] == 2
    # a power-on with that NVM (frac-ecu --cal-store reads the same file): the stored page is the working page
    nvm = tmp_path / "nvm.bin"
    fresh = InProcessXcp(InProcessEcu(), KEY, nvm_path=nvm)
    assert fresh.nvm_status == "stored page loaded" and fresh.working_page() == image[16:-4]
    assert fresh.counters()["nvm_loaded"] == 1
    nvm.write_bytes(image[:-1] + bytes([image[-1] ^ 1]))  # one bit of the CRC: refused, the reference page stays
    refused = InProcessXcp(InProcessEcu(), KEY, nvm_path=nvm)
    assert refused.nvm_status == "stored page refused: CRC-32 mismatch (corrupted)"
    assert refused.counters()["nvm_refused"] == 1 and refused.working_page() == rig.xcp.working_page()


def test_wrong_key_closes_the_session_and_locks_out_seeds(rig: Rig) -> None:
    with pytest.raises(XcpError, match="ERR_ACCESS_LOCKED"):
        rig.session(key=bytes(16)).__enter__()
    c = rig.xcp.counters()
    assert c["xcp_key_failures"] == 1
    # within the 1 s lockout even the right key gets no seed
    with pytest.raises(XcpError, match="ERR_RESOURCE_TEMPORARY_NOT_ACCESSIBLE"):
        rig.session().__enter__()
    assert rig.xcp.counters()["seeds_refused"] >= 1
    time.sleep(1.05)  # FRAC_ECU_XCP_LOCKOUT_US later the right key unlocks
    with rig.session() as s:
        assert not s.master.getStatus().resourceProtectionStatus.calpag
    assert rig.ecu.counters()["rx_frames"] == 0  # nothing of it reached the application


def test_refused_writes_change_nothing(rig: Rig) -> None:
    kd = layout.characteristic("constant_kd")
    with rig.session() as s:
        before = s.upload(layout.region_address(0), layout.region_length(0))
        curve_before = s.upload(layout.FAM_KD_ADDRESS, 1028)
        with pytest.raises(XcpError, match="ERR_OUT_OF_RANGE"):  # beyond the A2L limit (100000 N s/m)
            s.download(kd.address, struct.pack("<i", 100_001 * 2**14))
        with pytest.raises(XcpError, match="ERR_OUT_OF_RANGE"):  # force limit above the DBC's 4000 N
            s.download(layout.characteristic("force_limit").address, struct.pack("<i", 4001 * 2**16))
        with pytest.raises(XcpError, match="ERR_OUT_OF_RANGE"):  # not whole newtons
            s.download(layout.characteristic("force_limit").address, struct.pack("<i", 2000 * 2**16 + 1))
        with pytest.raises(XcpError, match="ERR_OUT_OF_RANGE"):  # half a value while the law runs on it
            s.download(kd.address, b"\x00\x00")
        with pytest.raises(XcpError, match="ERR_WRITE_PROTECTED"):  # derived constant
            s.download(layout.characteristic("beta").address, struct.pack("<i", 1))
        with pytest.raises(XcpError, match="ERR_WRITE_PROTECTED"):  # a FAM curve while the law uses it
            s.download(layout.FAM_KD_ADDRESS, struct.pack("<i", 1000 * 2**14))
        with pytest.raises(XcpError, match="ERR_ACCESS_DENIED"):  # outside the map
            s.download(0x0003_0000, b"\x01")
        with pytest.raises(XcpError, match="ERR_WRITE_PROTECTED"):  # measurements are read-only
            s.download(layout.MEAS_ADDRESS, b"\x01")
        # an inconsistent working page is refused at the switch back: the law stays on the reference page
        s.set_ecu_page(1)
        s.download(layout.FAM_KD_ADDRESS + 2, b"\xff\x7f")  # offline: bytes allowed, now kd[0] is out of limits
        with pytest.raises(XcpError, match="ERR_PAGE_NOT_VALID"):
            s.set_ecu_page(0)
        assert s.master.getCalPage(0x01, 0) == 1
        s.download(layout.FAM_KD_ADDRESS, curve_before[:4])
        s.set_ecu_page(0)
        assert s.upload(layout.region_address(0), layout.region_length(0)) == before
        assert s.upload(layout.FAM_KD_ADDRESS, 1028) == curve_before
    c = rig.xcp.counters()
    assert c["writes_out_of_limits"] == 3 and c["writes_misaligned"] == 1 and c["writes_curve_live"] == 1
    assert c["page_switch_refused"] == 1


def test_malformed_xcp_frames_are_counted_and_never_reach_the_application(rig: Rig) -> None:
    request, response = xcp_ids()
    bus = rig.bus()
    frames = [
        can.Message(arbitration_id=request, data=b"\xff\x00", is_extended_id=False),  # classic CONNECT: accepted too
        can.Message(arbitration_id=request, data=b"", is_fd=True, is_extended_id=False),  # empty
        can.Message(arbitration_id=request, is_remote_frame=True, is_extended_id=False, dlc=2),
        can.Message(arbitration_id=request, data=b"\xff\x00", is_fd=True, is_extended_id=False),  # CONNECT
        can.Message(arbitration_id=request, data=b"\x42", is_fd=True, is_extended_id=False),  # unknown command
        can.Message(arbitration_id=request, data=b"\xf6", is_fd=True, is_extended_id=False),  # SET_MTA, too short
        can.Message(arbitration_id=request, data=bytes(range(64)), is_fd=True, is_extended_id=False),
    ]
    for f in frames:
        bus.send(f)
    answers = []
    while (m := bus.recv(0.5)) is not None:
        if m.arbitration_id == response:
            answers.append(bytes(m.data[:2]))
    assert answers[0][0] == 0xFF  # CONNECT answered
    assert b"\xfe\x20" in answers and b"\xfe\x21" in answers  # ERR_CMD_UNKNOWN, ERR_CMD_SYNTAX
    c = rig.xcp.counters()
    assert c["frames"] == 7 and c["bad_frames"] == 2  # the empty and the remote frame
    assert rig.ecu.counters()["rx_frames"] == 0 and rig.ecu.counters()["unknown_id"] == 0


# ---------------------------------------------------------------------------------------------- HIL runs

CAL = None


def _road():  # a 5 cm bump at 0.6 s
    cal = load_calibration()
    return cal, make_road("bump", cal.vehicle, start_m=12.0)


def test_daq_10s_at_1khz_no_lost_sample_and_outputs_bit_identical() -> None:
    cal, road = _road()
    plain = run_hil(cal, HilConfig(road=road, duration_s=10.0, channel="xcp-daq-plain"))
    att = XcpAttachment(key=KEY)
    measured = run_hil(cal, HilConfig(road=road, duration_s=10.0, channel="xcp-daq", xcp=att))
    assert att.errors == []
    assert np.array_equal(plain.forces_raw, measured.forces_raw)  # measuring changes no output bit
    rec = att.recording
    assert rec is not None
    n = measured.completed_cycles
    assert n == 10_000 and len(rec.timestamps_us) == n  # one sample per control step, none lost
    names = [s.name for s in rec.signals]
    cycles = rec.raw[:, names.index("cycle_counter")]
    assert np.array_equal(cycles, np.arange(1, n + 1))
    assert np.array_equal(np.diff(rec.timestamps_us), np.full(n - 1, 1000))  # the step's time, 1 µs ticks
    # the sampled ActuatorCmd force of step k is what the plant applied in cycle k
    for j, corner in enumerate(("FL", "FR", "RL", "RR")):
        assert np.array_equal(rec.raw[:, names.index(f"force_cmd_{corner}")], measured.forces_raw[:, j])
    assert att.xcp is not None and att.xcp.counters()["xcp_dto_dropped"] == 0


def test_kd_change_mid_run_shows_in_the_ride_metrics() -> None:
    cal, road = _road()
    k_change = 500  # 0.5 s, before the bump
    scale = 1.5

    def kd_scale(s: XcpSession) -> None:
        s.write("fam_kd", [v * scale for v in s.read("fam_kd")])

    base_att = XcpAttachment(key=KEY, signals=("kd_FL",))
    base = run_hil(cal, HilConfig(road=road, duration_s=2.0, channel="xcp-kd-0", xcp=base_att))
    att = XcpAttachment(key=KEY, signals=("kd_FL",), actions={k_change: kd_scale})
    tuned = run_hil(cal, HilConfig(road=road, duration_s=2.0, channel="xcp-kd-1", xcp=att))
    assert att.errors == [] and att.recording is not None and base_att.recording is not None
    assert np.array_equal(base.forces_raw[:k_change], tuned.forces_raw[:k_change])  # no effect before
    assert not np.array_equal(base.forces_raw[k_change:], tuned.forces_raw[k_change:])
    kd_base, kd_tuned = base_att.recording.values[:, 0], att.recording.values[:, 0]
    assert np.array_equal(kd_tuned[:k_change], kd_base[:k_change])
    # the first step on the new curve: the same z, so K_D is 1.5x (to the curve's Q18.14 rounding)
    assert kd_tuned[k_change] == pytest.approx(scale * kd_base[k_change], rel=1e-6)
    m0, m1 = base.simulation.metrics(), tuned.simulation.metrics()
    changed = [k for k in m0 if isinstance(m0[k], float) and abs(m1[k] - m0[k]) > 1e-3 * max(abs(m0[k]), 1e-12)]
    assert changed, "a 1.5x K_D must change the ride metrics"


# ---------------------------------------------------------------------------------------------- the CLI


def test_frac_hil_xcp_log_writes_mf4_and_csv(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    from asammdf import MDF

    from frac.cli import main

    for suffix in (".mf4", ".csv"):
        log = tmp_path / f"daq{suffix}"
        rc = main(["hil", "--road", "bump", "--duration", "0.3", "--out", str(tmp_path / f"hil{suffix}"),
                   "--no-plots", "--quiet", "--log-format", "none", "--xcp-log", str(log),
                   "--xcp-signal", "cycle_counter", "--xcp-signal", "force_cmd_FL"])  # fmt: skip
        assert rc == 0, capsys.readouterr().err
        assert "XCP DAQ: 300 samples of 2 signals in 300 control steps" in capsys.readouterr().out
        if suffix == ".csv":
            rows = log.read_text(encoding="utf-8").splitlines()
            assert rows[0] == "time_s,cycle_counter,force_cmd_FL [N]" and len(rows) == 301
            assert rows[1].split(",")[:2] == ["0.000000", "1"]
        else:
            with MDF(log) as mdf:
                sig = mdf.get("cycle_counter")
                assert np.array_equal(sig.samples, np.arange(1, 301)) and sig.timestamps[1] == pytest.approx(1e-3)


def test_frac_xcp_errors_are_one_line_exit_2(capsys: pytest.CaptureFixture[str]) -> None:
    from frac.cli import main

    cases = [
        (["xcp", "--in-process", "write", "constant_kd", "1e9"], "outside its limits"),
        (["xcp", "--in-process", "write", "beta", "0.5"], "read-only"),
        (["xcp", "--in-process", "read", "no_such"], "no characteristic 'no_such'"),
        (["xcp", "--in-process", "measure", "sigma_XX"], "no measurement 'sigma_XX'"),
        (["xcp", "--in-process", "measure", "sigma_FL", "--out", "x.txt"], ".mf4 (asammdf) or .csv"),
    ]
    for argv, text in cases:
        assert main(argv) == 2
        err = capsys.readouterr().err
        assert text in err and len(err.strip().splitlines()) == 1 and "Traceback" not in err, err
    assert main(["xcp", "--in-process", "write", "constant_kd", "1500"]) == 0
    assert "constant_kd = 1500 N s/m" in capsys.readouterr().out
