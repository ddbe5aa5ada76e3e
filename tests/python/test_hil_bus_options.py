"""Every python-can interface for ``frac hil``: options reach ``can.Bus``; bad ones are one line and exit 2."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import can
import pytest

from frac.cli import main as frac_main
from frac.hil.bus import BusOptions, open_bus, parse_bus_kwargs
from frac.hil.errors import BusError


def test_bus_kwargs_are_cast_as_python_can_does() -> None:
    assert parse_bus_kwargs(["app_name=FRAC", "serial=1234", "sjw_abr=8", "fd_non_iso=False", "f=2.5"]) == {
        "app_name": "FRAC", "serial": 1234, "sjw_abr": 8, "fd_non_iso": False, "f": 2.5,
    }  # fmt: skip
    with pytest.raises(BusError, match="KEY=VALUE"):
        parse_bus_kwargs(["serial"])


def test_adapter_options_reach_can_bus(monkeypatch: pytest.MonkeyPatch, tmp_path: Path,
                                       capsys: pytest.CaptureFixture[str]) -> None:  # fmt: skip
    seen: dict[str, Any] = {}

    def fake_bus(**kwargs: Any) -> can.BusABC:
        seen.update(kwargs)
        raise can.CanInitializationError("no PCAN-USB connected\nsecond line")

    monkeypatch.setattr(can, "Bus", fake_bus)
    rc = frac_main(["hil", "--interface", "pcan", "--channel", "PCAN_USBBUS1", "--bitrate", "1000000",
                    "--data-bitrate", "4000000", "--bus-kwargs", "f_clock_mhz=80", "--duration", "0.1",
                    "--out", str(tmp_path / "o"), "--quiet"])  # fmt: skip
    err = capsys.readouterr().err
    assert rc == 2
    assert seen == {"interface": "pcan", "channel": "PCAN_USBBUS1", "fd": True, "bitrate": 1000000,
                    "data_bitrate": 4000000, "f_clock_mhz": 80}  # fmt: skip
    assert "frac: error: cannot open pcan channel PCAN_USBBUS1: no PCAN-USB connected" in err
    assert "Traceback" not in err and "second line" not in err


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["--interface", "nosuch"], "invalid choice"),
        (["--no-fd"], "CAN FD"),
        (["--bus-kwargs", "serial"], "KEY=VALUE"),
        (["--interface", "slcan", "--channel", "/dev/nonexistent-tty"], "cannot open slcan"),
    ],
)
def test_bad_bus_options_are_one_line(args: list[str], message: str, tmp_path: Path,
                                      capsys: pytest.CaptureFixture[str]) -> None:  # fmt: skip
    with pytest.raises(SystemExit) as exc:
        rc = frac_main(["hil", *args, "--duration", "0.1", "--out", str(tmp_path / "o"), "--quiet"])
        raise SystemExit(rc)
    assert exc.value.code == 2
    err = capsys.readouterr().err
    assert message in err and "Traceback" not in err


def test_interface_from_python_can_configuration(monkeypatch: pytest.MonkeyPatch) -> None:
    """``--interface config``: python-can's own configuration (here its environment variables) decides."""
    monkeypatch.setenv("CAN_INTERFACE", "virtual")
    monkeypatch.setenv("CAN_CHANNEL", "frac-config-test")
    bus = open_bus("config", "", BusOptions())
    try:
        assert bus.channel_info.endswith("frac-config-test") or "frac-config-test" in str(bus.channel_info)
        other = open_bus("virtual", "frac-config-test")
        try:
            other.send(can.Message(arbitration_id=0x123, data=b"\x01", is_extended_id=False))
            got = bus.recv(timeout=1.0)
            assert got is not None and got.arbitration_id == 0x123
        finally:
            other.shutdown()
    finally:
        bus.shutdown()
