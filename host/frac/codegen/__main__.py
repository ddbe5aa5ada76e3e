"""Regenerate every generated file of the repository, or check that none is stale.

``python -m frac.codegen`` writes

* firmware/generated/frac_can.{c,h}            from dbc/frac.dbc            (frac.codegen.codec)
* tests/vectors/codec_vectors.{json,h}          from dbc/frac.dbc            (frac.codegen.codec_vectors)
* firmware/generated/frac_fam_tables.{c,h}      from the default calibration (frac.codegen.fam_tables)
* firmware/generated/frac_calibration.{c,h}     from the default calibration (frac.codegen.calibration_header)
* firmware/ports/cortex-m/suites/frac_target_vectors.{c,h}
                                                closed-loop float runs of the default calibration
                                                (frac.codegen.target_vectors: on-target law vectors)
* docs/calibration.md (the plausibility table)  from frac.calibration.limits and the default calibration
                                                (frac.codegen.calibration_doc)

``python -m frac.codegen --check`` regenerates everything in memory (the codec in a temporary
directory) and exits 1 with one line naming the stale files; nothing is written.
"""

from __future__ import annotations

import argparse
import sys
import tempfile
from pathlib import Path

from frac.calibration import CalibrationError, load_calibration
from frac.codegen import (
    REPO_ROOT,
    calibration_doc,
    calibration_header,
    codec,
    codec_vectors,
    fam_tables,
    target_vectors,
)


def _relative(path: Path) -> str:
    return str(path.relative_to(REPO_ROOT)) if path.is_relative_to(REPO_ROOT) else str(path)


def _codec_files() -> dict[Path, str]:
    """The CAN codec generated into a temporary directory, keyed by its committed path."""
    with tempfile.TemporaryDirectory() as tmp:
        return {codec.OUT_DIR / p.name: p.read_text(encoding="utf-8") for p in codec.generate(Path(tmp))}


def all_outputs() -> dict[Path, str]:
    """Every generated file (committed path -> fresh text)."""
    cal = load_calibration()
    files = _codec_files()
    files.update(codec_vectors.outputs())
    files.update(fam_tables.outputs(cal))
    files.update(calibration_header.outputs(cal))
    files.update(target_vectors.outputs(cal))
    files.update(calibration_doc.outputs())
    return files


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m frac.codegen", description=__doc__.splitlines()[0])
    parser.add_argument("--check", action="store_true",
                        help="regenerate in memory and exit 1 naming the stale files (writes nothing)")
    args = parser.parse_args(argv)
    try:
        files = all_outputs()
    except (codec.CodecGenerationError, calibration_header.FirmwareParamError, CalibrationError,
            calibration_doc.CalibrationDocError) as exc:  # fmt: skip
        print(f"python -m frac.codegen: {exc}", file=sys.stderr)
        return 1
    if args.check:
        bad = calibration_header.stale(files)
        if bad:
            print(f"stale generated file(s): {', '.join(bad)}; run python -m frac.codegen", file=sys.stderr)
            return 1
        print(f"{len(files)} generated files up to date")
        return 0
    written = calibration_header.write(files)
    for path in written:
        print(f"wrote {_relative(path)}")
    print(f"{len(files) - len(written)} of {len(files)} generated files unchanged")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
