#!/usr/bin/env bash
# Every test, Rust and Python, from a fresh clone. Installs what it needs
# into a local virtualenv (.venv) so nothing outside the checkout changes.
#
#     scripts/test.sh          # every unit, property and integration test
#     scripts/test.sh --full   # also the lints (clippy, rustdoc), the build
#                              # of the benches and examples, and the long
#                              # studies: every docs check (generated blocks
#                              # up to date), the 10 000-run Monte Carlo and
#                              # a minute of fuzzing
set -euo pipefail
cd "$(dirname "$0")/.."
full=0
case "${1:-}" in
  "") ;;
  --full) full=1 ;;
  *)
    echo "usage: scripts/test.sh [--full]" >&2
    exit 2
    ;;
esac
# Each command is echoed with the seconds since the start, so that a slow
# step shows in the log.
PS4='+ [${SECONDS} s] '
set -x

# The Rust tests' build starts first, in the background: it compiles
# while pip downloads the Python packages (the network's time, not the
# CPU's). The extension's build (pip, below) waits for its lock and then
# reuses every crate the two builds share: each cargo command selects the
# whole workspace, so the features of every common crate are the same
# (Cargo.toml, profile.ci), and `--tests` leaves out the extension's crate,
# which has no Rust test target (its build by cargo, without maturin's
# settings of pyo3, would be one more).
if cargo nextest --version >/dev/null 2>&1; then
  rust_tests=(cargo nextest run --workspace --bins --tests --cargo-profile ci)
else
  echo "scripts/test.sh: cargo-nextest is not installed; running cargo test instead" \
    "(cargo install cargo-nextest --locked for nextest)" >&2
  rust_tests=(cargo test --workspace --quiet --bins --tests --profile ci)
fi
rust_build_log=$(mktemp)
"${rust_tests[@]}" --no-run >"$rust_build_log" 2>&1 &
rust_build=$!

python3 -m venv .venv
PY=.venv/bin/python
"$PY" -m pip install --quiet --upgrade pip
# One build profile (`ci` in Cargo.toml) for the extension and the Rust
# tests, so that every crate is compiled once.
MATURIN_PEP517_ARGS="--profile ci" "$PY" -m pip install --quiet ".[test,mujoco,viz,dask]" mypy
rust_built=0
wait "$rust_build" || rust_built=$?
cat "$rust_build_log"
rm -f "$rust_build_log"
[ "$rust_built" = 0 ]

# Chromium, for the browser tests of the 3D replay (python/tests/test_replay.py),
# from Debian's packages; without it those tests skip and say why.
if ! command -v chromium >/dev/null 2>&1; then
  if [ "$(id -u)" = 0 ] && command -v apt-get >/dev/null 2>&1; then
    { apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq chromium >/dev/null; } ||
      echo "scripts/test.sh: apt-get could not install chromium: the replay's browser tests will skip" >&2
  else
    echo "scripts/test.sh: no chromium, and not root with apt-get to install it:" \
      "the replay's browser tests will skip" >&2
  fi
fi

cargo fmt --all --check
"${rust_tests[@]}" --no-fail-fast
cargo test --workspace --doc --quiet --profile ci

# In parallel, one worker per core (pytest-xdist, from the test extra):
# most tests wait on one core for Python, a child process or a browser.
"$PY" -m pytest python/tests -q -n auto
# The stub matches the compiled module (names, signatures, defaults).
"$PY" -m mypy.stubtest cspr._cspr

if [ "$full" = 0 ]; then
  exit 0
fi
# Lints, and the targets no test runs: the benches and the examples build.
cargo clippy --workspace --all-targets --quiet -- -D warnings
RUSTDOCFLAGS="-D warnings" cargo doc --workspace --no-deps --quiet
cargo bench --workspace --no-run --quiet --profile ci
cargo build --workspace --examples --quiet --profile ci
# Every docs script, in --check mode: the generated blocks of its page are up to date.
"$PY" scripts/paper_table.py --check
"$PY" scripts/bench_table.py --check
"$PY" scripts/lanes_doc.py --check
"$PY" scripts/validate_mujoco.py --check
"$PY" scripts/options_page.py --check
"$PY" scripts/workspace_page.py --check
"$PY" scripts/replay_screenshot.py --check
"$PY" scripts/scale_doc.py --check
"$PY" examples/monte_carlo.py --check
"$PY" scripts/robustness_table.py --check
scripts/fuzz.sh
"$PY" scripts/planning_page.py --check
"$PY" scripts/level_tracking.py --check
"$PY" scripts/elastic_page.py --check
"$PY" scripts/test_timings.py --check
