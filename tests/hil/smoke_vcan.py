#!/usr/bin/env python3
"""vcan smoke test: python-can socketcan round trips against an echo peer.

Run it with vcan0 up, e.g. through the HIL runner:

    tests/hil/run-vcan.sh -- python tests/hil/smoke_vcan.py --peer python
    tests/hil/run-vcan.sh --fd -- python tests/hil/smoke_vcan.py --fd --peer c

The client sends one request frame at a time, waits for the peer's echo and
checks that it came back intact (id, id kind, length, data, FD and BRS flags).
It does this for --seconds, then sends a burst of --burst frames back to back
and checks that every echo arrives, in order. It prints the round-trip rate and
latencies and exits 0 only if no frame was lost or corrupted.

Peers (see the protocol in echo_vcan.c):
  python  another process running this file with --serve (python-can)
  c       tests/hil/echo_vcan.c, a raw-socket echo (built with cc unless
          --echo-bin names a binary)
  none    only open the bus, send one frame and exit (no round trips)
"""

from __future__ import annotations

import argparse
import json
import os
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import can

STD_REPLY_BIT = 0x400
EXT_REPLY_BIT = 0x10000000
STOP_ID = 0x3FF
FD_LENGTHS = (0, 1, 2, 3, 4, 5, 6, 7, 8, 12, 16, 20, 24, 32, 48, 64)
HERE = Path(__file__).resolve().parent


def open_bus(channel: str, fd: bool) -> can.BusABC:
    return can.Bus(interface="socketcan", channel=channel, fd=fd)


def request(seq: int, fd: bool) -> can.Message:
    """Deterministic, varied request frame number `seq`."""
    ext = seq % 3 == 2
    # extended: reply bit (28) clear; standard: 0x000..0x3FE, reply bit clear, never STOP_ID
    arb = (seq * 0x9E3779B1) & 0x0FFFFFFF if ext else (seq * 37) % 0x3FF
    length = FD_LENGTHS[seq % len(FD_LENGTHS)] if fd else seq % 9
    data = bytes(((seq >> (8 * (i % 4))) + 31 * i) & 0xFF for i in range(length))
    return can.Message(
        arbitration_id=arb,
        is_extended_id=ext,
        data=data,
        is_fd=fd,
        bitrate_switch=fd and seq % 2 == 0,
    )


def reply_id(msg: can.Message) -> int:
    return msg.arbitration_id | (EXT_REPLY_BIT if msg.is_extended_id else STD_REPLY_BIT)


def is_reply(msg: can.Message) -> bool:
    bit = EXT_REPLY_BIT if msg.is_extended_id else STD_REPLY_BIT
    return bool(msg.arbitration_id & bit)


def intact(req: can.Message, rep: can.Message) -> str | None:
    """None if rep is the exact echo of req, else what differs."""
    problems = []
    if rep.arbitration_id != reply_id(req):
        problems.append(f"id {rep.arbitration_id:#x} != {reply_id(req):#x}")
    if rep.is_extended_id != req.is_extended_id:
        problems.append("id kind")
    if bytes(rep.data) != bytes(req.data):
        problems.append(f"data {bytes(rep.data).hex()} != {bytes(req.data).hex()}")
    if bool(rep.is_fd) != bool(req.is_fd):
        problems.append(f"is_fd {rep.is_fd} != {req.is_fd}")
    if bool(rep.bitrate_switch) != bool(req.bitrate_switch):
        problems.append(f"brs {rep.bitrate_switch} != {req.bitrate_switch}")
    if rep.is_remote_frame or rep.is_error_frame:
        problems.append("remote/error frame")
    return "; ".join(problems) or None


