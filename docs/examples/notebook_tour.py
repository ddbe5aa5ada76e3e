"""FRAC from Python: a calibration, a road, three controllers, their metrics, a figure and a frequency response.

Run it as a script (``python docs/examples/notebook_tour.py OUT_DIR``) or paste the cells into a notebook;
tests/python/test_api.py executes it. Nothing here changes matplotlib's backend.
"""

import sys
from pathlib import Path

import frac

out = Path(sys.argv[1]) if len(sys.argv) > 1 else Path("results/notebook")
out.mkdir(parents=True, exist_ok=True)

# %% the car and the road
cal = frac.load_calibration()  # the packaged default.toml; pass a path for your own car
road = frac.make_road("bump", cal, height_m=0.05)

# %% simulate three controllers; metrics as one DataFrame
runs = [frac.run(name, road, duration_s=1.5, calibration=cal) for name in ("passive", "frac", "frac-fixed")]
table = frac.metrics_dataframe(runs)
print(table[["bounce_peak_m", "bounce_acc_wk_rms_m_s2", "force_peak_n_max"]])

# %% one run's time series as a DataFrame (index t_s, corner signals as <signal>_<corner>)
df = runs[1].to_dataframe()
print(df[["bounce_m", "force_applied_n_FL"]].describe().loc[["min", "max"]])

# %% figures are matplotlib Figures: in a notebook, leave `fig` as the cell's last line to show it
fig = frac.body_figure(runs)
fig.savefig(out / "body.png")

# %% frequency response (a coarse grid: a few seconds)
fr = frac.frequency_response("frac", "heave", f_min_hz=1.0, f_max_hz=8.0, per_octave=1, calibration=cal)
print(frac.frf_dataframe(fr)[["bounce_m_gain", "bounce_m_gain_db"]])
frac.frf_figure([fr]).savefig(out / "frf.png")
print(f"wrote {out / 'body.png'} and {out / 'frf.png'}")
