#!/usr/bin/env bash
# Install an ament_python package (setup.py + package.xml) into a venv prefix
# the way colcon lays it out: data_files under $VENV/share, and each
# console_script also at $VENV/lib/<pkg>/<exe> (where `ros2 run` looks).
# Usage: install_ament_python.sh VENV SRC_DIR
set -euo pipefail
[[ $# -eq 2 ]] || { echo "usage: $0 VENV SRC_DIR" >&2; exit 2; }
VENV=$(cd "$1" && pwd)
SRC=$(cd "$2" && pwd)
PY="$VENV/bin/python3"
PKG=$(sed -n 's:.*<name>\(.*\)</name>.*:\1:p' "$SRC/package.xml" | head -n1)
[[ -n "$PKG" ]] || { echo "error: no <name> in $SRC/package.xml" >&2; exit 1; }

# setuptools builds in-tree; a stale build/lib would leak deleted modules.
clean() { rm -rf "$SRC/build" "$SRC"/*.egg-info; }
clean
trap clean EXIT

# Non-editable install: data_files (ament index marker, package.xml) land in
# $VENV/share and are recorded in RECORD. pip ignores setup.cfg's
# install_scripts, so scripts go to $VENV/bin; they are copied below.
"$PY" -m pip install --quiet --no-build-isolation --no-deps --force-reinstall "$SRC"

# Copy each console_script wrapper to $VENV/lib/$PKG/ and add the copies to
# the dist's RECORD so `pip uninstall` removes them too.
"$PY" - "$VENV" "$PKG" <<'PYEOF'
import importlib.metadata as md, os, shutil, sys
venv, pkg = sys.argv[1], sys.argv[2]
dist = md.distribution(pkg)
libdir = os.path.join(venv, "lib", pkg)
if os.path.isdir(libdir):
    shutil.rmtree(libdir)
os.makedirs(libdir)
site = str(dist.locate_file(""))
record = os.path.join(str(dist._path), "RECORD")
added = []
for ep in dist.entry_points:
    if ep.group != "console_scripts":
        continue
    src = os.path.join(venv, "bin", ep.name)
    dst = os.path.join(libdir, ep.name)
    shutil.copy2(src, dst)
    os.chmod(dst, 0o755)
    added.append(os.path.relpath(dst, site))
    print(f"{pkg}: {dst}")
with open(record, "a") as f:
    f.writelines(f"{p},,\n" for p in added)
PYEOF
