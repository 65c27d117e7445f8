#!/usr/bin/env bash
# Build and install an ament_cmake rosidl interface package into a venv that
# holds ROS 2 Jazzy from the ros-jazzy-* PyPI wheels.
# Usage: build_interfaces.sh VENV SRC_DIR [BUILD_DIR]
#   BUILD_DIR defaults to $VENV/build/<package name> (kept for fast rebuilds).
set -euo pipefail

if [[ $# -lt 2 || $# -gt 3 ]]; then
  echo "usage: $0 VENV SRC_DIR [BUILD_DIR]" >&2
  exit 2
fi
VENV=$(cd "$1" && pwd)
SRC=$(cd "$2" && pwd)
PY="$VENV/bin/python3"
[[ -x "$PY" ]] || { echo "error: $PY not found" >&2; exit 1; }
[[ -f "$SRC/CMakeLists.txt" && -f "$SRC/package.xml" ]] \
  || { echo "error: $SRC has no CMakeLists.txt/package.xml" >&2; exit 1; }
PKG=$(sed -n 's:.*<name>\(.*\)</name>.*:\1:p' "$SRC/package.xml" | head -n1)
BUILD=${3:-$VENV/build/$PKG}

# 1. Fix the wheels' *_rosidl_generator_pyExport.cmake: they name the wheel
#    build host's Python and numpy include dirs (/opt/python/cp311-cp311/...),
#    and CMake rejects the imported targets ("includes non-existent path").
PY_INC=$("$PY" -c 'import sysconfig; print(sysconfig.get_paths()["include"])')
NP_INC=$("$PY" -c 'import numpy; print(numpy.get_include())')
[[ -f "$PY_INC/Python.h" ]] || { echo "error: no Python.h in $PY_INC" >&2; exit 1; }
[[ -d "$NP_INC/numpy" ]] || { echo "error: no numpy headers in $NP_INC" >&2; exit 1; }

mapfile -t STALE < <(grep -rlE --include='*_rosidl_generator_pyExport.cmake' \
  '/opt/python/[^;"]*/(include/python3\.[0-9]+|site-packages/numpy/_?core/include)' \
  "$VENV/share" || true)
for f in "${STALE[@]}"; do
  sed -i -E \
    -e "s#/opt/python/[^;\"]*/site-packages/numpy/_?core/include#${NP_INC}#g" \
    -e "s#/opt/python/[^;\"]*/include/python3\.[0-9]+#${PY_INC}#g" \
    "$f"
done
echo "pyExport fix: rewrote ${#STALE[@]} file(s)"
if leftover=$(grep -rl --include='*_rosidl_generator_pyExport.cmake' '/opt/python' "$VENV/share"); then
  echo "error: unhandled /opt/python paths remain in:" >&2
  echo "$leftover" >&2
  exit 1
fi

# 2. Configure, build, install into the venv prefix.
export AMENT_PREFIX_PATH="$VENV"
export PATH="$VENV/bin:$PATH"
cmake -S "$SRC" -B "$BUILD" \
  -DCMAKE_PREFIX_PATH="$VENV" \
  -DCMAKE_INSTALL_PREFIX="$VENV" \
  -DPython3_EXECUTABLE="$PY" \
  -DBUILD_TESTING=OFF \
  -DCMAKE_BUILD_TYPE=Release
cmake --build "$BUILD" -j2
cmake --install "$BUILD"
echo "installed $PKG into $VENV"
