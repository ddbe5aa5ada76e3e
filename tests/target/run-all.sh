#!/usr/bin/env bash
# On-target stage of .ci/test.sh (stage "cross"): cross builds (Cortex-M4, Cortex-M0+) of the harness and of
# the real library's suites (law vectors, ECU app cycle), QEMU runs compared bit for bit with the host twin,
# the law vectors replayed through the Python SIL binding, target ctests (no-float symbols, size, RAM and stack
# budgets of firmware/ports/cortex-m/budgets.json). About 25 s from scratch on the 2-core machine.
# Cost figures are not checked here: benchmarks/bench_target.py prints them.
set -euo pipefail
ROOT=$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)
cd "$ROOT"
exec .venv/bin/python -m pytest -q -p no:cacheprovider tests/target
