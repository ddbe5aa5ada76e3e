"""Reports: result files, terminal tables, figures, and ``frac report`` (the validation report).

Modules, each with its one job:

* :mod:`~frac.report.canvas` — Figures on their own Agg canvas (no pyplot, no global backend), saving, data URIs;
* :mod:`~frac.report.files` — time series (NPZ/CSV) and metrics JSON of a run;
* :mod:`~frac.report.tables` — plain-text comparison tables;
* :mod:`~frac.report.time_plots` — body and corner figures of ``frac simulate`` / ``frac hil``;
* :mod:`~frac.report.frf_plots` — frequency responses in dB with phase;
* the validation report (``frac report``, docs/report.md): :mod:`~frac.report.config` (what runs),
  :mod:`~frac.report.runs` (the simulations), :mod:`~frac.report.frontier_jobs` (the LQR frontier in a worker
  process), :mod:`~frac.report.evidence` (fixed vs float, SIL vs HIL, FAM tables, Cortex-M figures),
  :mod:`~frac.report.paper` (the paper's values and the calibration table), :mod:`~frac.report.figures`
  (the report's figures), :mod:`~frac.report.claims` (the claims table), :mod:`~frac.report.html` (the page),
  :mod:`~frac.report.output` (the output folder), :mod:`~frac.report.cli` (the command).
"""

from frac.report.canvas import new_figure, save_figure
from frac.report.files import TIME_SERIES_FORMATS, write_metrics_json, write_time_series
from frac.report.frf_plots import plot_frf
from frac.report.tables import metrics_table, variants_table
from frac.report.time_plots import BODY_ROWS, CORNER_FIGURES, body_figure, corner_figure, plot_simulation

__all__ = [
    "BODY_ROWS",
    "CORNER_FIGURES",
    "TIME_SERIES_FORMATS",
    "body_figure",
    "corner_figure",
    "metrics_table",
    "new_figure",
    "plot_frf",
    "plot_simulation",
    "save_figure",
    "variants_table",
    "write_metrics_json",
    "write_time_series",
]
