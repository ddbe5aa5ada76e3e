#!/usr/bin/env bash
# The main job: the validation report (docs/report.md) - every figure of the paper, random roads, the LQR
# frontier, each claim of the paper checked, implementation evidence - as results/report/index.html.
# Both shipped calibrations side by side: the default (road holding kept) and comfort (the paper's law),
# so every claim of the paper is checked on the law it was made for and on the one FRAC ships.
# Extra arguments go to `frac report` (see `.venv/bin/frac report --help`), e.g. --quick. results/report is this job's own folder:
# --overwrite replaces its previous run there (only the files that run's run.json lists: docs/results.md).
set -euo pipefail
ROOT=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
cd "$ROOT"
bash .ci/setup.sh --python
exec .venv/bin/frac report --calibration default --calibration comfort --out results/report --overwrite "$@"
