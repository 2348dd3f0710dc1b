#!/usr/bin/env bash
# The package as a user gets it: build the sdist and the wheel (the wheel from the
# sdist), install the wheel alone into a fresh virtual environment outside the source
# tree, and from an empty folder run `multilift --version`, `scenarios`, a short `run`,
# its `export`s, a two-run `sweep`, `load_run`/`load_sweep` on them and `model`; check
# that nothing was written into the installation.
#
#   bash .ci/wheel_check.sh [WORK_DIR]     (default: a new temp folder; PY=python3.X to pick the interpreter)
#
# Needs PyPI (build, setuptools, the package's dependencies). Run by .ci/run.
set -euo pipefail
src="$(cd "$(dirname "$0")/.." && pwd)"
if [ -n "${1:-}" ]; then mkdir -p "$1" && work="$(cd "$1" && pwd)"; else work="$(mktemp -d)"; fi
PY="${PY:-python3}"
# NUMBA_CACHE_DIR unset: the fresh install compiles into its own cache (the first run's check).
unset PYTHONPATH VIRTUAL_ENV NUMBA_CACHE_DIR MULTILIFT_NO_NUMBA
say() { printf '\n== wheel check: %s\n' "$*"; }

say "build sdist and wheel ($("$PY" --version))"
"$PY" -m venv "$work/buildenv"
"$work/buildenv/bin/pip" install -q --upgrade pip build
"$work/buildenv/bin/python" -m build --outdir "$work/dist" "$src" >"$work/build.log" 2>&1 || { tail -40 "$work/build.log"; exit 1; }
wheel="$(ls "$work"/dist/multilift_mj-*.whl)"
sdist="$(ls "$work"/dist/multilift_mj-*.tar.gz)"
ls -l "$work/dist"

say "contents"
"$work/buildenv/bin/python" - "$wheel" "$sdist" "$src" <<'PYEOF'
import pathlib, sys, tarfile, zipfile

wheel, sdist, src = sys.argv[1], sys.argv[2], pathlib.Path(sys.argv[3])
names = zipfile.ZipFile(wheel).namelist()
shipped = sorted(p.name for p in (src / "multilift_mj/data/scenarios").glob("*.toml"))
need = [f"multilift_mj/data/scenarios/{n}" for n in shipped] + ["multilift_mj/data/aero/conex_coefficients.csv", "multilift_mj/cli.py"]
missing = [n for n in need if n not in names]
assert not missing, f"wheel lacks {missing}"
assert any(n.endswith(".dist-info/licenses/LICENSE") for n in names), "wheel lacks LICENSE"
stray = [n for n in names if "__pycache__" in n or n.startswith(("tests/", "renders/", "scenarios/", "models/"))]
assert not stray, f"wheel holds {stray[:5]}"
meta = zipfile.ZipFile(wheel).read(next(n for n in names if n.endswith(".dist-info/METADATA"))).decode()
assert "License-Expression: Apache-2.0" in meta and "Requires-Python: >=3.11" in meta, meta[:600]
members = [m.split("/", 1)[-1] for m in tarfile.open(sdist).getnames()]
for n in ("LICENSE", "CITATION.cff", "pyproject.toml", "README.md", *need):
    assert n in members, f"sdist lacks {n}"
print(f"wheel: {len(names)} files, {len(shipped)} scenarios; sdist: {len(members)} entries")
PYEOF

say "install the wheel into a fresh venv"
"$PY" -m venv "$work/venv"
"$work/venv/bin/pip" install -q --upgrade pip
"$work/venv/bin/pip" install -q "$wheel"
rm -rf "$work/empty" && mkdir "$work/empty" && cd "$work/empty"  # not the source tree: nothing to import by accident
site="$("$work/venv/bin/python" -c 'import multilift_mj, pathlib; print(pathlib.Path(multilift_mj.__file__).parent)')"
case "$site" in "$work/venv/"*) ;; *) echo "multilift_mj imported from $site, not the fresh venv"; exit 1;; esac
find "$site" -type f -not -path '*/__pycache__/*' | sort >"$work/installed.before"

say "run from an empty folder"
ml="$work/venv/bin/multilift"
version="$("$ml" --version)"
echo "$version"
[ "$version" = "multilift_mj $("$work/venv/bin/python" -c 'import multilift_mj; print(multilift_mj.__version__)')" ]
"$ml" scenarios | tee scenarios.txt
for s in hover_mc_cable_angle hover_mc_stiffness transport_4heli transport_6heli; do grep -q "^$s " scenarios.txt; done
"$ml" scenarios show transport_4heli >show.toml && grep -q '^\[control\]' show.toml
# The first run, no terminal attached: it says on stderr that it compiles and how long that
# took; the compile is not in its realtime factor, and no summary line prints "0x".
"$ml" run hover_mc_cable_angle --set sim.duration_s=5 --no-plots </dev/null >first.out 2>first.err
cat first.out first.err
test -s renders/hover_mc_cable_angle/summary.json
grep -q "compiling the run loop" first.err && grep -Eq "compiled the run loop in [0-9.]+ s" first.err \
  || { echo "the first run of a fresh install did not announce its compile on stderr"; exit 1; }
"$ml" export renders/hover_mc_cable_angle --format netcdf -o run.nc  # the declared netCDF engine is there
"$ml" export renders/hover_mc_cable_angle --format parquet
"$ml" sweep hover_mc_cable_angle --grid cable.angle_deg=37 --grid wind.speed_mps=2,6 --seeds 1 --set sim.duration_s=2 --workers 2
[ "$(wc -l <renders/sweeps/hover_mc_cable_angle/results.csv)" -eq 3 ]
"$work/venv/bin/python" - <<'PYEOF'
import multilift_mj, xarray
ds = multilift_mj.load_run("renders/hover_mc_cable_angle")
with xarray.open_dataset("run.nc", engine="h5netcdf") as back:
    xarray.testing.assert_identical(back.load(), ds)
assert ds.heli_pos.dims == ("time", "helicopter", "axis") and ds.payload_pos.attrs["units"] == "m"
df = multilift_mj.load_sweep("renders/sweeps/hover_mc_cable_angle")
assert len(df) == 2 and list(df.columns[:2]) == ["cable.angle_deg", "wind.speed_mps"], df.columns
print(f"load_run: {dict(ds.sizes)}; load_sweep: {len(df)} rows")
PYEOF
test -s renders/hover_mc_cable_angle/timeseries.parquet
"$ml" model transport_4heli -o transport_4heli.xml
head -c 8 transport_4heli.xml | grep -q '<mujoco'
start=$(date +%s.%N)
# a scenario by path; a later run, from the cache
"$ml" run ./show.toml --set sim.duration_s=1 --no-plots --out by_path </dev/null >second.out 2>second.err
took="$("$PY" -c "import sys; a, b = map(float, sys.argv[1:]); print(round(b - a, 1))" "$start" "$(date +%s.%N)")"
echo "a later run, from the cache: $took s in all"
cat second.out second.err
test -s by_path/summary.json
! grep -q "compil" second.err || { echo "a later run compiled again"; exit 1; }
! grep -q " 0x real time" first.out second.out || { echo "a summary printed 0x real time"; exit 1; }

say "nothing written into the installation"
find "$site" -type f -not -path '*/__pycache__/*' | sort >"$work/installed.after"
diff "$work/installed.before" "$work/installed.after"
ls -R "$work/empty" | head -30
say "ok"
