#!/usr/bin/env bash
# One-time, idempotent set-up for building and testing imitgym on Debian/Ubuntu:
#   1. Debian's OSMesa (headless software OpenGL) for the renderer;
#   2. MuJoCo 3.17.0, taken from the official `mujoco==3.17.0` wheel on PyPI (the only network
#      access is pip), extracted into .mujoco/ (ignored by git), where .cargo/config.toml points.
# Fast when everything is already there.
set -euo pipefail
cd "$(dirname "$0")/.."

MUJOCO_VERSION=3.17.0
DEST=.mujoco
LIB="$DEST/lib/libmujoco.so.$MUJOCO_VERSION"
PYTHON=${PYTHON:-python3}

as_root() {
  if [ "$(id -u)" -eq 0 ]; then "$@"; elif command -v sudo >/dev/null; then sudo "$@"; else
    echo "setup: need root (or sudo) to run: $*" >&2; exit 1; fi
}

need_apt=()
# libosmesa6-dev: headless OpenGL; fonts-dejavu-core: the text of `imitgym report`'s figures.
for pkg in libosmesa6-dev fonts-dejavu-core; do
  dpkg -s "$pkg" >/dev/null 2>&1 || need_apt+=("$pkg")
done
if [ ${#need_apt[@]} -gt 0 ]; then
  echo "setup: installing ${need_apt[*]} (apt)"
  as_root apt-get update -qq
  DEBIAN_FRONTEND=noninteractive as_root apt-get install -y -qq "${need_apt[@]}" >/dev/null
fi

if [ ! -f "$LIB" ] || [ ! -f "$DEST/include/mujoco/mujoco.h" ]; then
  echo "setup: fetching MuJoCo $MUJOCO_VERSION from the mujoco==$MUJOCO_VERSION wheel (pip)"
  rm -rf "$DEST.tmp" && mkdir -p "$DEST.tmp/wheel"
  "$PYTHON" -m pip download --quiet --no-deps --only-binary=:all: \
    -d "$DEST.tmp/wheel" "mujoco==$MUJOCO_VERSION"
  "$PYTHON" - "$DEST.tmp" "$MUJOCO_VERSION" <<'PY'
import glob, os, sys, zipfile
dest, version = sys.argv[1], sys.argv[2]
wheel = glob.glob(os.path.join(dest, "wheel", "mujoco-*.whl"))[0]
os.makedirs(os.path.join(dest, "lib"), exist_ok=True)
with zipfile.ZipFile(wheel) as z:
    for name in z.namelist():
        if name == f"mujoco/libmujoco.so.{version}":
            out = os.path.join(dest, "lib", os.path.basename(name))
        elif name.startswith("mujoco/include/") and not name.endswith("/"):
            out = os.path.join(dest, name[len("mujoco/"):])
        else:
            continue
        os.makedirs(os.path.dirname(out), exist_ok=True)
        with z.open(name) as src, open(out, "wb") as dst:
            dst.write(src.read())
PY
  ln -sf "libmujoco.so.$MUJOCO_VERSION" "$DEST.tmp/lib/libmujoco.so"
  rm -rf "$DEST.tmp/wheel" "$DEST"
  mv "$DEST.tmp" "$DEST"
fi
echo "setup: MuJoCo $MUJOCO_VERSION in $DEST/lib, OSMesa installed"
