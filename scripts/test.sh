#!/usr/bin/env bash
# Every test, Rust and Python, from a fresh clone. Installs what it needs
# into a local virtualenv (.venv) so nothing outside the checkout changes.
set -euo pipefail
cd "$(dirname "$0")/.."

python3 -m venv .venv
PY=.venv/bin/python
"$PY" -m pip install --quiet --upgrade pip
"$PY" -m pip install --quiet ".[test,mujoco]"

cargo fmt --all --check
cargo clippy --workspace --all-targets --quiet -- -D warnings
cargo nextest run --workspace --exclude cspr-py --no-fail-fast
cargo test --workspace --exclude cspr-py --doc --quiet
cargo bench --no-run --quiet
RUSTDOCFLAGS="-D warnings" cargo doc --workspace --no-deps --quiet

"$PY" -m pytest python/tests -q
"$PY" scripts/paper_table.py --check
"$PY" scripts/robustness_table.py --check
scripts/fuzz.sh
