#!/usr/bin/env bash
# The whole test suite: Rust (unit, property, integration, doc tests) and Python (pytest,
# stubtest). On a fresh machine it installs what it needs (Rust crates through cargo, a
# Python venv in python/.venv with maturin, numpy, pytest, ...).
set -euo pipefail
cd "$(dirname "$0")/.."
if ! command -v cargo >/dev/null 2>&1; then
  echo "cargo not found: install Rust from https://rustup.rs first" >&2
  exit 1
fi
cargo test --workspace --release
bash scripts/python-tests.sh