def serve(args: argparse.Namespace) -> int:
    """python-can echo peer (same protocol as echo_vcan.c)."""
    bus = open_bus(args.channel, args.fd)
    print(f"READY fd={int(args.fd)}", flush=True)
    deadline = time.monotonic() + args.max_seconds
    n_rx = n_tx = 0
    rc = 2
    try:
        while time.monotonic() < deadline:
            msg = bus.recv(timeout=0.5)
            if msg is None or msg.is_error_frame or msg.is_remote_frame:
                continue
            n_rx += 1
            if not msg.is_extended_id and msg.arbitration_id == STOP_ID and bytes(msg.data) == b"STOP":
                rc = 0
                break
            if is_reply(msg):
                continue
            bus.send(
                can.Message(
                    arbitration_id=reply_id(msg),
                    is_extended_id=msg.is_extended_id,
                    data=msg.data,
                    is_fd=msg.is_fd,
                    bitrate_switch=msg.bitrate_switch,
                )
            )
            n_tx += 1
    finally:
        bus.shutdown()
    print(f"smoke_vcan --serve: rx={n_rx} tx={n_tx}", file=sys.stderr)
    return rc


def build_echo(out_dir: Path) -> Path:
    cc = os.environ.get("CC") or shutil.which("cc") or shutil.which("gcc") or shutil.which("clang")
    if not cc:
        raise SystemExit("smoke_vcan: no C compiler for echo_vcan.c (pass --echo-bin)")
    out = out_dir / "echo_vcan"
    subprocess.run([cc, "-O2", "-Wall", "-Wextra", "-o", str(out), str(HERE / "echo_vcan.c")], check=True)
    return out


def start_peer(args: argparse.Namespace, tmp: Path) -> subprocess.Popen | None:
    if args.peer == "none":
        return None
    max_s = str(args.seconds + 120)
    if args.peer == "python":
        cmd = [
            sys.executable,
            str(Path(__file__).resolve()),
            "--serve",
            "--channel",
            args.channel,
            "--max-seconds",
            max_s,
        ]
        if args.fd:
            cmd.append("--fd")
    else:
        exe = Path(args.echo_bin) if args.echo_bin else build_echo(tmp)
        cmd = [str(exe), args.channel, max_s]
    t0 = time.monotonic()
    peer = subprocess.Popen(cmd, stdout=subprocess.PIPE, text=True)
    line = peer.stdout.readline() if peer.stdout else ""
    if not line.startswith("READY"):
        peer.kill()
        peer.wait()
        raise SystemExit(f"smoke_vcan: peer {cmd[0]} did not start (said {line!r})")
    print(f"smoke_vcan: peer '{args.peer}' ready in {time.monotonic() - t0:.2f}s ({line.strip()})")
    return peer


def stop_peer(bus: can.BusABC, peer: subprocess.Popen | None) -> int | None:
    if peer is None:
        return None
    bus.send(can.Message(arbitration_id=STOP_ID, is_extended_id=False, data=b"STOP"))
    try:
        return peer.wait(timeout=20)
    except subprocess.TimeoutExpired:
        peer.kill()
        peer.wait()
        return None


def await_reply(bus: can.BusABC, want: int, ext: bool, timeout: float, stats: dict) -> can.Message | None:
    end = time.monotonic() + timeout
    while True:
        left = end - time.monotonic()
        if left <= 0:
            return None
        msg = bus.recv(timeout=left)
        if msg is None:
            return None
        if msg.arbitration_id == want and msg.is_extended_id == ext:
            return msg
        stats["stray"] += 1


