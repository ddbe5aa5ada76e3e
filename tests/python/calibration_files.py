"""Mutated copies of the default calibration, as decoded TOML and as files (shared by the calibration and CLI tests)."""

from __future__ import annotations

import copy
import math
import tomllib
from pathlib import Path
from typing import Any

from frac.calibration import DEFAULT_CALIBRATION_PATH

DEFAULT_TEXT = DEFAULT_CALIBRATION_PATH.read_text(encoding="utf-8")
DEFAULT_DATA: dict[str, Any] = tomllib.loads(DEFAULT_TEXT)


def with_values(changes: dict[str, Any]) -> dict[str, Any]:
    """The default document with dotted keys set (``{"frac.psi": 1e200}``); a value ``...`` deletes the key."""
    data = copy.deepcopy(DEFAULT_DATA)
    for key, value in changes.items():
        *path, leaf = key.split(".")
        node = data
        for part in path:
            node = node[part]
        if value is ...:
            del node[leaf]
        else:
            node[leaf] = value
    return data


def _scalar(v: Any) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, int):
        return str(v)
    if isinstance(v, float):
        if math.isnan(v):
            return "nan"
        if math.isinf(v):
            return "inf" if v > 0 else "-inf"
        return repr(v)
    if isinstance(v, str):
        return '"' + v.replace("\\", "\\\\").replace('"', '\\"') + '"'
    if isinstance(v, list):
        return "[" + ", ".join(_scalar(x) for x in v) + "]"
    if isinstance(v, dict):
        return "{ " + ", ".join(f"{k} = {_scalar(x)}" for k, x in v.items()) + " }"
    raise TypeError(f"no TOML for {type(v).__name__}")


def toml_text(data: dict[str, Any], prefix: str = "") -> str:
    """A TOML document for ``data`` (tables as [headers], other values inline)."""
    lines = [f"{k} = {_scalar(v)}" for k, v in data.items() if not isinstance(v, dict)]
    for k, v in data.items():
        if isinstance(v, dict):
            name = f"{prefix}{k}"
            lines.append(f"\n[{name}]")
            lines.append(toml_text(v, name + "."))
    return "\n".join(lines) + "\n"


def write_calibration(path: Path, changes: dict[str, Any]) -> Path:
    path.write_text(toml_text(with_values(changes)), encoding="utf-8")
    return path
