#!/usr/bin/env bash
# lfd against its peers (BENCHMARKS.md, "Against peers"): held-out error on every shipped real
# set (config/demos/kuka-lwr), the reproduction of an oriented mean demonstration, and learning
# time as the number of demonstrations grows; peers.py says what each figure is.
#
#   scripts/peers/run.sh [--profile debug|release] [--out FILE.md]
#
# Builds lfdctl in the chosen profile (default debug, the worktree's build), writes the 90°
# wrist-turn set with lfd-motion's write_demos example, installs the pinned peers from PyPI
# into <target>/peers-venv and runs peers.py against <target>/<profile>/lfdctl on the shipped
# sets and that one (<target>: $CARGO_TARGET_DIR, else target); the tables go to FILE.md
# (default <target>/peers.md) and stdout, the peers' held-out figures per real set to
# client/motion/tests/data/peers-kuka-lwr.tsv (checked in: the real-set tests assert lfd's
# default against them).
set -euo pipefail
cd "$(dirname "$0")/../.."
target="${CARGO_TARGET_DIR:-target}"
profile=debug
out="$target/peers.md"
while [ $# -gt 0 ]; do
    case "$1" in
        --profile) profile="$2"; shift 2 ;;
        --out) out="$2"; shift 2 ;;
        *) echo "run.sh: unknown argument $1 (--profile debug|release, --out FILE.md)" >&2; exit 2 ;;
    esac
done
case "$profile" in
    debug) cargo build -q -p lfd-tools --bin lfdctl ;;
    release) cargo build -q --release -p lfd-tools --bin lfdctl ;;
    *) echo "run.sh: --profile $profile: expected debug or release" >&2; exit 2 ;;
esac
venv="$target/peers-venv"
if [ ! -x "$venv/bin/python" ]; then
    python3 -m venv "$venv"
fi
export PIP_DISABLE_PIP_VERSION_CHECK=1
"$venv/bin/pip" install -q numpy==2.4.6 scipy==1.17.1 pytransform3d==3.18.0 \
    movement_primitives==0.9.1
# The 90° wrist-turn set (synth::wrist_turn_demos, seed 1, 5 demonstrations), as CSV files.
turn="$target/peers-wrist-turn"
rm -rf "$turn" && mkdir -p "$turn"
cargo run -q -p lfd-motion --example write_demos -- "$turn/demos" 1 5 wrist-turn "$turn/mean.csv"
"$venv/bin/python" scripts/peers/peers.py "$target/$profile/lfdctl" "$out" \
    --oriented config/demos/pick-and-place-oriented --oriented "$turn/demos" \
    --peer-figures client/motion/tests/data/peers-kuka-lwr.tsv