def client(args: argparse.Namespace) -> int:
    stats = {"stray": 0, "lost": 0, "bad": 0}
    with tempfile.TemporaryDirectory(prefix="smoke_vcan.") as tmpd:
        tmp = Path(tmpd)
        t_open = time.monotonic()
        bus = open_bus(args.channel, args.fd)
        t_open = time.monotonic() - t_open
        peer = None
        try:
            peer = start_peer(args, tmp)
            if peer is None:
                bus.send(request(1, args.fd))
                print(f"smoke_vcan: opened {args.channel} (fd={int(args.fd)}) and sent one frame: OK")
                return 0

            # 1. ping-pong for args.seconds
            lat: list[float] = []
            seq = 0
            t_start = time.monotonic()
            while time.monotonic() - t_start < args.seconds:
                seq += 1
                req = request(seq, args.fd)
                t0 = time.perf_counter()
                bus.send(req)
                rep = await_reply(bus, reply_id(req), req.is_extended_id, args.reply_timeout, stats)
                if rep is None:
                    stats["lost"] += 1
                    print(f"smoke_vcan: LOST reply to #{seq} ({req})", file=sys.stderr)
                    continue
                lat.append(time.perf_counter() - t0)
                why = intact(req, rep)
                if why:
                    stats["bad"] += 1
                    print(f"smoke_vcan: BAD reply to #{seq}: {why}", file=sys.stderr)
            elapsed = time.monotonic() - t_start

            # 2. burst: args.burst requests back to back, then collect the echoes in order
            burst = [request(100000 + i, args.fd) for i in range(args.burst)]
            t_b = time.perf_counter()
            for req in burst:
                bus.send(req)
            got = 0
            for req in burst:
                rep = await_reply(bus, reply_id(req), req.is_extended_id, args.reply_timeout, stats)
                if rep is None:
                    stats["lost"] += 1
                    print(f"smoke_vcan: LOST burst reply ({req})", file=sys.stderr)
                    break
                got += 1
                why = intact(req, rep)
                if why:
                    stats["bad"] += 1
                    print(f"smoke_vcan: BAD burst reply: {why}", file=sys.stderr)
            t_b = time.perf_counter() - t_b
        finally:
            peer_rc = stop_peer(bus, peer)
            bus.shutdown()

    n = len(lat)
    lat.sort()
    rate = n / elapsed if elapsed > 0 else 0.0
    res = {
        "peer": args.peer,
        "fd": args.fd,
        "channel": args.channel,
        "round_trips": n,
        "seconds": round(elapsed, 3),
        "rt_per_s": round(rate, 1),
        "lat_ms_p50": round(1e3 * lat[n // 2], 3) if n else None,
        "lat_ms_p99": round(1e3 * lat[min(n - 1, int(n * 0.99))], 3) if n else None,
        "lat_ms_max": round(1e3 * lat[-1], 3) if n else None,
        "burst": args.burst,
        "burst_ok": got,
        "burst_frames_per_s": round(got / t_b, 1) if t_b > 0 and got else None,
        "bus_open_s": round(t_open, 3),
        "peer_rc": peer_rc,
        **stats,
    }
    print(
        f"smoke_vcan: peer={args.peer} fd={int(args.fd)}: {n} round trips in {elapsed:.2f}s "
        f"= {rate:.1f} rt/s; latency p50 {res['lat_ms_p50']} ms, p99 {res['lat_ms_p99']} ms, "
        f"max {res['lat_ms_max']} ms; burst {got}/{args.burst} "
        f"({res['burst_frames_per_s']} frames/s); lost={stats['lost']} bad={stats['bad']} "
        f"stray={stats['stray']} peer_rc={peer_rc}"
    )
    if args.json:
        with open(args.json, "a", encoding="utf-8") as fh:
            fh.write(json.dumps(res) + "\n")
    ok = stats["lost"] == 0 and stats["bad"] == 0 and n >= args.min_round_trips and got == args.burst and peer_rc == 0
    print("smoke_vcan: " + ("PASS" if ok else "FAIL"))
    return 0 if ok else 1


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--channel", default=os.environ.get("FRAC_VCAN_CHANNEL", "vcan0"))
    ap.add_argument("--fd", action="store_true", help="CAN FD frames (needs vcan mtu 72)")
    ap.add_argument("--peer", choices=("python", "c", "none"), default="python")
    ap.add_argument("--echo-bin", help="prebuilt echo_vcan binary (peer c)")
    ap.add_argument("--seconds", type=float, default=3.0, help="ping-pong duration")
    ap.add_argument("--burst", type=int, default=50, help="back-to-back frames after ping-pong")
    ap.add_argument("--reply-timeout", type=float, default=2.0)
    ap.add_argument("--min-round-trips", type=int, default=20)
    ap.add_argument("--json", help="append a JSON line with the results to this file")
    ap.add_argument("--serve", action="store_true", help="run as the python echo peer")
    ap.add_argument("--max-seconds", type=float, default=60.0, help="peer lifetime cap (--serve)")
    args = ap.parse_args(argv)
    return serve(args) if args.serve else client(args)


if __name__ == "__main__":
    sys.exit(main())
