"""The winning calibration file: the base file's text with only the tuned [frac] keys rewritten.

Every other line — comments, order, the vehicle, the FAM sets — is kept as written. A tuned
key's line keeps its trailing comment (at its column where the new value fits); a value that
spanned several lines (a multi-line array) becomes one line. A key the base file lacks
(``nominal_damping_above_split_n_s_per_m``, ``damping_split_hz`` in a file older than the
split) is added at the end of its table. The text is parsed back and checked to carry exactly
the intended values before anything is written.
"""

from __future__ import annotations

import math
import re
import tomllib
from dataclasses import dataclass

from frac.calibration import Calibration, parse_calibration
from frac.tune.errors import TuneError
from frac.tune.params import LawPoint, schedule_centre

SIGNIFICANT_DIGITS = 6
_HEADER = re.compile(r"^\s*\[([^\[\]]+)\]\s*(#.*)?$")
_KEY = re.compile(r"^(\s*)([A-Za-z0-9_]+)(\s*=\s*)(.*)$")


@dataclass(frozen=True)
class TunedKeys:
    """The values to write, by (table, key)."""

    values: dict[tuple[str, str], float | list[float]]

    def as_dict(self) -> dict[str, float | list[float]]:
        return {f"{t}.{k}": v for (t, k), v in self.values.items()}


def _round(x: float) -> float:
    return float(f"{x:.{SIGNIFICANT_DIGITS}g}")


def tuned_keys(point: LawPoint, base: Calibration) -> TunedKeys:
    """The [frac] and [frac.schedule] values that realise ``point`` on ``base``'s vehicle and schedule."""
    v = base.vehicle
    lam_c, kd_c = schedule_centre(base)

    def corners(share: float, of: tuple[float, ...]) -> list[float]:
        return [_round(share * x) for x in of]

    c0 = corners(point.c0_share, v.damping_n_s_per_m)
    c0_hi = corners(point.c0_hi, v.damping_n_s_per_m)
    return TunedKeys({
        ("frac", "reference_time_constant_s"): _round(point.tau0),
        ("frac", "nominal_stiffness_n_per_m"): corners(point.k0_share, v.stiffness_n_per_m),
        ("frac", "nominal_damping_n_s_per_m"): c0_hi if point.split_hz == 0.0 else c0,
        ("frac", "nominal_damping_above_split_n_s_per_m"): c0_hi,
        ("frac", "damping_split_hz"): _round(point.split_hz),
        ("frac", "constant_lambda_per_s"): _round(point.lam),  # constant-gains mode = the schedule's centre
        ("frac", "constant_kd_n_s_per_m"): _round(point.kd),
        ("frac.schedule", "SF2_lambda"): _round(point.lam / lam_c),
        ("frac.schedule", "SF2_KD"): _round(point.kd / kd_c),
    })  # fmt: skip


def _toml_value(value: float | list[float]) -> str:
    if isinstance(value, list):
        return "[" + ", ".join(_toml_value(x) for x in value) + "]"
    if not math.isfinite(value):
        raise TuneError(f"cannot write the non-finite value {value!r}")
    return repr(float(value))


def _split_comment(rest: str) -> tuple[str, str]:
    """(value, comment) of the text after ``=`` (a ``#`` inside a string is not a comment)."""
    in_str: str | None = None
    for i, ch in enumerate(rest):
        if in_str:
            if ch == in_str:
                in_str = None
        elif ch in "\"'":
            in_str = ch
        elif ch == "#":
            return rest[:i].rstrip(), rest[i:]
    return rest.rstrip(), ""


def rewrite(text: str, keys: TunedKeys, header: str = "") -> str:
    """``text`` (a calibration TOML) with ``keys`` rewritten (module docstring); ``header`` lines prepended."""
    lines = text.splitlines()
    out: list[str] = []
    table = ""
    pending = dict(keys.values)
    last_line_of: dict[str, int] = {}
    i = 0
    while i < len(lines):
        line = lines[i]
        m_head = _HEADER.match(line)
        if m_head:
            table = m_head.group(1).strip()
            out.append(line)
            last_line_of[table] = len(out)
            i += 1
            continue
        m_key = _KEY.match(line)
        if m_key and (table, m_key.group(2)) in pending:
            indent, key, eq, rest = m_key.groups()
            value, comment = _split_comment(rest)
            span = value
            while span.count("[") > span.count("]") and i + 1 < len(lines):  # multi-line array
                i += 1
                span += _split_comment(lines[i])[0]
            new = f"{indent}{key}{eq}{_toml_value(pending.pop((table, key)))}"
            if comment:
                column = len(line) - len(comment)
                new = (new.ljust(column) if len(new) < column else new + "  ") + comment
            out.append(new)
        else:
            out.append(line)
        if line.strip() and not line.lstrip().startswith("#"):
            last_line_of[table] = len(out)
        i += 1
    for (tab, name), val in sorted(pending.items(), key=lambda kv: -last_line_of.get(kv[0][0], -1)):
        if tab not in last_line_of:
            raise TuneError(f"the base calibration has no [{tab}] table")
        out.insert(last_line_of[tab], f"{name} = {_toml_value(val)}  # added by frac tune")
    body = "\n".join(out) + "\n"
    return (header + body) if header else body


def checked_calibration(text: str, keys: TunedKeys, source: str) -> Calibration:
    """Parse the written text back; error unless every tuned key reads back as written."""
    try:
        data = tomllib.loads(text)
        cal = parse_calibration(data, source)
    except (tomllib.TOMLDecodeError, ValueError) as exc:
        raise TuneError(f"the tuned calibration does not parse back: {exc}") from None
    for (table, key), value in keys.values.items():
        node: object = data
        for part in (*table.split("."), key):
            node = node.get(part) if isinstance(node, dict) else None
        if node != value:
            raise TuneError(f"the tuned calibration reads back {table}.{key} = {node!r}, not {value!r}")
    return cal
