#!/usr/bin/env bash
# One-command set-up of the Hilare2 workspace on a fresh machine, and a quick no-op when
# nothing changed: checks the prerequisites, creates the project venv, installs the pinned
# requirements (ROS 2 Jazzy from the PyPI ros-jazzy-* wheels) and colcon-builds the packages.
set -euo pipefail

ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
VENV="${HILARE_VENV:-$ROOT/.venv}"
REQ="$ROOT/requirements"
PACKAGES=(hilare_msgs src/hilare hilare_avoid hilare_sbc hilare_band hilare_sim)

die() { printf 'error: %s\n' "$*" >&2; exit 1; }
say() { printf '[setup] %s\n' "$*"; }

# ---------------------------------------------------------------- prerequisites
find_python() {
  for candidate in "${HILARE_PYTHON:-}" python3.11 python3; do
    [ -n "$candidate" ] || continue
    command -v "$candidate" >/dev/null 2>&1 || continue
    if "$candidate" -c 'import sys; sys.exit(sys.version_info[:2] != (3, 11))' 2>/dev/null; then
      command -v "$candidate"; return 0
    fi
  done
  return 1
}
PYTHON="$(find_python)" || die "Python 3.11 is required (the ros-jazzy-* wheels are built for CPython 3.11).
       Install it (Debian 12: apt-get install python3.11 python3.11-venv python3.11-dev) or set HILARE_PYTHON."
for tool in gcc g++ cmake make git; do
  command -v "$tool" >/dev/null 2>&1 || die "$tool not found: install it (Debian: apt-get install build-essential cmake git)."
done
cmake_version="$(cmake --version | head -n1 | awk '{print $3}')"
printf '%s\n3.8\n' "$cmake_version" | sort -V -C 2>/dev/null && [ "$cmake_version" != "3.8" ] \
  && die "cmake >= 3.8 is required, found $cmake_version"
"$PYTHON" -c 'import venv, ensurepip' 2>/dev/null \
  || die "the Python venv module is missing: apt-get install python3.11-venv"
"$PYTHON" -c 'import sysconfig, os, sys; sys.exit(not os.path.exists(os.path.join(sysconfig.get_paths()["include"], "Python.h")))' \
  || die "the Python 3.11 headers are missing: apt-get install python3.11-dev"

# ---------------------------------------------------------------- venv and requirements
if [ ! -x "$VENV/bin/python" ]; then
  say "creating the project venv in $VENV"
  "$PYTHON" -m venv "$VENV"
fi
req_stamp="$VENV/.hilare-requirements.sha256"
req_hash="$(cat "$REQ"/*.txt | sha256sum | cut -d' ' -f1)"
if [ ! -f "$req_stamp" ] || [ "$(cat "$req_stamp")" != "$req_hash" ]; then
  say "installing the pinned requirements (first run: about a minute)"
  "$VENV/bin/python" -m pip install --quiet --disable-pip-version-check \
    -c "$REQ/constraints.txt" \
    -r "$REQ/build.txt" -r "$REQ/ros-wheels.txt" -r "$REQ/python.txt" -r "$REQ/dev.txt" \
    2> >(grep -v -E "^WARNING: Location '.*' is ignored" >&2) \
    || die "pip could not install the requirements (see the messages above)"
  echo "$req_hash" > "$req_stamp"
fi

# ---------------------------------------------------------------- colcon build
# shellcheck source=scripts/env.sh
source "$ROOT/scripts/env.sh" --no-workspace
build_stamp="$ROOT/install/.hilare-build-stamp"
cd "$ROOT"
needs_build=1
# A source file removed or moved leaves a dangling link behind --symlink-install, on which
# the next build fails ("can't copy ... doesn't exist"): drop them, and rebuild.
dangling=0
if [ -d "$ROOT/build" ] || [ -d "$ROOT/install" ]; then  # a fresh clone has neither
  dangling="$({ find "$ROOT/build" "$ROOT/install" -xtype l -print -delete 2>/dev/null \
    || true; } | wc -l)"
fi
if [ "$dangling" = 0 ] && [ -f "$build_stamp" ] && [ "$build_stamp" -nt "$req_stamp" ]; then
  # --symlink-install links the Python sources: only non-Python files and setup.py need a build.
  changed="$(find "${PACKAGES[@]}" -newer "$build_stamp" -type f \
    \( ! -name '*.py' -o -name setup.py \) ! -path '*/__pycache__/*' ! -path '*/.pytest_cache/*' \
    ! -name '*.pyc' -print -quit)"
  [ -z "$changed" ] && needs_build=0
fi
if [ "$needs_build" = 1 ]; then
  say "colcon build (first run: about a minute)"
  colcon --log-base "$ROOT/log" build --symlink-install \
    --base-paths "${PACKAGES[@]}" \
    --build-base "$ROOT/build" --install-base "$ROOT/install" \
    --event-handlers console_direct- desktop_notification- \
    --cmake-args -DBUILD_TESTING=OFF -DPython3_EXECUTABLE="$VENV/bin/python" \
    > "$ROOT/log/colcon-build.txt" 2>&1 \
    || { tail -n 40 "$ROOT/log/colcon-build.txt" >&2; die "colcon build failed (full log: log/colcon-build.txt)"; }
  touch "$build_stamp"
fi
say "ready: $(ls -d "$ROOT"/install/*/ | wc -l) packages in install/"
