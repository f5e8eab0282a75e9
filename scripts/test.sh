#!/usr/bin/env bash
# The project's test command (README, second line). On a fresh machine it needs only the
# Rust toolchain: every dependency comes from crates.io through Cargo.
set -euo pipefail
cd "$(dirname "$0")/.."
# The end-to-end tests start the real binaries (lfd-plant, lfdd, lfd-client, lfdctl).
cargo build --workspace --bins
cargo test --workspace --no-fail-fast
