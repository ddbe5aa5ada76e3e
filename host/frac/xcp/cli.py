"""``frac xcp``: measure and calibrate the running ECU over XCP on CAN FD (pyxcp).

Sub-commands: ``list`` (what the A2L offers, no bus), ``info``, ``read NAME``, ``write NAME
VALUES``, ``revert``, ``checksum NAME`` and ``measure SIGNAL...``. The ECU is reached through
any python-can interface (``--interface socketcan --channel vcan0``: an ECU board with the slave;
vendor adapters by their python-can names; frac-ecu on SocketCAN has no slave yet, docs/xcp.md 11.7)
or, with ``--in-process``, an in-process ECU on the virtual
bus (no car attached: for trying the commands; a run with a moving car is ``frac hil --xcp-log``).
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path
from typing import Any

from frac.xcp import layout

DESCRIPTION = __doc__.split("\n\n", 1)[1].replace("\n", " ").replace("``", "'")
EPILOG = """examples:
  frac xcp list
  frac xcp --interface socketcan --channel vcan0 --key-file cal.key read constant_kd
  frac xcp --in-process write k0 16000,16000,20000,20000
  frac xcp --interface socketcan --channel vcan0 measure sigma_FL kd_FL force_cmd_FL --duration 5 --out run.mf4
  frac hil --road iso8608 --duration 10 --xcp-log results/xcp.mf4     # DAQ during a HIL run

