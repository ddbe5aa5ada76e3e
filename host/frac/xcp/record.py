"""DAQ recordings to files measurement tools open: MF4 (asammdf) or CSV."""

from __future__ import annotations

import csv
from pathlib import Path

from frac.xcp.client import DaqRecording, XcpError

FORMATS = (".mf4", ".csv")


def check_path(path: Path) -> None:
    """A recording path the writers accept (suffix .mf4 or .csv, asammdf installed for MF4); XcpError otherwise."""
    if path.suffix.lower() not in FORMATS:
        raise XcpError(f"{path}: the recording format comes from the suffix: .mf4 (asammdf) or .csv")
    if path.suffix.lower() == ".mf4":
        try:
            import asammdf  # noqa: F401
        except ImportError:
            raise XcpError("writing MF4 needs asammdf (pip install asammdf); or record to a .csv file") from None


def write_recording(rec: DaqRecording, path: Path) -> Path:
    """Write ``rec`` (time = ECU timestamp in s) to ``path``; the file appears complete or not at all."""
    check_path(path)
    tmp = path.with_name(path.stem + ".part" + path.suffix)  # same suffix: asammdf keeps the name
    t_s = rec.timestamps_us.astype("float64") * 1e-6
    if path.suffix.lower() == ".csv":
        with tmp.open("w", newline="", encoding="utf-8") as fh:
            w = csv.writer(fh)
            w.writerow(["time_s"] + [f"{s.name} [{s.unit}]" if s.unit else s.name for s in rec.signals])
            for i in range(len(t_s)):
                w.writerow([f"{t_s[i]:.6f}"] + [f"{v:.9g}" for v in rec.values[i]])
    else:
        from asammdf import MDF, Signal

        mdf = MDF(version="4.10")
        mdf.append([Signal(rec.values[:, j], t_s, name=s.name, unit=s.unit, comment=s.description)
                    for j, s in enumerate(rec.signals)], comment="FRAC ECU DAQ on the control_step event")  # fmt: skip
        tmp = Path(mdf.save(tmp, overwrite=True))
        mdf.close()
    tmp.replace(path)
    return path
