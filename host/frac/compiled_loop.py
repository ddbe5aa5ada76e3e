"""The compiled closed loop: plant + road + controller advanced many control periods per call.

:func:`frac.simulate.simulate` runs here whenever the controller has a compiled step (passive,
``frac``/``frac-dense``/``frac-const-gains`` and the fixed-point C law ``frac-fixed``): one numba
call advances a chunk of periods (a twentieth of the run, so progress still reports), recording
into preallocated arrays. Per period it does exactly what the Python loop of ``simulate`` does,
with the same kernels, in the same order (docs/simulation.md, "Compiled loop"):

1. ``corner_measurements_into`` (the plant's sensors);
2. the law's own step function: ``frac_law_step`` of :mod:`frac.controllers.frac_law` with the
   controller's own state arrays, or ``frac_sil_step_batch`` of the C library (after the DBC
   quantisation of :mod:`frac.sil.quantise`, redone here in compiled form) followed by the ECU's output
   stage ``frac_sil_output_step_batch`` (slew limit, ramps), as ``FixedFracController.step``;
3. ``record_outputs_work`` and the copies into the recording;
4. ``advance_work`` (RK4 with the force held).

Nothing is re-implemented: the loop only calls the kernels the Python path calls, so the results
are bit-identical (tests/python/test_compiled_loop.py compares every signal with ``==``).

The float law's state arrays are found from the parameter names of ``frac_law_step`` (between
``v`` and ``force``) on the controller, so a law that gains a state keeps running here; a state
this module cannot find sends the run back to the Python loop (:func:`compiled_step_of` says why).
"""

from __future__ import annotations

import inspect
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from numba import njit

from frac.controllers.base import Controller, ControllerError, PassiveController
from frac.controllers.frac_law import FracController, frac_law_step
from frac.plant import (
    FullCarPlant,
    PlantArrays,
    PlantError,
    PlantOutputs,
    advance_work,
    corner_measurements_into,
    record_outputs_work,
    rk4_work,
)

#: body (N,) PlantOutputs fields in block order (index = row of the body block)
BODY_FIELDS = ("bounce_acceleration_m_per_s2", "pitch_acceleration_rad_per_s2", "roll_acceleration_rad_per_s2")
#: per-corner (N, 4) PlantOutputs fields in block order (index = row of the corner block)
CORNER_FIELDS = tuple(f for f in PlantOutputs._fields if f not in BODY_FIELDS)

#: loop exit codes
OK, BAD_COMMAND, BAD_ROAD, BAD_SENSOR = 0, 1, 2, 3

#: state attributes of FracController whose name differs from the kernel's parameter name
_STATE_ALIASES = {"sigma_int": "sigma_integral"}


class Recording:
    """Signal-major preallocated arrays: ``[signal, step, car(, corner)]``; each signal's slice is contiguous."""

    def __init__(self, state_cols: list[int], body_rows: list[int], corner_rows: list[int], n_steps: int, n: int):
        self.state_cols = np.array(state_cols, dtype=np.int64)
        self.body_rows = np.array(body_rows, dtype=np.int64)
        self.corner_rows = np.array(corner_rows, dtype=np.int64)
        self.state = np.zeros((len(state_cols), n_steps, n))
        self.body = np.zeros((len(body_rows), n_steps, n))
        self.corner = np.zeros((len(corner_rows), n_steps, n, 4))


@dataclass
class CompiledStep:
    """How the loop steps one controller: ``kind`` and the arrays the kernel works on."""

    kind: str  # "passive", "frac" or "fixed"
    controller: Controller
    states: tuple[np.ndarray, ...] = ()
    step_fn: object = None  # ctypes function of frac_sil_step_batch (fixed)


def _frac_states(ctrl: FracController) -> tuple[np.ndarray, ...] | str:
    names = list(inspect.signature(frac_law_step).parameters)
    try:
        inner = names[names.index("v") + 1 : names.index("force")]
    except ValueError:
        return "frac_law_step has no (..., v, <states>, force, diag) parameters"
    states = []
    for name in inner:
        arr = getattr(ctrl, name, None)
        if arr is None:
            arr = getattr(ctrl, _STATE_ALIASES.get(name, name), None)
        if not isinstance(arr, np.ndarray):
            return f"FracController has no state array for frac_law_step's {name!r}"
        states.append(arr)
    return tuple(states)


