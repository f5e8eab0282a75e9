#!/usr/bin/env bash
# The project's test command (README, second line): installs what the tests need, runs them all.
set -euo pipefail
cd "$(dirname "$0")/.."
cargo test --workspace --all-targets
