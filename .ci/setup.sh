#!/usr/bin/env bash
# Install what FRAC needs, only where it is missing; safe to run again and again.
#
#   .ci/setup.sh            Python venv + packages, and every Debian package the tests use (chromium: the
#                           headless browser that opens the report in tests/python/test_report.py)
#   .ci/setup.sh --python   only the Python side (enough for `frac simulate` and `frac report`)
#
# Debian packages need root (or sudo). The venv is .venv/ in the repository.
set -euo pipefail
ROOT=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
cd "$ROOT"

PY_ONLY=0
[[ "${1:-}" == "--python" ]] && PY_ONLY=1

APT_PYTHON=(python3 python3-venv python3-dev gcc cmake)  # cmake: the SIL library (frac-fixed, frac report)
APT_ALL=(
  build-essential cmake pkg-config gcc clang lld llvm libclang-rt-14-dev libcmocka-dev cppcheck
  gcc-arm-none-eabi libnewlib-arm-none-eabi binutils-arm-none-eabi qemu-system-arm
  qemu-system-x86 linux-image-amd64 busybox-static kmod iproute2 can-utils
  chromium
)

log() { printf '[setup] %s\n' "$*" >&2; }

apt_install() {
  local missing=() p
  for p in "$@"; do
    dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
  done
  ((${#missing[@]} == 0)) && return 0
  local sudo=()
  if [[ $(id -u) -ne 0 ]]; then
    command -v sudo >/dev/null || { log "need root or sudo to install: ${missing[*]}"; exit 1; }
    sudo=(sudo)
  fi
  log "apt-get install ${missing[*]}"
  "${sudo[@]}" apt-get update -q >/dev/null
  DEBIAN_FRONTEND=noninteractive "${sudo[@]}" apt-get install -y -q --no-install-recommends "${missing[@]}" >/dev/null
}

if command -v dpkg-query >/dev/null; then
  if ((PY_ONLY)); then apt_install "${APT_PYTHON[@]}"; else apt_install "${APT_PYTHON[@]}" "${APT_ALL[@]}"; fi
else
  log "not a Debian system: install the packages listed in .ci/setup.sh yourself"
fi

PY=${PYTHON:-python3}
if [[ ! -x .venv/bin/python ]]; then
  log "creating .venv with $($PY --version)"
  "$PY" -m venv .venv
fi
STAMP=.venv/.frac-installed
EXTRAS="test"
((PY_ONLY)) || EXTRAS="test,hil"
if [[ ! -f $STAMP || pyproject.toml -nt $STAMP || "$(cat "$STAMP")" != "$EXTRAS" ]]; then
  log "pip install -e .[$EXTRAS]"
  .venv/bin/python -m pip install -q --upgrade pip >/dev/null
  .venv/bin/python -m pip install -q -e ".[$EXTRAS]"
  echo "$EXTRAS" >"$STAMP"
fi
log "ready: $(.venv/bin/python --version), frac $(.venv/bin/python -c 'import frac; print(frac.__version__)')"
