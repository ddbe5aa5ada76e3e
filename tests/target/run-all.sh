#!/usr/bin/env bash
# On-target stage of .ci/test.sh: cross builds (Cortex-M4, Cortex-M0+), QEMU runs compared bit for bit with
# the host twin, target ctests, no-float symbol checks, size/stack budgets.
set -euo pipefail
ROOT=$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)
cd "$ROOT"
exec .venv/bin/python -m pytest -q -p no:cacheprovider tests/target