def compiled_step_of(ctrl: Controller) -> CompiledStep | str:
    """The compiled step of ``ctrl``, or a one-line reason why it has none (then the Python loop runs)."""
    if type(ctrl) is PassiveController:
        return CompiledStep("passive", ctrl)
    if type(ctrl) is FracController:
        states = _frac_states(ctrl)
        return states if isinstance(states, str) else CompiledStep("frac", ctrl, states)
    from frac.sil.law import FixedFracController  # the C library; only when asked for

    if type(ctrl) is FixedFracController:
        return CompiledStep("fixed", ctrl, step_fn=ctrl.lib.cdll.frac_sil_step_batch)
    return f"{type(ctrl).__name__} has no compiled step"


# ---------------------------------------------------------------------------
# Kernels


@njit(cache=True, error_model="numpy", inline="always")
def _road_into(z_roads: np.ndarray, road_of: np.ndarray, first: int, zbuf: np.ndarray) -> None:
    """zbuf[j, n, i] = road heights of car n's road at half-step ``first + j`` (what ``plant.step`` gets)."""
    for j in range(zbuf.shape[0]):
        for n in range(zbuf.shape[1]):
            for i in range(4):
                zbuf[j, n, i] = z_roads[first + j, road_of[n], i]


@njit(cache=True, error_model="numpy", inline="always")
def _record(k: int, state: np.ndarray, zbuf: np.ndarray, u: np.ndarray, params: PlantArrays, out: PlantOutputs,
            body_block: np.ndarray, corner_block: np.ndarray, work: np.ndarray, state_cols: np.ndarray,
            rec_state: np.ndarray, body_rows: np.ndarray, rec_body: np.ndarray, corner_rows: np.ndarray,
            rec_corner: np.ndarray) -> None:  # fmt: skip
    """Sample ``k`` of the recording: the Recorder's ``record_outputs`` followed by copies."""
    if rec_body.shape[0] + rec_corner.shape[0] > 0:
        record_outputs_work(state, zbuf[0], u, params, out, work)
    n_cars = state.shape[0]
    for r in range(state_cols.shape[0]):
        col = state_cols[r]
        for n in range(n_cars):
            rec_state[r, k, n] = state[n, col]
    for r in range(body_rows.shape[0]):
        row = body_rows[r]
        for n in range(n_cars):
            rec_body[r, k, n] = body_block[row, n]
    for r in range(corner_rows.shape[0]):
        row = corner_rows[r]
        for n in range(n_cars):
            for i in range(4):
                rec_corner[r, k, n, i] = corner_block[row, n, i]


@njit(cache=True, error_model="numpy", inline="always")
def _sense(state: np.ndarray, params: PlantArrays, meas: np.ndarray) -> None:
    corner_measurements_into(state, params, meas[0], meas[1], meas[2])


@njit(cache=True, error_model="numpy")
def _loop_passive(k0: int, k1: int, state: np.ndarray, z_roads: np.ndarray, road_of: np.ndarray, stride: int,
                  h: float, substeps: int, params: PlantArrays, out: PlantOutputs, body_block: np.ndarray,
                  corner_block: np.ndarray, state_cols: np.ndarray, rec_state: np.ndarray, body_rows: np.ndarray,
                  rec_body: np.ndarray, corner_rows: np.ndarray,
                  rec_corner: np.ndarray) -> tuple[int, int]:  # fmt: skip
    """Periods ``k0 .. k1-1`` with zero force. Returns (code, period of the failure or k1)."""
    n = state.shape[0]
    work = rk4_work()
    zbuf = np.empty((stride + 1, n, 4))
    u = np.zeros((n, 4))
    for k in range(k0, k1):
        _road_into(z_roads, road_of, k * stride, zbuf)
        _record(k, state, zbuf, u, params, out, body_block, corner_block, work, state_cols, rec_state, body_rows,
                rec_body, corner_rows, rec_corner)  # fmt: skip
        code = advance_work(state, zbuf, u, h, substeps, params, work)
        if code != OK:
            return code, k
    return OK, k1


