#!/usr/bin/env bash
# The Python package installs and runs from outside the build tree
# (docs/python.md), offline, with Debian's python3:
#   1. a copy of the source tree (no build directories) in WORK_DIR/src;
#   2. a venv made with --system-site-packages (NumPy, matplotlib from Debian)
#      and plain `pip install SRC` (the in-tree backend: no download);
#   3. from outside both trees: umbra and umbra.commonroad_io import from the
#      venv, the stubs and py.typed are installed, the extension was built
#      without -march=native, and samples/python/t_junction.py writes its PNGs;
#   4. `python3 -m build --no-isolation --wheel` (reuses step 2's CMake tree)
#      and plain `python3 -m build` (isolated: an sdist, then a wheel from it)
#      each make a wheel; the sdist's wheel installs into a second venv and
#      imports there.
# Exit 77 (skipped) only when python3-venv (ensurepip) is missing.
# Usage: python_package_install.sh SOURCE_DIR WORK_DIR [PYTHON]
set -euo pipefail
src=$1 work=$2 python=${3:-/usr/bin/python3}
"$python" -c "import ensurepip, venv" 2>/dev/null || { echo "python3-venv is not installed: skipped"; exit 77; }
export CMAKE_BUILD_PARALLEL_LEVEL=${CMAKE_BUILD_PARALLEL_LEVEL:-2}
export PIP_DISABLE_PIP_VERSION_CHECK=1
unset PYTHONPATH
rm -rf "$work"
mkdir -p "$work/src" "$work/out"
log=$work/log.txt
fail() { echo "python_package_install: $*"; tail -40 "$log"; exit 1; }
step() { echo "== $*" | tee -a "$log"; SECONDS=0; }
took() { echo "   ${SECONDS}s" | tee -a "$log"; }

step "copy of $src"
if git -C "$src" rev-parse --is-inside-work-tree >/dev/null 2>&1; then
  # Tracked and new files, not what .gitignore names (build trees, outputs).
  (cd "$src" && git ls-files -z --cached --others --exclude-standard |
     tar --null -T - --ignore-failed-read -cf - 2>>"$log") | tar -C "$work/src" -xf -
else
  tar -C "$src" --exclude='./build*' --exclude=./out --exclude='*.egg-info' --exclude=./dist -cf - . |
    tar -C "$work/src" -xf -
fi
[ -f "$work/src/setup.py" ] || fail "the copy has no setup.py"
took

step "venv --system-site-packages and pip install"
"$python" -m venv --system-site-packages "$work/env" >>"$log" 2>&1 || fail "venv failed"
"$work/env/bin/pip" install "$work/src" >>"$log" 2>&1 || fail "pip install failed"
took

step "import and sample from outside the trees"
cd "$work/out"
"$work/env/bin/python" - "$work/env" >>"$log" 2>&1 <<'EOF' || fail "the installed package is not usable"
import importlib.metadata, os, sys
import umbra, umbra.commonroad_io
env = os.path.realpath(sys.argv[1])
here = os.path.dirname(os.path.realpath(umbra.__file__))
assert here.startswith(env), (here, env)
for f in ("py.typed", "_umbra.pyi", "commonroad_io.py"):
    assert os.path.exists(os.path.join(here, f)), f
assert umbra.__version__ == importlib.metadata.version("umbra"), umbra.__version__
net = umbra.RoadNetwork.from_lanelets([{"id": 1, "left": [[0, 2], [50, 2]], "right": [[0, -2], [50, -2]]}])
r = umbra.Engine(net, max_obstacles=1).step([1, 0, 0, 0])
assert r["visible_area_m2"] > 150, r
print("installed umbra", umbra.__version__, "at", here)
EOF
cache=$(find "$work/src/build-pip" -name CMakeCache.txt | head -1)
[ -n "$cache" ] || fail "no CMake tree under build-pip"
grep -q '^UMBRA_NATIVE:BOOL=OFF$' "$cache" || fail "UMBRA_NATIVE is not OFF in $cache"
grep -q '^UMBRA_BUILD_TESTS:BOOL=OFF$' "$cache" || fail "UMBRA_BUILD_TESTS is not OFF in $cache"
if grep -q 'march=native' "$(dirname "$cache")/compile_commands.json"; then fail "the wheel was built with -march=native"; fi
MPLBACKEND=Agg "$work/env/bin/python" "$src/samples/python/t_junction.py" --steps 20 --out "$work/out/sample" \
  >>"$log" 2>&1 || fail "samples/python/t_junction.py failed"
for f in occluded_area.png phantoms.png; do [ -s "$work/out/sample/$f" ] || fail "no $f"; done
took

step "python3 -m build --no-isolation --wheel"
"$python" -m build --no-isolation --wheel --outdir "$work/dist-noiso" "$work/src" >>"$log" 2>&1 ||
  fail "python3 -m build --no-isolation failed"
ls "$work"/dist-noiso/umbra-*.whl >/dev/null || fail "no wheel from --no-isolation"
took

step "python3 -m build (isolated: sdist, then a wheel from it)"
"$python" -m build --outdir "$work/dist" "$work/src" >>"$log" 2>&1 || fail "python3 -m build failed"
wheel=$(ls "$work"/dist/umbra-*.whl) || fail "no wheel from python3 -m build"
ls "$work"/dist/umbra-*.tar.gz >/dev/null || fail "no sdist"
"$python" -m zipfile -l "$wheel" >"$work/wheel.txt"
for f in umbra/__init__.py umbra/commonroad_io.py umbra/_umbra.pyi umbra/py.typed umbra/_umbra.cpython; do
  grep -q "$f" "$work/wheel.txt" || fail "the wheel lacks $f"
done
"$python" -m venv --system-site-packages "$work/env2" >>"$log" 2>&1 || fail "venv failed"
"$work/env2/bin/pip" install "$wheel" >>"$log" 2>&1 || fail "installing the wheel failed"
"$work/env2/bin/python" -c "import umbra.commonroad_io, umbra; print(umbra.Engine.__doc__[:40])" >>"$log" 2>&1 ||
  fail "the sdist's wheel does not import"
took
echo "python_package_install: pip install, the sample from the venv, and wheels from python3 -m build (both ways)"
