"""``frac tune``: search the FRAC law's calibration for the most comfort within road-holding limits.

Modules, each with its one job (docs/tuning.md explains the method, the checks and the run times):

* :mod:`~frac.tune.params` — the tuned parameters, their bounds, ``--free`` / ``--fix`` / ``--bounds``;
* :mod:`~frac.tune.linear_law` — the law with λ and K_D frozen, as a per-corner state space;
* :mod:`~frac.tune.closed_loop` — the linear full car under that law: random-road, dwell and ramp figures;
* :mod:`~frac.tune.problem` — comfort and constraints over a batch of cars and roads, as ratios to passive;
* :mod:`~frac.tune.search` — scipy's differential evolution with the constraints;
* :mod:`~frac.tune.verify` — the winner in the time domain with the real law;
* :mod:`~frac.tune.calfile` — the winning calibration file (the base file with only the tuned keys changed);
* :mod:`~frac.tune.frontier_ref`, :mod:`~frac.tune.plot`, :mod:`~frac.tune.cli` — the frontier line, the plot,
  the command.
"""
