#!/usr/bin/env bash
# The project's test command (README, second line). On a fresh machine it needs the Rust
# toolchain; Rust dependencies come from crates.io through Cargo, and the one system tool
# the tests use (stress-ng, for the load test) is installed here from Debian's packages.
set -euo pipefail
cd "$(dirname "$0")/.."
if ! command -v stress-ng >/dev/null 2>&1; then
    if [ "$(id -u)" = 0 ] && command -v apt-get >/dev/null 2>&1; then
        echo "installing stress-ng (load test)"
        apt-get install -y -qq stress-ng >/dev/null 2>&1 || {
            apt-get update -qq >/dev/null && apt-get install -y -qq stress-ng >/dev/null
        }
    else
        echo "stress-ng is missing: install it (e.g. sudo apt-get install stress-ng)" >&2
        exit 1
    fi
fi
# The end-to-end tests start the real binaries (lfd-plant, lfdd, lfd-client, lfdctl).
cargo build --workspace --bins
cargo test --workspace --no-fail-fast
