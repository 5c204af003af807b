#!/usr/bin/env bash
# Builds the Python package `cablespace` (python/) into python/.venv and runs its tests:
# pytest with warnings as errors (python/tests, including cablespace.distributed on a Dask
# LocalCluster and a local Ray cluster, both on loopback), then mypy stubtest of the native
# module's stub.
# Works from a fresh clone; exits non-zero on any failure.
#
#   scripts/python-tests.sh            # build (release) + all tests
#   scripts/python-tests.sh -k search  # extra arguments go to pytest
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$root"
venv="$root/python/.venv"
py="$venv/bin/python"
start=$SECONDS

if [[ ! -x "$py" ]]; then
    echo "== creating $venv"
    python3 -m venv "$venv"
fi
echo "== installing test requirements"
"$py" -m pip install --quiet --disable-pip-version-check \
    maturin numpy pytest matplotlib mypy mcap "dask[distributed]" tqdm
# pandas and ray are optional: SearchResult.to_pandas and the Ray tests of
# cablespace.distributed run when they are there.
"$py" -m pip install --quiet --disable-pip-version-check pandas \
    || echo "(pandas not installed: its test is skipped)"
"$py" -m pip install --quiet --disable-pip-version-check ray \
    || echo "(ray cannot be installed here: the Ray tests are skipped)"

echo "== building and installing cablespace (maturin, release)"
export CARGO_TARGET_DIR="${CARGO_TARGET_DIR:-$root/target-py}"
"$py" -m pip install --quiet --disable-pip-version-check --force-reinstall --no-deps ./python
build_done=$SECONDS

echo "== pytest"
# From the repository root, so that the installed package is imported, not python/cablespace
# (which has no compiled module); python/pyproject.toml sets --import-mode=importlib.
export MPLBACKEND=Agg
export RAY_USAGE_STATS_ENABLED=0
"$py" -m pytest python/tests -W error "$@"

echo "== mypy stubtest cablespace._core"
(cd "$root/python/tests" && "$py" -m mypy.stubtest cablespace._core)
echo "== mypy (the package against its stub, the examples)"
(cd "$root/python/tests" && "$py" -m mypy --strict --no-error-summary -p cablespace \
    && "$py" -m mypy --strict --no-error-summary "$root/python/examples")
echo "== done: build $((build_done - start)) s, tests $((SECONDS - build_done)) s"
