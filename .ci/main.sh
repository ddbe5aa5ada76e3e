#!/usr/bin/env bash
# The main job: set up what is missing, then compare controllers on the paper's limited ramp.
# Extra arguments go to `frac simulate` (see `.venv/bin/frac simulate --help`).
set -euo pipefail
ROOT=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
cd "$ROOT"
bash .ci/setup.sh --python
exec .venv/bin/frac simulate --out results/simulate "$@"
