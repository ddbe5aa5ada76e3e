#!/usr/bin/env bash
# The main job: set up what is missing, then compare controllers on the paper's limited ramp.
# Extra arguments go to `frac simulate` (see `.venv/bin/frac simulate --help`). results/simulate is this job's
# own folder: --overwrite replaces its previous run there (only the files that run's run.json lists: docs/results.md).
set -euo pipefail
ROOT=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
cd "$ROOT"
bash .ci/setup.sh --python
exec .venv/bin/frac simulate --out results/simulate --overwrite "$@"
