#!/usr/bin/env bash
# Installs what deliversim needs on a fresh Debian machine: the GL libraries for off-screen
# rendering (EGL with Mesa), a C compiler (the compiled derivatives and replay loop) and a virtual environment
# with the pinned Python packages.
set -euo pipefail
apt_pkgs=${1:-"libegl1 libopengl0 libgl1-mesa-dri gcc libc6-dev"}
missing=()
for p in $apt_pkgs; do
  dpkg -s "$p" >/dev/null 2>&1 || missing+=("$p")
done
if [ ${#missing[@]} -gt 0 ]; then
  sudo_cmd=""
  [ "$(id -u)" = 0 ] || sudo_cmd="sudo"
  $sudo_cmd apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $sudo_cmd apt-get install -y -qq "${missing[@]}"
fi
python3 -m venv .venv
.venv/bin/pip install -q --upgrade pip
.venv/bin/pip install -q -e ".[dev,opensim]"
.venv/bin/rerun analytics disable >/dev/null 2>&1 || true
