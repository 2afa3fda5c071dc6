#!/usr/bin/env bash
# Run HERE (with network) before a device session: gathers what gpu/gl/device_check.sh needs on a
# bare, offline device machine, under out/device/ (ignored by git). Then on the device:
#   run(command="gpu/gl/device_check.sh", carry=["out/device"])
#   out/device/whl/     moderngl and glcontext wheels for the device's Python 3.12 (its image has
#                       numpy, pytest and rich, not these)
#   out/device/deb/     the glvnd EGL / GL loader packages (the image may lack them)
#   out/device/scenes/  shared meshes (../shared/scenes does not travel); --all-scenes for all six
# Everything carried counts towards the device's 64 MiB working-tree limit.
set -euo pipefail
cd "$(dirname "$0")/../.."
dest=out/device
scenes="teapot bunny sponza_dabrovic"
[ "${1:-}" = "--all-scenes" ] && scenes="teapot bunny sponza_dabrovic dream_apartment dragon_res2 igea"
mkdir -p "$dest/whl" "$dest/deb" "$dest/scenes" /tmp/ploc-apt/partial
PY=${PYTHON:-.venv/bin/python}
versions=$("$PY" -c "import importlib.metadata as m; print(f\"moderngl=={m.version('moderngl')} glcontext=={m.version('glcontext')}\")")
python3 -m pip download -q --no-deps --only-binary=:all: --python-version 3.12 --implementation cp \
  --platform manylinux_2_28_x86_64 --platform manylinux_2_17_x86_64 --platform manylinux2014_x86_64 \
  --platform manylinux1_x86_64 -d "$dest/whl" $versions
apt_opts="-oAPT::Architecture=amd64 -oAPT::Architectures=amd64 -oDir::State::Lists=/tmp/ploc-apt"
apt-get $apt_opts update -qq
(cd "$dest/deb" && apt-get $apt_opts download libegl1 libglvnd0 libopengl0 libgl1 libglx0 2>/dev/null)
folder=${PLOC_SHARED_SCENES:-../shared/scenes}
for s in $scenes; do cp "$folder/$s.npy" "$dest/scenes/"; done
du -sh "$dest"/*