@njit(cache=True, error_model="numpy")
def _loop_frac(k0: int, k1: int, state: np.ndarray, z_roads: np.ndarray, road_of: np.ndarray, stride: int,
               h: float, substeps: int, params: PlantArrays, out: PlantOutputs, body_block: np.ndarray,
               corner_block: np.ndarray, state_cols: np.ndarray, rec_state: np.ndarray, body_rows: np.ndarray,
               rec_body: np.ndarray, corner_rows: np.ndarray, rec_corner: np.ndarray, law: object, mode: int,
               states: tuple, force: np.ndarray, diag: np.ndarray, rho_hat: np.ndarray,
               rec_diag: np.ndarray) -> tuple[int, int]:  # fmt: skip
    """Periods ``k0 .. k1-1`` under the float law (``frac_law_step`` on the controller's own arrays)."""
    n = state.shape[0]
    work = rk4_work()
    zbuf = np.empty((stride + 1, n, 4))
    meas = np.empty((3, n, 4))
    u = np.empty((n, 4))
    n_diag = diag.shape[2]
    for k in range(k0, k1):
        _sense(state, params, meas)
        frac_law_step(law, mode, meas[0], meas[1], meas[2], *states, force, diag)  # type: ignore[call-arg,arg-type]
        u[:] = force
        _road_into(z_roads, road_of, k * stride, zbuf)
        _record(k, state, zbuf, u, params, out, body_block, corner_block, work, state_cols, rec_state, body_rows,
                rec_body, corner_rows, rec_corner)  # fmt: skip
        if rec_diag.shape[0] > 0:
            for c in range(n):
                for i in range(4):
                    for j in range(n_diag):
                        rec_diag[j, k, c, i] = diag[c, i, j]
                    rec_diag[n_diag, k, c, i] = rho_hat[c, i]
        code = advance_work(state, zbuf, u, h, substeps, params, work)
        if code != OK:
            return code, k
    return OK, k1


@njit(cache=True, error_model="numpy")
def _quantise_into(meas: np.ndarray, lsb: np.ndarray, raw: np.ndarray) -> bool:
    """:func:`frac.sil.quantise.quantise_sensors` compiled: rint(value / lsb), saturated; False if non-finite."""
    for j in range(3):
        for c in range(meas.shape[1]):
            for i in range(4):
                scaled = np.rint(meas[j, c, i] / lsb[j])
                if not np.isfinite(scaled):
                    return False
                raw[c, i, j] = np.int16(min(max(scaled, -32768.0), 32767.0))
    return True


@njit(cache=True, error_model="numpy")
def _loop_fixed(k0: int, k1: int, state: np.ndarray, z_roads: np.ndarray, road_of: np.ndarray, stride: int,
                h: float, substeps: int, params: PlantArrays, out: PlantOutputs, body_block: np.ndarray,
                corner_block: np.ndarray, state_cols: np.ndarray, rec_state: np.ndarray, body_rows: np.ndarray,
                rec_body: np.ndarray, corner_rows: np.ndarray, rec_corner: np.ndarray, step_fn: object,
                ctrl_bytes: np.ndarray, lsb: np.ndarray, raw: np.ndarray, force_raw: np.ndarray,
                rec_bytes: np.ndarray, output_fn: object, output_bytes: np.ndarray,
                command: np.ndarray) -> tuple[int, int]:  # fmt: skip
    """Periods ``k0 .. k1-1`` under the C law: quantise, ``frac_sil_step_batch`` (one C call), the ECU's output
    stage (``frac_sil_output_step_batch``: slew limit and ramps, as ``FixedFracController.step``), record the
    structs."""
    n = state.shape[0]
    work = rk4_work()
    zbuf = np.empty((stride + 1, n, 4))
    meas = np.empty((3, n, 4))
    u = np.empty((n, 4))
    for k in range(k0, k1):
        _sense(state, params, meas)
        if not _quantise_into(meas, lsb, raw):
            return BAD_SENSOR, k
        step_fn(ctrl_bytes.ctypes, n, raw.ctypes, force_raw.ctypes)  # type: ignore[operator]
        output_fn(output_bytes.ctypes, n * 4, force_raw.ctypes, command.ctypes)  # type: ignore[operator]
        for c in range(n):
            for i in range(4):
                u[c, i] = np.float64(command[c, i])
        _road_into(z_roads, road_of, k * stride, zbuf)
        _record(k, state, zbuf, u, params, out, body_block, corner_block, work, state_cols, rec_state, body_rows,
                rec_body, corner_rows, rec_corner)  # fmt: skip
        if rec_bytes.shape[0] > 0:
            rec_bytes[k, :] = ctrl_bytes
        code = advance_work(state, zbuf, u, h, substeps, params, work)
        if code != OK:
            return code, k
    return OK, k1


