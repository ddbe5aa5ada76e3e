"""Files an installed FRAC carries as package data (``frac/_native``), found through importlib.resources.

A wheel built by scikit-build-core (pyproject.toml, CMakeLists.txt "Python wheel") installs the SIL
library ``libfrac_sil.so``, the ECU application ``frac-ecu`` and the contract ``frac.dbc`` there, so an
installation outside the source checkout needs neither CMake nor the repository. In a source checkout
the repository's own files come first (they may be newer); see :mod:`frac.sil.library`,
:mod:`frac.hil.ecu_process` and :func:`frac.can_contract.default_dbc_path`.
"""

from __future__ import annotations

from importlib import resources
from pathlib import Path

from frac.codegen import REPO_ROOT

NATIVE_PACKAGE_DIR = "_native"


def packaged_file(name: str) -> Path | None:
    """Path of ``frac/_native/<name>`` in the installed package, or None when this installation lacks it."""
    try:
        entry = resources.files("frac").joinpath(NATIVE_PACKAGE_DIR, name)
    except (ModuleNotFoundError, FileNotFoundError):  # pragma: no cover - frac is importable by definition
        return None
    if not entry.is_file():
        return None
    path = Path(str(entry))
    return path if path.is_file() else None


def in_source_checkout() -> bool:
    """True when this ``frac`` is the source tree of a checkout (firmware sources beside it), not a wheel."""
    return (REPO_ROOT / "CMakeLists.txt").is_file() and (REPO_ROOT / "firmware" / "src").is_dir()
