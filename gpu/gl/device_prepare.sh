#!/usr/bin/env bash
# Stage what the GL device check needs on the bare, offline GPU machine, into build/device (the one
# folder the device call carries, beside what gpu/cuda/device_prepare.sh stages; that script runs
# this one at its end). Run HERE (the development machine, with network):
#   build/device/wheels/  moderngl and glcontext, the versions of this .venv, for the device's
#                         python (3.12 there, PLOC_DEVICE_PYTHON_VERSION; its image has numpy,
#                         pytest and rich, not these)
#   build/device/deb/     glvnd's EGL / GL loaders, unpacked there only where libEGL.so.1 is missing
#   build/device/scenes/  teapot, bunny, sponza_dabrovic (../shared/scenes does not travel);
#                         --all-scenes adds dream_apartment, dragon_res2 and igea
# A wheel or loader that cannot be fetched is a warning, not a failure: the GL check is then
# skipped by name there, and the CUDA check runs all the same. About 3 MiB (16 with --all-scenes).
set -euo pipefail
cd "$(dirname "$0")/../.."
dest=build/device
scenes="teapot bunny sponza_dabrovic"
[ "${1:-}" = "--all-scenes" ] && scenes="$scenes dream_apartment dragon_res2 igea"
PY=${PY:-.venv/bin/python}
version=${PLOC_DEVICE_PYTHON_VERSION:-3.12}
mkdir -p "$dest/wheels" "$dest/deb" "$dest/scenes"
rm -f "$dest"/wheels/moderngl-*.whl "$dest"/wheels/glcontext-*.whl "$dest"/deb/*.deb  # one version of each

pins=$("$PY" -c "import importlib.metadata as m; print(f\"moderngl=={m.version('moderngl')} glcontext=={m.version('glcontext')}\")")
# shellcheck disable=SC2086  # two requirement words
"$PY" -m pip download -q --no-deps --only-binary=:all: --python-version "$version" --implementation cp \
  --platform manylinux_2_28_x86_64 --platform manylinux_2_17_x86_64 --platform manylinux2014_x86_64 \
  --platform manylinux1_x86_64 -d "$dest/wheels" $pins \
  || echo "WARNING: could not fetch $pins for Python $version: the GL step will be skipped there" >&2

lists=$(mktemp -d /tmp/ploc-apt.XXXXXX)
mkdir -p "$lists/partial"
apt_opts=(-oAPT::Architecture=amd64 -oAPT::Architectures=amd64 "-oDir::State::Lists=$lists")
if apt-get "${apt_opts[@]}" update -qq >/dev/null 2>&1; then
  (cd "$dest/deb" && apt-get "${apt_opts[@]}" download libegl1 libglvnd0 libopengl0 libgl1 libglx0 >/dev/null 2>&1) \
    || echo "WARNING: apt-get download of the glvnd loaders failed: the device image must have libEGL.so.1" >&2
else
  echo "WARNING: apt-get update failed: no glvnd loaders staged (the device image must have libEGL.so.1)" >&2
fi
rm -rf "$lists"

folder=$("$PY" -c "from ploc.reference.tools.scenes import shared_scenes_dir; print(shared_scenes_dir() or '')")
[ -n "$folder" ] || { echo "no shared scenes folder (../shared/scenes or \$PLOC_SHARED_SCENES)" >&2; exit 1; }
for s in $scenes; do [ -f "$dest/scenes/$s.npy" ] || cp "$folder/$s.npy" "$dest/scenes/"; done
echo "GL: $(ls "$dest"/wheels/moderngl-*.whl "$dest"/wheels/glcontext-*.whl 2>/dev/null | xargs -r -n1 basename | tr '\n' ' ')"
echo "GL: $(ls "$dest"/deb/*.deb 2>/dev/null | wc -l) loader packages in $dest/deb"