# ---------------------------------------------------------------------------
# Python-facing runner


def _outputs_blocks(n: int) -> tuple[PlantOutputs, np.ndarray, np.ndarray]:
    """PlantOutputs whose fields are rows of two contiguous blocks (so the loop can copy rows by index)."""
    corner = np.zeros((len(CORNER_FIELDS), n, 4))
    body = np.zeros((len(BODY_FIELDS), n))
    fields = {f: corner[j] for j, f in enumerate(CORNER_FIELDS)} | {f: body[j] for j, f in enumerate(BODY_FIELDS)}
    return PlantOutputs(**fields), body, corner


def run_compiled(
    step: CompiledStep,
    plant: FullCarPlant,
    z_roads: np.ndarray,
    road_of: np.ndarray,
    n_steps: int,
    recording: Recording,
    record_diagnostics: bool,
    progress: Callable[[float], None] | None,
) -> dict[str, np.ndarray]:
    """Run ``n_steps`` periods; fill ``recording``; return the controller diagnostics recorded (``ctrl_*``).

    ``z_roads`` (n_half, R, 4): the road heights of R roads at every half sub-step; car n drives
    road ``road_of[n]``. Raises the errors the Python loop raises (PlantError, ControllerError).
    """
    n = plant.n_cars
    out, body_block, corner_block = _outputs_blocks(n)
    stride = 2 * plant.substeps
    common = (plant.state, z_roads, road_of, stride, plant.step_s, plant.substeps, plant.params, out, body_block,
              corner_block, recording.state_cols, recording.state, recording.body_rows, recording.body,
              recording.corner_rows, recording.corner)  # fmt: skip
    diagnostics: dict[str, np.ndarray] = {}
    extra: tuple[object, ...]
    ctrl = step.controller
    if step.kind == "passive":
        kernel: Callable[..., tuple[int, int]] = _loop_passive
        extra = ()
    elif step.kind == "frac":
        from frac.controllers.frac_law import DIAG_NAMES

        assert isinstance(ctrl, FracController)
        force = np.zeros((n, 4))
        diag = ctrl._diag
        rec_diag = np.zeros((diag.shape[2] + 1 if record_diagnostics else 0, n_steps, n, 4))
        kernel = _loop_frac
        extra = (ctrl.params, ctrl._mode_code, step.states, force, diag, ctrl.rho_hat, rec_diag)
        if record_diagnostics:
            names = (*DIAG_NAMES, "rho_hat")
            diagnostics = {f"ctrl_{name}": rec_diag[j] for j, name in enumerate(names)}
    else:
        from frac.sil.law import FixedFracController
        from frac.sil.quantise import sensor_scaling

        assert isinstance(ctrl, FixedFracController)
        fixed = ctrl
        ctrl_bytes = fixed.struct_bytes()
        rec_bytes = np.zeros((n_steps if record_diagnostics else 0, ctrl_bytes.size), dtype=np.uint8)
        lsb = np.array(sensor_scaling().lsbs)
        raw = np.zeros((n, 4, 3), dtype=np.int16)
        force_raw = np.zeros((n, 4), dtype=np.int16)
        command = np.zeros((n, 4), dtype=np.int16)
        kernel = _loop_fixed
        extra = (step.step_fn, ctrl_bytes, lsb, raw, force_raw, rec_bytes, fixed.lib.cdll.frac_sil_output_step_batch,
                 fixed.output_bytes(), command)  # fmt: skip
    chunk = max(1, n_steps // 20)
    k = 0
    while k < n_steps:
        k_end = min(n_steps, k + chunk)
        code, _ = kernel(k, k_end, *common, *extra)
        if code == BAD_COMMAND:
            raise PlantError("u_cmd contains a non-finite force")
        if code == BAD_ROAD:
            raise PlantError("z_half contains a non-finite road height")
        if code == BAD_SENSOR:
            raise ControllerError("non-finite sensor value given to the fixed-point controller")
        k = k_end
        if progress is not None:
            progress(k / n_steps)
    if step.kind == "fixed" and record_diagnostics:
        diagnostics = {f"ctrl_{name}": arr for name, arr in fixed.decode_struct_bytes(rec_bytes).items()}
    return diagnostics
