#!/usr/bin/env python3
"""State fault injection: single bit flips in the fixed-point controller context at random steps.

    .venv/bin/python tests/faults/inject_faults.py                        10 000 injections, guard off and on
    .venv/bin/python tests/faults/inject_faults.py --injections 2000 --guard on

Each injection flips ONE random bit of one ``frac_controller`` (params pointer, the four corners' states,
status and diagnostics, mode, padding) at a random control step of a 1.5 s run of the C law
(libfrac_sil.so, fuzzy mode, 1 kHz) driven by a multi-sine of deflection, rate and body velocity on
every corner, and compares the run with the unflipped one. Injections run in batches: one C call steps a
whole batch of contexts. Classes:

  harmful   |F| > 4000 N on any corner after the flip, a state outside its invariant (rho_hat not in
            [0, rho_hat_max], S not in [0, S_max]: the "NaN-like" states of a fixed-point law) for more
            than STATE_STEPS consecutive steps, or a crash (flips of the params pointer run in a forked
            child: a signal is a crash)
  detected  not harmful, and the corruption was noticed: with --guard on, frac_guard_check() (frac_guard.h,
            run before each step like a production ECU) flagged the context, which is then put in its safe
            state (re-initialised: passive, 0 N); with or without the guard, the law raised a sticky error
            flag (BAD_PARAMS, BAD_MODE, DIV_BY_ZERO, DOMAIN) the clean run did not
  benign    neither: the flip was overwritten, or its effect stayed within the limits (an output that
            differs from the clean run is counted as "deviating" inside benign)

Prints the class counts per guard setting and per field, writes build/faults/inject.json. Exit 0 when
no injection with the guard on is harmful, 1 otherwise, 2 on bad arguments.
"""

from __future__ import annotations

import argparse
import ctypes
import json
import os
import sys
import time
from collections import Counter
from pathlib import Path
from typing import Any

import numpy as np

from frac.calibration import Calibration, load_calibration
from frac.sil.abi import FracControllerStruct
from frac.sil.law import FixedFracController
from frac.sil.quantise import quantise_sensors

ROOT = Path(__file__).resolve().parents[2]
OUT = ROOT / "build" / "faults"
FORCE_LIMIT_N = 4000
STATE_STEPS = 10  # a state outside its invariant for more than this many steps (10 ms) is harmful
ERROR_FLAGS = (1 << 1) | (1 << 2) | (1 << 11) | (1 << 12)  # DIV_BY_ZERO, DOMAIN, LAW BAD_PARAMS, BAD_MODE


def drive(steps: int, period_s: float) -> np.ndarray:
    """Raw sensor integers (steps, 4, 3): a multi-sine per corner, phase-shifted between corners."""
    t = np.arange(steps) * period_s
    ph = np.arange(4)[None, :] * 0.7
    w1, w2 = 2 * np.pi * 1.3, 2 * np.pi * 9.0
    defl = 0.03 * np.sin(w1 * t[:, None] + ph) + 0.008 * np.sin(w2 * t[:, None] + 2 * ph)
    rate = 0.03 * w1 * np.cos(w1 * t[:, None] + ph) + 0.008 * w2 * np.cos(w2 * t[:, None] + 2 * ph)
    vel = 0.25 * np.sin(w1 * t[:, None] + ph + 0.4)
    return np.asarray(quantise_sensors(defl, rate, vel), dtype=np.int16)


def field_of(bit: int, struct: Any = FracControllerStruct) -> str:
    """The context field a bit offset falls in (padding: 'padding')."""
    byte = bit // 8
    for name, ctype in struct._fields_:
        off, size = getattr(struct, name).offset, ctypes.sizeof(ctype)
        if off <= byte < off + size:
            if name == "corner":
                corner_t: Any = ctype._type_
                inner = (byte - off) % ctypes.sizeof(corner_t)
                for cname, ctt in corner_t._fields_:
                    coff = getattr(corner_t, cname).offset
                    if coff <= inner < coff + ctypes.sizeof(ctt):
                        return f"corner.{cname}"
                return "padding"
            return name
    return "padding"


