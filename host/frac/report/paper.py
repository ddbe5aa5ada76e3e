"""The paper's own numbers (Appendices B and C, section 3) beside a calibration's, and what identifies a calibration.

Each row names the paper's symbol and value and where the calibration keeps it (an attribute
path of :class:`frac.calibration.Calibration`, with an optional corner slice). A path the
calibration no longer has shows "—": the table never fails on a renamed key.
"""

from __future__ import annotations

import hashlib
import subprocess
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from frac import __version__
from frac.calibration import DEFAULT_CALIBRATION_PATH, SCHEMA_VERSION, Calibration
from frac.codegen import REPO_ROOT


@dataclass(frozen=True)
class PaperValue:
    """One parameter as the paper gives it."""

    source: str  # "App. B", "App. C", "§3"
    symbol: str
    value: float
    unit: str
    path: str  # attribute path in Calibration, e.g. "vehicle.damping_n_s_per_m"
    corners: tuple[int, ...] = ()  # which corners of a per-corner value the paper's row covers


PAPER_VALUES = (
    PaperValue("App. B", "SF1", 100.0, "1/s", "frac.schedule.SF1_per_s"),
    PaperValue("App. B", "SF2_KD", 1.0, "1", "frac.schedule.SF2_KD"),
    PaperValue("App. B", "SF2_λ", 0.05, "1", "frac.schedule.SF2_lambda"),
    PaperValue("App. B", "τ0", 0.3, "s", "frac.reference_time_constant_s"),
    PaperValue("App. B", "ε_d", 0.012, "m/s", "frac.eps_d"),
    PaperValue("App. B", "ε_p", 0.012, "1", "frac.eps_p"),
    PaperValue("App. B", "α1", 0.975, "1", "frac.alpha1"),
    PaperValue("App. B", "γ", 1.0, "1", "frac.gamma"),
    PaperValue("App. B", "ψ", 1.0, "1", "frac.psi"),
    PaperValue("App. B", "B1", 10.0, "N s/m", "frac.B1"),
    PaperValue("App. C", "M", 1000.0, "kg", "vehicle.sprung_mass_kg"),
    PaperValue("App. C", "I_O (pitch)", 1600.0, "kg m²", "vehicle.pitch_inertia_kg_m2"),
    PaperValue("App. C", "I_x (roll)", 1400.0, "kg m²", "vehicle.roll_inertia_kg_m2"),
    PaperValue("App. C", "m1..m4", 60.0, "kg", "vehicle.unsprung_mass_kg", (0, 1, 2, 3)),
    PaperValue("App. C", "c1, c2", 1200.0, "N s/m", "vehicle.damping_n_s_per_m", (0, 1)),
    PaperValue("App. C", "c3, c4", 2000.0, "N s/m", "vehicle.damping_n_s_per_m", (2, 3)),
    PaperValue("App. C", "k1, k2", 16000.0, "N/m", "vehicle.stiffness_n_per_m", (0, 1)),
    PaperValue("App. C", "k3, k4", 20000.0, "N/m", "vehicle.stiffness_n_per_m", (2, 3)),
    PaperValue("App. C", "kt1, kt2", 150000.0, "N/m", "vehicle.tyre_stiffness_n_per_m", (0, 1)),
    PaperValue("App. C", "kt3, kt4", 170000.0, "N/m", "vehicle.tyre_stiffness_n_per_m", (2, 3)),
    PaperValue("App. C", "v", 20.0, "m/s", "vehicle.speed_m_per_s"),
    PaperValue("App. C", "a", 1.0, "m", "vehicle.cg_to_front_axle_m"),
    PaperValue("App. C", "b", 1.2, "m", "vehicle.cg_to_rear_axle_m"),
    PaperValue("App. C", "c", 0.7, "m", "vehicle.cg_to_left_side_m"),
    PaperValue("App. C", "d", 0.8, "m", "vehicle.cg_to_right_side_m"),
    PaperValue("§3", "actuator limit", 4000.0, "N", "actuator.force_limit_n"),
)


def value_in(cal: Calibration, row: PaperValue) -> Any:
    """The calibration's value for ``row`` (a float, a tuple for differing corners) or None if it has no such key."""
    obj: Any = cal
    for part in row.path.split("."):
        if not hasattr(obj, part):
            return None
        obj = getattr(obj, part)
    if row.corners:
        picked = tuple(float(obj[i]) for i in row.corners)
        return picked[0] if len(set(picked)) == 1 else picked
    return float(obj) if isinstance(obj, (int, float)) else obj


def same(row: PaperValue, used: Any) -> bool:
    return isinstance(used, float) and abs(used - row.value) <= 1e-9 * max(1.0, abs(row.value))


@dataclass(frozen=True)
class CalibrationId:
    """What identifies a calibration file in a report."""

    name: str
    path: str
    sha256: str
    schema_version: int
    packaged: bool


def calibration_id(cal: Calibration, name: str) -> CalibrationId:
    path = Path(cal.source) if cal.source else DEFAULT_CALIBRATION_PATH
    try:
        digest = hashlib.sha256(path.read_bytes()).hexdigest()
    except OSError:
        digest = "unknown"
    packaged = path.resolve().parent == DEFAULT_CALIBRATION_PATH.resolve().parent
    return CalibrationId(name, str(path), digest, SCHEMA_VERSION, packaged)


def software_version() -> dict[str, str]:
    """FRAC's version and, in a git checkout, the commit (with ``+dirty`` for uncommitted changes)."""
    out = {"frac": __version__, "commit": "not a git checkout"}
    try:
        commit = subprocess.run(
            ["git", "-C", str(REPO_ROOT), "rev-parse", "--short=12", "HEAD"],
            capture_output=True,
            text=True,
            timeout=10,
            check=True,
        ).stdout.strip()
        dirty = subprocess.run(
            ["git", "-C", str(REPO_ROOT), "status", "--porcelain", "--untracked-files=no"],
            capture_output=True,
            text=True,
            timeout=10,
            check=True,
        ).stdout.strip()
        out["commit"] = commit + ("+dirty" if dirty else "")
    except (OSError, subprocess.SubprocessError):
        pass
    return out
