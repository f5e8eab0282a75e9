#!/usr/bin/env bash
# Builds every cargo-fuzz target in fuzz/ and runs each for N seconds (default 20).
#
#   scripts/fuzz-smoke.sh [SECONDS]
#
# Installs cargo-fuzz if it is missing. Exits non-zero if a target does not build or finds a
# crash (panic, sanitizer report, timeout or out-of-memory); the input is left in
# fuzz/artifacts/<target>/. Inputs found along the way go to a scratch corpus
# (fuzz/corpus-work/<target>/, ignored by git), so the committed seeds stay as they are.
#
# Only one stable toolchain is installed; libFuzzer needs -Zsanitizer and coverage flags, which
# RUSTC_BOOTSTRAP=1 enables on it.
set -euo pipefail

seconds="${1:-20}"
if ! [[ "$seconds" =~ ^[0-9]+$ ]] || [ "$seconds" -lt 1 ]; then
    echo "fuzz-smoke: SECONDS must be a positive integer, got '$seconds'" >&2
    exit 2
fi

root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$root/fuzz"
export RUSTC_BOOTSTRAP=1

if ! cargo fuzz --version >/dev/null 2>&1; then
    echo "fuzz-smoke: installing cargo-fuzz" >&2
    cargo install cargo-fuzz --locked
fi

echo "fuzz-smoke: building all targets" >&2
cargo fuzz build

status=0
for target in $(cargo fuzz list); do
    work="corpus-work/$target"
    mkdir -p "$work" "corpus/$target"
    echo "fuzz-smoke: $target for ${seconds} s" >&2
    # -timeout: one input taking longer than 10 s is a finding (a hang), not a slow run.
    if ! cargo fuzz run "$target" "$work" "corpus/$target" -- \
        -max_total_time="$seconds" -timeout=10 -print_final_stats=1; then
        echo "fuzz-smoke: $target FAILED; see fuzz/artifacts/$target/" >&2
        status=1
    fi
done
exit "$status"
