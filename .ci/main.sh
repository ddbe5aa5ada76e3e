#!/usr/bin/env bash
# The main job: the validation report (docs/report.md) - every figure of the paper, random roads, the LQR
# frontier, each claim of the paper checked, implementation evidence - as results/report/index.html.
# Extra arguments go to `frac report` (see `.venv/bin/frac report --help`), e.g. --quick or
# --calibration FILE (repeatable: calibrations side by side). results/report is this job's own folder:
# --overwrite replaces its previous run there (only the files that run's run.json lists: docs/results.md).
set -euo pipefail
ROOT=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
cd "$ROOT"
bash .ci/setup.sh --python
exec .venv/bin/frac report --out results/report --overwrite "$@"
