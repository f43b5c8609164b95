#!/usr/bin/env bash
# `make setup`: the project's environment on a fresh machine, idempotent and quick when done.
# - Debian tools the tests need (glslangValidator, Xvfb, debootstrap for the GUI chroot, ImageMagick,
#   Chromium: headless, its software WebGL 2 draws the HTML export in tests/test_export.py).
# - .venv/ with the pinned Python packages of requirements.txt.
set -euo pipefail
cd "$(dirname "$0")/.."

need_apt=()
command -v glslangValidator >/dev/null || need_apt+=(glslang-tools)
command -v Xvfb >/dev/null || need_apt+=(xvfb xauth)
command -v debootstrap >/dev/null || need_apt+=(debootstrap)
command -v import >/dev/null || need_apt+=(imagemagick)
command -v chromium >/dev/null || need_apt+=(chromium)
[ -e /usr/lib/x86_64-linux-gnu/libEGL_mesa.so.0 ] || need_apt+=(libegl-mesa0 libgl1-mesa-dri libegl1)
if [ ${#need_apt[@]} -gt 0 ]; then
  if [ "$(id -u)" = 0 ]; then
    echo "setup: installing Debian packages: ${need_apt[*]}"
    apt-get update -qq
    DEBIAN_FRONTEND=noninteractive apt-get install -y -qq --no-install-recommends "${need_apt[@]}" >/dev/null
  else
    echo "setup: not root, cannot install ${need_apt[*]}; tests that need them will be skipped" >&2
  fi
fi

stamp=.venv/.requirements.sha
want=$(sha256sum requirements.txt | cut -d' ' -f1)
if [ -x .venv/bin/python ] && [ "$(cat "$stamp" 2>/dev/null)" = "$want" ]; then
  exit 0
fi
echo "setup: creating .venv with the pinned packages (first run downloads bpy, about 300 MB)"
[ -x .venv/bin/python ] || python3 -m venv .venv
.venv/bin/python -m pip install -q --disable-pip-version-check -r requirements.txt
echo "$want" > "$stamp"
