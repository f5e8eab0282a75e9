#!/usr/bin/env bash
# The project's test command (README, second line). On a fresh machine it needs the Rust
# toolchain; Rust dependencies come from crates.io through Cargo, the system tools the tests
# use are installed here from Debian's packages, the Python packages from PyPI, the Node.js
# packages from npm.
set -euo pipefail
cd "$(dirname "$0")/.."
# Installs Debian package $2 when command $1 is missing (as root), else says how and fails.
need_debian_package() {
    if command -v "$1" >/dev/null 2>&1; then
        return
    fi
    if [ "$(id -u)" = 0 ] && command -v apt-get >/dev/null 2>&1; then
        echo "installing $2 ($3)"
        apt-get install -y -qq "$2" >/dev/null 2>&1 || {
            apt-get update -qq >/dev/null && apt-get install -y -qq "$2" >/dev/null
        }
    else
        echo "$1 is missing: install it (e.g. sudo apt-get install $2)" >&2
        exit 1
    fi
}
need_debian_package stress-ng stress-ng "load test"
# The report test opens index.html in headless Chromium (/usr/bin/chromium).
need_debian_package chromium chromium "report page test"
# The MCAP tests use PyPI's MCAP packages as independent tools: the import test writes its
# files with them (tests/python/write_pose_mcap.py), the recording test reads demo.mcap with
# them (tests/python/check_recording.py). Without python3 those halves skip themselves.
if command -v python3 >/dev/null 2>&1 &&
    ! python3 -c "import mcap, mcap_ros2, mcap_protobuf, foxglove_schemas_protobuf" 2>/dev/null; then
    echo "installing PyPI's MCAP packages (MCAP import and recording tests)"
    export PIP_ROOT_USER_ACTION=ignore PIP_DISABLE_PIP_VERSION_CHECK=1
    packages=(mcap mcap-ros2-support mcap-protobuf-support foxglove-schemas-protobuf)
    python3 -m pip install -q "${packages[@]}" >/dev/null 2>&1 ||
        python3 -m pip install -q --break-system-packages "${packages[@]}" >/dev/null 2>&1 || {
        echo "pip could not install ${packages[*]}" >&2
        exit 1
    }
fi
# The live-view test also connects through Foxglove's own client library, which speaks the
# protocol's old subprotocol name (npm, pinned in tests/node/package-lock.json). Without node
# that half skips itself.
if command -v npm >/dev/null 2>&1 &&
    [ tests/node/package-lock.json -nt tests/node/node_modules/.package-lock.json ]; then
    echo "installing Foxglove's ws-protocol client from npm (live view test)"
    npm ci --prefix tests/node --no-audit --no-fund --silent >/dev/null
fi
# The end-to-end tests start the real binaries (lfd-plant, lfdd, lfd-client, lfdctl).
cargo build --workspace --bins
cargo test --workspace --no-fail-fast
