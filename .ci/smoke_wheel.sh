#!/usr/bin/env bash
# Smoke test of what a user installs: build the sdist and the wheel (python -m build), install each into a
# fresh virtual environment outside the source tree (not editable) and run every command from there, in a
# working directory outside the tree, so the checkout cannot be imported by accident.  The wheel is
# installed bare (sweep writes CSV), the sdist with the sweep extra (sweep writes parquet).
# Needs the dev venv for `build` (make setup); PYTHON (default python3) makes the clean venvs.
set -euo pipefail
src=$(cd "$(dirname "$0")/.." && pwd)
base_python=${PYTHON:-python3}
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
unset PYTHONPATH

say() { printf 'smoke: %s\n' "$*"; }
fail() { printf 'smoke: FAILED: %s\n' "$*" >&2; exit 1; }

# A copy without build artefacts: setuptools adds every file an old *.egg-info/SOURCES.txt lists to the
# sdist, so a checkout built before would hide what a fresh clone lacks (see tests/test_packaging.py).
mkdir "$work/src"
tar -C "$src" --exclude=./.git --exclude=./.venv --exclude='*.egg-info' --exclude=./build --exclude=./dist \
    --exclude=./reproduce --exclude=__pycache__ --exclude='*.so' -cf - . | tar -C "$work/src" -xf -
"$src/.venv/bin/python" -m build --outdir "$work/dist" "$work/src" >"$work/build.log" 2>&1 \
    || { tail -n 40 "$work/build.log"; fail "python -m build"; }
grep -i 'deprecat' "$work/build.log" | sed 's/^/smoke: warning: /' || true
wheel=$(echo "$work"/dist/*.whl)
sdist=$(echo "$work"/dist/*.tar.gz)
version=$(basename "$wheel" | cut -d- -f2)
say "built $(basename "$sdist") and $(basename "$wheel")"

# run LABEL ARGS...: taperarm ARGS > LABEL.out 2> LABEL.err in the current directory; fails on a non-zero exit
run() {
    local label=$1 start=$SECONDS
    shift
    "$taperarm" "$@" >"$label.out" 2>"$label.err" || { cat "$label.err" >&2; fail "$name: taperarm $*"; }
    say "$name: ${TAPERARM_NO_COMPILE:+TAPERARM_NO_COMPILE=1 }taperarm $* ($((SECONDS - start)) s)"
}

# expect LABEL EXPR: the Python expression EXPR must hold; d is LABEL.out parsed as JSON, err is LABEL.err
expect() {
    "$python" - "$1" "$2" <<'EOF' || fail "$name: $1: $2"
import json, sys
label, expr = sys.argv[1:]
d = json.load(open(f"{label}.out"))
err = open(f"{label}.err").read()
sys.exit(0 if eval(expr) else 1)
EOF
}

# smoke NAME REQUIREMENT SWEEP_SUFFIX: install REQUIREMENT into a fresh venv and run every command
smoke() {
    name=$1
    local venv="$work/venv-$name" dir="$work/run-$name" start=$SECONDS
    "$base_python" -m venv "$venv"
    "$venv/bin/pip" install --disable-pip-version-check "$2" >"$venv.log" 2>&1 \
        || { tail -n 40 "$venv.log"; fail "$name: pip install $2"; }
    say "$name: pip install ($((SECONDS - start)) s)"
    taperarm=$venv/bin/taperarm python=$venv/bin/python
    mkdir "$dir" && cd "$dir"

    local where
    where=$("$python" -c 'import taperarm; print(taperarm.__file__)')
    [[ $where == "$venv"/* ]] || fail "$name: taperarm imported from $where, not from the venv"
    [[ $("$taperarm" --version) == "taperarm $version" ]] || fail "$name: taperarm --version is not $version"

    # Compile on first use: an empty cache gets both libraries (element kernels, Newmark step loop).
    export TAPERARM_CACHE=$dir/cache
    run modal_text modal --system sy1 --pose F
    grep -q '2\.846' modal_text.out || fail "$name: modal: no f1 = 2.846 Hz in the output"
    run modal modal --system sy1 --pose F --json
    expect modal 'abs(d["frequencies_hz"][0] - 2.8461) < 1e-3 and "in-process" not in err'
    run simulate simulate --system sy1 --case FF --k 1 --json
    expect simulate 'd["rms_residual"] > 0 and "numpy" not in err'
    ls "$TAPERARM_CACHE"/libtaperarm_kernels_*.so "$TAPERARM_CACHE"/libnewmark_step_*.so >/dev/null \
        || fail "$name: compiled libraries missing from $TAPERARM_CACHE"

    run table table --thesis --model stepped --json
    expect table 'sorted(d["cases"]) == ["FF", "FR", "FS", "SR"] and all(len(v) == 4 and min(v) > 0 for v in d["cases"].values())'
    run optimize optimize --case FF --tm 3 --json
    expect optimize 'd["solver_status"] == "Solve_Succeeded" and d["candidates"][0]["name"] == "optimal" and d["candidates"][0]["rms_residual"] < min(c["rms_residual"] for c in d["candidates"][1:5])'
    run calibrate calibrate --system sy1 --measured F=2.9374,S=3.6152,R=4.7450 --fit kmot2,kmot3 --out fitted.toml --json
    expect calibrate 'sorted(d["fitted"]) == ["kmot2", "kmot3"] and len(d["residuals_hz"]) == 3'
    run fitted modal --system fitted.toml --pose F --json
    expect fitted 'd["frequencies_hz"][0] > 2.8461'

    cat >grid.toml <<'EOF'
system = "sy1"
model = "stepped"
outputs = ["f1", "rms"]
[axes]
case = ["FF"]
k = [1, 2]
EOF
    run sweep sweep grid.toml --workers 2 --out "rows.$3" --quiet
    "$python" -c 'import sys; from taperarm.study.sweep.store import read_results as r; rows = r(sys.argv[1]); sys.exit(not (len(rows) == 2 and all(x["status"] == "ok" for x in rows)))' \
        "rows.$3" || fail "$name: sweep: rows.$3 does not hold 2 ok rows"

    # Without a compiler: the in-process fallback says so, compiles nothing and gives the same numbers.
    TAPERARM_NO_COMPILE=1 TAPERARM_CACHE=$dir/cache-none run modal_nc modal --system sy1 --pose F --json
    TAPERARM_NO_COMPILE=1 TAPERARM_CACHE=$dir/cache-none run simulate_nc simulate --system sy1 --case FF --k 1 --json
    expect modal_nc '"in-process" in err and abs(d["frequencies_hz"][0] / json.load(open("modal.out"))["frequencies_hz"][0] - 1) < 1e-9'
    expect simulate_nc 'abs(d["rms_residual"] / json.load(open("simulate.out"))["rms_residual"] - 1) < 1e-6'
    [[ ! -e $dir/cache-none ]] || [[ -z $(ls "$dir/cache-none") ]] || fail "$name: TAPERARM_NO_COMPILE=1 wrote to the cache"
    say "$name: ok ($((SECONDS - start)) s)"
    cd "$work"
}

smoke wheel "$wheel" csv
smoke sdist "$sdist[sweep]" parquet
say "ok: the wheel and the sdist of taperarm $version"
