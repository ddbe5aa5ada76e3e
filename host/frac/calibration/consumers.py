"""Every consumer of a calibration, and the check it would fail on, run once when the file is loaded.

The plausibility table (:mod:`frac.calibration.limits`) bounds each key on its own. What depends
on several keys together (the RK4 step against the stiffest corner, ψ²/γ in Q16.16, the Table 1
gains after scaling, the FAM tables' formats) is checked by the consumer's own code, the code that
would otherwise fail mid-run: :func:`check_consumers` calls it at load and turns its error into a
:class:`~frac.calibration.CalibrationError`. So a check has one home (the consumer) and one time
(load), and ``frac calibration FILE`` accepting a file means every command accepts it
(tests/python/test_calibration.py holds the two against each other on a corpus of mutated files).

Consumers, in the order they are checked (:data:`CONSUMERS`):

* the plant (:class:`frac.plant.FullCarPlant`): RK4 sub-step against the fastest corner dynamics;
* the ride metrics (:func:`frac.iso2631.check_sample_rate`): the Wk filter's sample rate;
* the float controllers (:func:`frac.controllers.make_controller`: passive, flc, pid, frac, ...; not
  frac-dense, the same law as frac with its schedule tabulated);
* the fixed-point law (:func:`frac.sil.params.make_params`, which ``frac-fixed`` and every
  in-process HIL ECU call): :func:`~frac.codegen.calibration_header.law_constants` and
  :func:`~frac.codegen.fam_tables.fam_tables`.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from frac.calibration import Calibration


def _plant(cal: Calibration) -> None:
    from frac.plant import FullCarPlant, PlantError

    try:
        FullCarPlant(cal)
    except PlantError as exc:
        t = cal.timing
        raise _error(f"'timing.plant_substeps' = {t.plant_substeps} at 'timing.control_rate_hz' = "
                     f"{t.control_rate_hz:g} Hz: {exc}") from None  # fmt: skip


def _metrics(cal: Calibration) -> None:
    from frac.iso2631 import WeightingError, check_sample_rate

    try:
        check_sample_rate(cal.timing.control_rate_hz)
    except WeightingError as exc:
        raise _error(f"'timing.control_rate_hz' = {cal.timing.control_rate_hz:g} Hz: {exc} (ride metrics)") from None


#: frac-fixed: the C library, whose parameters are the next consumer (built without loading it); frac-dense: the
#: law of "frac" with the same schedule sampled into a 16385-point table (1-2 s to build, nothing more to check)
_NOT_BUILT = ("frac-fixed", "frac-dense")


def _float_controllers(cal: Calibration) -> None:
    from frac.controllers import CONTROLLER_NAMES, ControllerError, make_controller

    for name in CONTROLLER_NAMES:
        if name in _NOT_BUILT:
            continue
        try:
            make_controller(name, cal, 1)
        except (ControllerError, ValueError) as exc:
            raise _error(f"controller {name}: {exc}") from None


def _fixed_point_law(cal: Calibration) -> None:
    from frac.codegen.calibration_header import FirmwareParamError
    from frac.sil.params import make_params

    try:
        make_params(cal)
    except FirmwareParamError as exc:
        raise _error(f"{exc} (fixed-point law: frac-fixed, frac hil, frac-ecu)") from None


def _error(message: str) -> Exception:
    from frac.calibration import CalibrationError

    return CalibrationError(message)


#: (what, check) for every consumer; a check raises CalibrationError with one line naming the key
CONSUMERS: tuple[tuple[str, Callable[[Calibration], None]], ...] = (
    ("plant (RK4 step)", _plant),
    ("ride metrics (ISO 2631 Wk)", _metrics),
    ("float controllers", _float_controllers),
    ("fixed-point law parameters and FAM tables", _fixed_point_law),
)


def check_consumers(cal: Calibration) -> None:
    """Run every consumer's check on ``cal``; the first failure is raised as a CalibrationError."""
    for _, check in CONSUMERS:
        check(cal)
