"""Generators of the committed files under firmware/generated/ and tests/vectors/.

Each generator reads one source of truth (the DBC, the calibration TOML, the fuzzy sets) and
writes byte-reproducible files whose first line names the generator and the source. Run them
from a source checkout: ``python -m frac.codegen`` regenerates everything, ``--check`` fails
on any stale file (CI does this).
"""

from __future__ import annotations

from pathlib import Path

#: the repository root, for generators run from a source checkout (host/frac/codegen/ -> repo)
REPO_ROOT = Path(__file__).resolve().parents[3]
