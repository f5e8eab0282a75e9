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
# The recording test reads demo.mcap with an independent reader too: PyPI's mcap and
# mcap-protobuf-support, where Python is (without python3 that half is skipped, said so).
if command -v python3 >/dev/null 2>&1 && ! python3 -c "import mcap, mcap_protobuf" >/dev/null 2>&1; then
    echo "installing the Python MCAP reader (mcap, mcap-protobuf-support) for the recording test"
    export PIP_ROOT_USER_ACTION=ignore PIP_DISABLE_PIP_VERSION_CHECK=1
    python3 -m pip install -q mcap mcap-protobuf-support >/dev/null 2>&1 ||
        python3 -m pip install -q --break-system-packages mcap mcap-protobuf-support >/dev/null 2>&1 || {
        echo "pip could not install mcap and mcap-protobuf-support" >&2
        exit 1
    }
fi
# The end-to-end tests start the real binaries (lfd-plant, lfdd, lfd-client, lfdctl).
cargo build --workspace --bins
cargo test --workspace --no-fail-fast
