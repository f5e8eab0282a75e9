#!/usr/bin/env bash
# The project's test command (README, second line). On a fresh machine it needs the Rust
# toolchain; Rust dependencies come from crates.io through Cargo, the other tools the tests run
# are installed here: Debian's packages (as root, with apt-get), the Python packages from PyPI
# (pinned in tests/python/requirements.txt), the Node.js packages from npm (pinned in
# tests/node/package-lock.json). A tool that is missing and cannot be installed stops the script
# here; the tests themselves fail, never skip, without their tools.
#
#   bash scripts/test.sh           install what is missing, build the binaries, run every test
#   bash scripts/test.sh --tools   only install (and check) the tools
set -euo pipefail
cd "$(dirname "$0")/.."

fail() {
    echo "scripts/test.sh: $*" >&2
    exit 1
}

# Runs an installing command quietly; on failure shows its output and stops.
run_quietly() {
    local log
    log=$(mktemp)
    if ! "$@" >"$log" 2>&1; then
        cat "$log" >&2
        rm -f "$log"
        fail "\`$*\` failed (output above)"
    fi
    rm -f "$log"
}

apt_updated=0
# Installs Debian packages $2… when `$1` (a command or a path) is missing, as root; otherwise
# names the command that would. Checks that `$1` is there afterwards.
need_debian() {
    local have=$1
    shift
    command -v "$have" >/dev/null 2>&1 && return
    [ "$(id -u)" = 0 ] && command -v apt-get >/dev/null 2>&1 ||
        fail "$have is missing: run this script as root on Debian, or: sudo apt-get install $*"
    if [ $apt_updated = 0 ]; then
        run_quietly apt-get update -qq
        apt_updated=1
    fi
    echo "installing $* (for $have)"
    DEBIAN_FRONTEND=noninteractive run_quietly apt-get install -y -qq "$@"
    command -v "$have" >/dev/null 2>&1 || fail "apt-get installed $* but $have is still missing"
}

# The load test's load.
need_debian stress-ng stress-ng
# The report page test's browser (tests/src/lib.rs runs /usr/bin/chromium).
need_debian /usr/bin/chromium chromium
# The systemd unit tests (config/tests/systemd_units.rs).
need_debian systemd-analyze systemd

# PyPI's MCAP packages, the independent writer and reader of the MCAP import and recording
# tests (tests/python/). The check is the tests' own (tests/src/lib.rs, PYTHON_MCAP).
need_debian python3 python3
python_mcap_ok() {
    python3 -c "import mcap, mcap_ros2, mcap_protobuf, foxglove_schemas_protobuf" 2>/dev/null
}
if ! python_mcap_ok; then
    python3 -m pip --version >/dev/null 2>&1 || need_debian pip3 python3-pip
    echo "installing PyPI's MCAP packages (tests/python/requirements.txt)"
    export PIP_ROOT_USER_ACTION=ignore PIP_DISABLE_PIP_VERSION_CHECK=1
    # Debian's own python3 refuses installs outside a virtual environment (PEP 668) unless told.
    if [ -e "$(python3 -c 'import sysconfig; print(sysconfig.get_path("stdlib"))')/EXTERNALLY-MANAGED" ]; then
        run_quietly python3 -m pip install -q --break-system-packages -r tests/python/requirements.txt
    else
        run_quietly python3 -m pip install -q -r tests/python/requirements.txt
    fi
    python_mcap_ok || fail "pip installed tests/python/requirements.txt but python3 cannot import it"
fi

# Foxglove's own ws-protocol client library, the live-view test's old-protocol viewer. The
# check is the tests' own (tests/src/lib.rs, NODE_WS_PROTOCOL).
need_debian node nodejs
need_debian npm npm
node_client_ok() {
    node -e "const m = require('path').resolve(process.argv[1], 'node_modules');
             require(m + '/@foxglove/ws-protocol'); require(m + '/ws');" tests/node 2>/dev/null
}
if ! node_client_ok || [ tests/node/package-lock.json -nt tests/node/node_modules/.package-lock.json ]; then
    echo "installing Foxglove's ws-protocol client from npm (tests/node/package-lock.json)"
    run_quietly npm ci --prefix tests/node --no-audit --no-fund
    node_client_ok || fail "npm ci installed tests/node but node cannot load @foxglove/ws-protocol"
fi

if [ "${1:-}" = --tools ]; then
    echo "every tool the tests run is installed"
    exit 0
fi
[ $# = 0 ] || fail "unknown argument: $1 (only --tools)"

# The end-to-end tests start the real binaries (lfd-plant, lfdd, lfd-client, lfdctl).
cargo build --workspace --bins
cargo test --workspace --no-fail-fast