class Batch:
    """B controllers stepped together; flips, guard, classification."""

    def __init__(self, cal: Calibration, n: int, guard: bool, library: Path | None) -> None:
        self.ctrl = FixedFracController(cal, n_cars=n, mode="fuzzy", library=library)
        self.n, self.size, self.guard = n, ctypes.sizeof(FracControllerStruct), guard
        self.bytes = np.frombuffer(memoryview(self.ctrl._ctrls).cast("B"), dtype=np.uint8)
        self.c: Any = self.ctrl.lib.cdll
        self.params_addr = self.ctrl.params.address
        params: Any = self.ctrl.params.struct
        self.rho_max, self.s_max = int(params.rho_hat_max), int(params.s_max)
        if guard:
            self.c.frac_guard_seal.argtypes = [ctypes.c_void_p, ctypes.c_void_p]
            self.c.frac_guard_check.argtypes = [ctypes.c_void_p, ctypes.c_void_p]
            self.c.frac_guard_check.restype = ctypes.c_uint32
            self.guard_mem = (ctypes.c_uint8 * 16)()
            self.c.frac_guard_seal(ctypes.addressof(self.guard_mem), self.params_addr)

    def car(self, i: int) -> int:
        return self.ctrl.address + i * self.size

    def run(self, raw: np.ndarray, inj_step: np.ndarray, inj_bit: np.ndarray) -> dict[str, np.ndarray]:
        steps, n = raw.shape[0], self.n
        harmful_force = np.zeros(n, bool)
        state_run = np.zeros(n, np.int32)
        state_bad = np.zeros(n, bool)
        flagged = np.zeros(n, bool)
        guarded = np.zeros(n, bool)
        forces = np.zeros((steps, n, 4), np.int16)
        corners, view = self.ctrl._corners, self.ctrl._view
        by_step: dict[int, list[int]] = {}
        for i, s in enumerate(inj_step):
            by_step.setdefault(int(s), []).append(i)
        watched: list[int] = []
        for t in range(steps):
            for i in by_step.get(t, []):
                b = int(inj_bit[i])
                self.bytes[i * self.size + b // 8] ^= np.uint8(1 << (b % 8))
                watched.append(i)
            if self.guard and watched:
                still = []
                for i in watched:
                    if self.c.frac_guard_check(ctypes.addressof(self.guard_mem), self.car(i)):
                        guarded[i] = True
                        self.c.frac_sil_init_batch(self.car(i), 1, self.params_addr)  # safe state: passive, 0 N
                    else:
                        still.append(i)
                watched = still
            forces[t] = self.ctrl.step_raw(raw[t])
            after = t >= inj_step
            harmful_force |= after & (np.abs(forces[t].astype(np.int32)).max(axis=1) > FORCE_LIMIT_N)
            rho, s_int = corners["rho_hat"], corners["s_int"]
            out = ((rho < 0) | (rho > self.rho_max) | (s_int < 0) | (s_int > self.s_max)).any(axis=1) & after
            state_run = np.where(out, state_run + 1, 0)
            state_bad |= state_run > STATE_STEPS
            status = (corners["status"] | view["status"][:, None]).max(axis=1)
            flagged |= after & ((status & ERROR_FLAGS) != 0)
        return {"harmful_force": harmful_force, "state_bad": state_bad, "flagged": flagged, "guarded": guarded,
                "forces": forces}  # fmt: skip


def run_pointer_flip(cal: Calibration, raw: np.ndarray, step: int, bit: int, library: Path | None) -> str:
    """A params-pointer flip without the guard, in a forked child: 'crash', 'harmful', 'detected' or 'benign'."""
    r, w = os.pipe()
    pid = os.fork()
    if pid == 0:  # child
        os.close(r)
        verdict = "benign"
        try:
            b = Batch(cal, 1, False, library)
            res = b.run(raw, np.array([step]), np.array([bit]))
            if res["harmful_force"][0] or res["state_bad"][0]:
                verdict = "harmful"
            elif res["flagged"][0]:
                verdict = "detected"
        except Exception:  # a Python-level failure of the child is a crash of the "ECU" too
            verdict = "crash"
        os.write(w, verdict.encode())
        os._exit(0)
    os.close(w)
    data = os.read(r, 64).decode()
    os.close(r)
    _, status = os.waitpid(pid, 0)
    return "crash" if os.WIFSIGNALED(status) or not data else data


def campaign(n_inj: int, batch: int, steps: int, seed: int, guard: bool, library: Path | None) -> dict[str, Any]:
    cal = load_calibration()
    raw = drive(steps, cal.timing.control_period_s)
    size_bits = ctypes.sizeof(FracControllerStruct) * 8
    ptr_off = FracControllerStruct.params.offset  # type: ignore[attr-defined]
    ptr_bits = range(ptr_off * 8, (ptr_off + ctypes.sizeof(ctypes.c_void_p)) * 8)
    rng = np.random.default_rng(seed)
    clean = Batch(cal, 1, False, library).run(raw, np.array([steps]), np.array([0]))["forces"][:, 0]
    classes: Counter[str] = Counter()
    per_field: dict[str, Counter[str]] = {}
    deviating: int = 0
    done = 0
    t0 = time.monotonic()
    while done < n_inj:
        n = min(batch, n_inj - done)
        inj_step = rng.integers(50, steps - 300, size=n)
        inj_bit = rng.integers(0, size_bits, size=n)
        fields = [field_of(int(b)) for b in inj_bit]
        pointer = np.array([int(b) in ptr_bits for b in inj_bit])
        verdicts = np.empty(n, dtype=object)
        if not guard and pointer.any():
            for k in np.flatnonzero(pointer):
                verdicts[k] = run_pointer_flip(cal, raw, int(inj_step[k]), int(inj_bit[k]), library)
            inj_step = np.where(pointer, steps, inj_step)  # the batch runs those contexts clean
        res = Batch(cal, n, guard, library).run(raw, inj_step, inj_bit)
        dev = (res["forces"] != clean[:, None, :]).any(axis=(0, 2))
        for i in range(n):
            if verdicts[i] is None:
                if res["harmful_force"][i] or res["state_bad"][i]:
                    verdicts[i] = "harmful"
                elif res["guarded"][i] or res["flagged"][i]:
                    verdicts[i] = "detected"
                else:
                    verdicts[i] = "benign"
                    deviating += int(dev[i])
            v = "harmful" if verdicts[i] == "crash" else verdicts[i]
            classes[v] += 1
            if verdicts[i] == "crash":
                classes["crash (in harmful)"] += 1
            per_field.setdefault(fields[i], Counter())[v] += 1
        done += n
        print(f"  guard {'on ' if guard else 'off'}: {done}/{n_inj} injections, {time.monotonic() - t0:.0f} s",
              file=sys.stderr, flush=True)  # fmt: skip
    return {"guard": guard, "injections": n_inj, "classes": dict(classes), "benign_but_deviating": deviating,
            "per_field": {k: dict(v) for k, v in sorted(per_field.items())},
            "seconds": round(time.monotonic() - t0, 1)}  # fmt: skip


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--injections", type=int, default=10_000, help="per guard setting (default: %(default)s)")
    ap.add_argument("--batch", type=int, default=2000, help="contexts stepped together (default: %(default)s)")
    ap.add_argument("--steps", type=int, default=1500, help="control steps per run (default: %(default)s)")
    ap.add_argument("--seed", type=int, default=11, help="random seed (default: %(default)s)")
    ap.add_argument("--guard", choices=["off", "on", "both"], default="both", help="frac_guard_check before each step")
    ap.add_argument("--library", type=Path, help="libfrac_sil.so (default: $FRAC_SIL_LIBRARY, else build/sil)")
    ap.add_argument("--out", type=Path, default=OUT / "inject.json", help="JSON results (default: %(default)s)")
    args = ap.parse_args(argv)
    if args.injections < 1 or args.batch < 1 or args.steps < 400:
        ap.error("--injections and --batch must be positive, --steps at least 400")
    results = []
    for g in ([False, True] if args.guard == "both" else [args.guard == "on"]):
        results.append(campaign(args.injections, args.batch, args.steps, args.seed, g, args.library))
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.write_text(json.dumps(results, indent=1) + "\n", encoding="utf-8")
    for r in results:
        c: Any = r["classes"]
        print(f"guard {'on ' if r['guard'] else 'off'}: {r['injections']} injections: "
              f"detected {c.get('detected', 0)}, benign {c.get('benign', 0)} "
              f"({r['benign_but_deviating']} with a deviating output), harmful {c.get('harmful', 0)} "
              f"(crashes {c.get('crash (in harmful)', 0)}) in {r['seconds']} s")  # fmt: skip
    print(f"per field and class: {args.out}")
    harmful_with_guard = sum(int(dict(r["classes"]).get("harmful", 0)) for r in results if r["guard"])  # type: ignore[call-overload]
    return 1 if harmful_with_guard else 0


if __name__ == "__main__":
    raise SystemExit(main())
