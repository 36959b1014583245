#!/usr/bin/env bash
# Runs every cargo-fuzz target of fuzz/ for a bounded time, FUZZ_SECONDS
# each (default 10, about a minute in all), from the checked-in seed corpus
# fuzz/corpus/<target> (new inputs go to a temporary folder, the seeds are
# not changed). A crash fails the script and leaves its input under
# fuzz/artifacts/. Installs cargo-fuzz from crates.io when it is missing;
# skips with a message when it cannot. cargo-fuzz needs nightly features:
# RUSTC_BOOTSTRAP=1 enables them on a stable toolchain.
#
#     scripts/fuzz.sh                      # every target, FUZZ_SECONDS each
#     scripts/fuzz.sh --record [TARGET..]  # also append each run to fuzz/runs.tsv
#                                          # (docs/robustness.md is made from it)
set -euo pipefail
cd "$(dirname "$0")/.."
seconds="${FUZZ_SECONDS:-10}"
record=0
if [ "${1:-}" = "--record" ]; then
    record=1
    shift
fi

if ! cargo fuzz --version >/dev/null 2>&1; then
    echo "fuzz: cargo-fuzz is missing; installing it from crates.io"
    if ! cargo install cargo-fuzz --locked --quiet; then
        echo "fuzz: SKIPPED: cargo-fuzz could not be installed"
        exit 0
    fi
fi
export RUSTC_BOOTSTRAP=1
flags=(--debug-assertions --sanitizer none)
if ! cargo fuzz build "${flags[@]}" >/dev/null 2>&1; then
    # Say why, then skip: a toolchain without libFuzzer support is not a
    # failure of cspr.
    cargo fuzz build "${flags[@]}" 2>&1 | tail -n 5 || true
    echo "fuzz: SKIPPED: the fuzz targets do not build with this toolchain"
    exit 0
fi
work="$(mktemp -d)"
trap 'rm -rf "$work"' EXIT
targets=("$@")
if [ ${#targets[@]} -eq 0 ]; then
    mapfile -t targets < <(cargo fuzz list)
fi
for target in "${targets[@]}"; do
    mkdir -p "$work/$target"
    echo "fuzz: $target for ${seconds} s"
    if ! cargo fuzz run "${flags[@]}" "$target" "$work/$target" "fuzz/corpus/$target" -- \
        -max_total_time="$seconds" -max_len=4096 -rss_limit_mb=2048 -print_final_stats=1 \
        >"$work/$target.log" 2>&1; then
        grep -v "^INFO\|^#" "$work/$target.log" | tail -n 40
        echo "fuzz: $target CRASHED (input under fuzz/artifacts/$target)"
        exit 1
    fi
    runs="$(grep -E "^stat::number_of_executed_units" "$work/$target.log" | grep -oE "[0-9]+$" || echo 0)"
    echo "fuzz: $target: $runs inputs, no crash"
    if [ "$record" = 1 ]; then
        [ -f fuzz/runs.tsv ] || printf 'target\tcommit\tseconds\texecutions\tresult\n' >fuzz/runs.tsv
        printf '%s\t%s\t%s\t%s\t%s\n' "$target" "$(git rev-parse --short HEAD)" "$seconds" "$runs" \
            "no crash" >>fuzz/runs.tsv
    fi
done
echo "fuzz: every target ran ${seconds} s without a crash"