the calibration key: --key-file FILE (32 hex digits) or the environment variable FRAC_XCP_KEY;
--in-process without a key uses an all-zero development key. docs/xcp.md section 11."""


def add_parser(subparsers: Any) -> argparse.ArgumentParser:
    p = subparsers.add_parser("xcp", help="measure and calibrate the ECU over XCP on CAN FD (pyxcp, A2L names)",
                              description=DESCRIPTION, epilog=EPILOG,
                              formatter_class=argparse.RawDescriptionHelpFormatter)  # fmt: skip
    p.add_argument("--interface", default="socketcan", help="python-can interface of the adapter (default socketcan)")
    p.add_argument("--channel", default="vcan0", help="CAN FD channel (default vcan0)")
    p.add_argument(
        "--in-process",
        action="store_true",
        help="an in-process ECU on python-can's virtual bus instead of --interface/--channel",
    )
    p.add_argument("--key-file", type=Path, metavar="FILE", help="calibration key file (32 hex digits)")
    p.add_argument("--timeout", type=float, default=1.0, metavar="S", help="XCP response timeout, s")
    sub = p.add_subparsers(dest="xcp_command", metavar="ACTION")
    sub.add_parser("list", help="characteristics and measurements of the A2L (no bus)")
    sub.add_parser("info", help="connect, unlock, show the ECU's identification and session status")
    r = sub.add_parser("read", help="read a characteristic (physical units)")
    r.add_argument("name")
    w = sub.add_parser("write", help="write a characteristic; the ECU range-checks it before it takes effect")
    w.add_argument("name")
    w.add_argument("values", help="value, or comma-separated values (4 per corner, 257 for a FAM curve)")
    w.add_argument("--store", action="store_true", help="then persist the working page (STORE_CAL_REQ)")
    sub.add_parser("revert", help="copy the reference page (flash) to the working page")
    c = sub.add_parser("checksum", help="BUILD_CHECKSUM of a characteristic, compared with the uploaded bytes")
    c.add_argument("name")
    m = sub.add_parser("measure", help="DAQ on the control-step event to a file (.mf4 or .csv) and/or a live table")
    m.add_argument("signals", nargs="+", help="measurement names, e.g. sigma_FL kd_FL cycle_counter")
    m.add_argument("--duration", type=float, default=5.0, metavar="S", help="how long to record, s")
    m.add_argument("--prescaler", type=int, default=1, help="sample every N-th control step")
    m.add_argument("--out", type=Path, metavar="FILE", help="recording file (.mf4 via asammdf, or .csv)")
    m.add_argument("--live", action="store_true", help="print a live table of the latest values")
    p.set_defaults(func=run)
    return p


def _values(text: str) -> list[float]:
    from frac.xcp.client import XcpError

    try:
        return [float(v) for v in text.split(",")]
    except ValueError:
        raise XcpError(f"values must be numbers separated by commas, got {text!r}") from None


def _list() -> int:
    print("characteristics (calibration page; RO = read-only):")
    for c in layout.CHARACTERISTICS:
        lo, hi = c.raw_min / 2**c.frac_bits, c.raw_max / 2**c.frac_bits
        flag = "RW" if c.writable else "RO"
        print(f"  {c.name:<16} {flag} 0x{c.address:05X} x{c.count:<3} [{lo:g}, {hi:g}] {c.unit:<6} {c.description}")
    print("measurements (DAQ event control_step, 1 ms):")
    for s in layout.signals():
        print(f"  {s.name:<20} 0x{s.address:05X} {s.datatype:<6} {s.unit:<5} {s.description}")
    return 0


def run(args: argparse.Namespace) -> int:
    from frac.xcp.client import XcpError, XcpSession, XcpTarget, load_key, signal_by_name

    if args.xcp_command in (None, "list"):
        return _list()
    if args.in_process and args.key_file is None:
        import os

        key = load_key(None) if os.environ.get("FRAC_XCP_KEY") else bytes(16)
    else:
        key = load_key(args.key_file)
    if args.xcp_command == "measure":
        signals = [signal_by_name(s) for s in args.signals]
        if args.out is not None:
            from frac.xcp.record import check_path

            check_path(args.out)
            if args.out.exists():
                raise XcpError(f"{args.out} exists: choose a new file (a recording is never overwritten)")
        if not args.duration > 0 or args.prescaler < 1 or args.prescaler > 255:
            raise XcpError("--duration must be > 0 and --prescaler in 1..255")
    ecu = _start_in_process(key) if args.in_process else None
    try:
        target = XcpTarget(interface=args.interface, channel=args.channel, timeout_s=args.timeout, key=key,
                           bus=ecu[1] if ecu else None)  # fmt: skip
        with XcpSession(target) as xcp:
            return _action(args, xcp, signals if args.xcp_command == "measure" else [])
    finally:
        if ecu is not None:
            ecu[0].stop_thread()
            ecu[1].shutdown()
            ecu[2].shutdown()


def _start_in_process(key: bytes) -> tuple[Any, Any, Any]:
    import can

    from frac.hil.inprocess_ecu import InProcessEcuNode, wall_clock_us
    from frac.sil.ecu import InProcessEcu
    from frac.sil.xcp import InProcessXcp

    ecu = InProcessEcu()
    channel = f"frac-xcp-{id(ecu)}"
    ecu_bus = can.Bus(interface="virtual", channel=channel, fd=True)
    node = InProcessEcuNode(ecu_bus, ecu, wall_clock_us(), xcp=InProcessXcp(ecu, key))
    node.start_thread(poll_s=0.002)
    return node, can.Bus(interface="virtual", channel=channel, fd=True), ecu_bus


def _action(args: argparse.Namespace, xcp: Any, signals: list[layout.Signal]) -> int:
    from frac.xcp.client import XcpError, decode

    cmd = args.xcp_command
    if cmd == "info":
        m = xcp.master
        st = m.getStatus()
        print(f"identification: {m.identifier(0)!s}, A2L: {m.identifier(1)!s}")
        print(f"MAX_CTO {m.slaveProperties.maxCto}, MAX_DTO {m.slaveProperties.maxDto}, "
              f"resources locked: calpag={st.resourceProtectionStatus.calpag} daq={st.resourceProtectionStatus.daq}, "
              f"ECU page {m.getCalPage(0x01, 0)}")  # fmt: skip
        return 0
    if cmd == "read":
        values = xcp.read(args.name)
        c = layout.characteristic(args.name)
        shown = values if len(values) <= 8 else [*values[:4], "...", *values[-2:]]
        print(f"{c.name} = {', '.join(v if isinstance(v, str) else f'{v:.9g}' for v in shown)} {c.unit}".rstrip())
        return 0
    if cmd == "write":
        xcp.write(args.name, _values(args.values))
        back = xcp.read(args.name)
        unit = layout.characteristic(args.name).unit
        print(f"{args.name} = {', '.join(f'{v:.9g}' for v in back[:8])}{' ...' if len(back) > 8 else ''} "
              f"{unit}".rstrip())  # fmt: skip
        if args.store:
            xcp.store()
            print("working page stored (STORE_CAL_REQ done)")
        return 0
    if cmd == "revert":
        xcp.revert()
        print("working page = reference page")
        return 0
    if cmd == "checksum":
        from pyxcp.checksum import check

        c = layout.characteristic(args.name)
        data = xcp.upload(c.address, c.size * c.count)
        crc = xcp.checksum(c.address, c.size * c.count)
        ok = check(data, "XCP_CRC_16_CITT") == crc
        print(f"{c.name}: XCP_CRC_16_CITT 0x{crc:04X} ({'matches' if ok else 'DIFFERS FROM'} the uploaded bytes)")
        if not ok:
            raise XcpError(f"{c.name}: checksum mismatch")
        _ = decode
        return 0
    # measure
    stop = xcp.start_daq(signals, prescaler=args.prescaler)
    t_end = time.monotonic() + args.duration
    try:
        while time.monotonic() < t_end:
            time.sleep(0.2)
            if args.live:
                print(f"\r{time.monotonic() - t_end + args.duration:6.1f} s", end="", file=sys.stderr)
    finally:
        rec = stop()
    if args.live and len(rec.timestamps_us):
        print(file=sys.stderr)
        for s, v in zip(rec.signals, rec.values[-1], strict=True):
            print(f"  {s.name:<20} {v:14.6g} {s.unit}")
    print(f"{len(rec.timestamps_us)} samples of {len(signals)} signals"
          + ("" if len(rec.timestamps_us) else " (no control step ran: no sensor frames?)"))  # fmt: skip
    if args.out is not None:
        from frac.xcp.record import write_recording

        print(f"wrote {write_recording(rec, args.out)}")
    return 0
