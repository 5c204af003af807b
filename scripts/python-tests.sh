#!/usr/bin/env bash
# Builds the Python package `cablespace` (python/) into python/.venv and runs its tests:
# pytest with warnings as errors, then mypy stubtest of the native module's stub.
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
    maturin numpy pytest matplotlib mypy mcap
# pandas is optional: SearchResult.to_pandas is tested when it is there.
"$py" -m pip install --quiet --disable-pip-version-check pandas \
    || echo "(pandas not installed: its test is skipped)"

echo "== building and installing cablespace (maturin, release)"
export CARGO_TARGET_DIR="${CARGO_TARGET_DIR:-$root/target-py}"
"$py" -m pip install --quiet --disable-pip-version-check --force-reinstall --no-deps ./python
build_done=$SECONDS

echo "== pytest"
# From the repository root, so that the installed package is imported, not python/cablespace
# (which has no compiled module); python/pyproject.toml sets --import-mode=importlib.
export MPLBACKEND=Agg
"$py" -m pytest python/tests -W error "$@"

echo "== mypy stubtest cablespace._core"
(cd "$root/python/tests" && "$py" -m mypy.stubtest cablespace._core)
echo "== mypy (the package against its stub, the examples)"
(cd "$root/python/tests" && "$py" -m mypy --strict --no-error-summary -p cablespace \
    && "$py" -m mypy --strict --no-error-summary "$root/python/examples")
echo "== done: build $((build_done - start)) s, tests $((SECONDS - build_done)) s"
