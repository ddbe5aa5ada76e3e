"""``frac montecarlo``: robustness studies over many cars and roads, run on Dask distributed.

:mod:`.spec` reads the study (TOML), :mod:`.sample` draws each car's parameters from its own
seeded stream (so results do not depend on how cars are chunked or on the number of workers),
:mod:`.run` simulates one chunk of cars (one task), :mod:`.engine` schedules the tasks on a Dask
cluster and gathers a table, :mod:`.plot` draws the distributions, :mod:`.cli` is the command.
"""

from frac.montecarlo.errors import MonteCarloError

__all__ = ["MonteCarloError"]
