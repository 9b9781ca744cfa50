#!/usr/bin/env bash
# Create the project's virtualenv at $1 with the machine's python3. On a bare Debian 12/13 (root) the
# interpreter or its venv module may be missing: install them from Debian's packages first.
set -euo pipefail
venv=${1:?usage: bootstrap_python.sh VENV_DIR}

if ! command -v python3 >/dev/null 2>&1 || ! python3 -c 'import venv, ensurepip' >/dev/null 2>&1; then
  if ! command -v apt-get >/dev/null 2>&1; then
    echo "[python] python3 with the venv module is required; install it and re-run" >&2
    exit 1
  fi
  echo "[python] installing python3 and python3-venv from Debian's packages"
  export DEBIAN_FRONTEND=noninteractive
  apt-get update -qq
  apt-get install -y -qq python3 python3-venv >/dev/null
fi
echo "[python] creating $venv with $(python3 --version)"
python3 -m venv "$venv"
"$venv/bin/python" -m pip install --quiet --disable-pip-version-check --upgrade pip
