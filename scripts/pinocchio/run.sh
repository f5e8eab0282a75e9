#!/usr/bin/env bash
# Pinocchio's C++ timings of the same Baxter left-arm functions as
# `cargo bench -p lfd-model --bench dynamics`, for a same-host comparison (BENCHMARKS.md,
# "Robot model"). Not part of the tests.
#
#   bash scripts/pinocchio/run.sh            # one Pinocchio run
#   bash scripts/pinocchio/run.sh compare 3  # alternate it with our criterion bench 3 times
#   bash scripts/pinocchio/run.sh reference  # rewrite plant/model/tests/data/*_reference.json
#
# Pinocchio comes from PyPI (the `pin` wheel ships its C++ headers and libraries; Eigen's and
# urdfdom's headers come as two more wheels) into a venv under target/; it is compiled at -O3
# for baseline x86-64 like our crates. The model is the full URDF with every joint but
# left_s0 … left_w2 locked at 0, as lfd-model builds it (agreement checked to 1e-14).
set -euo pipefail
cd "$(dirname "$0")/../.."
DIR=target/pinocchio
VENV=$DIR/venv
if [ ! -x "$VENV/bin/python" ]; then
    python3 -m venv "$VENV"
    "$VENV/bin/pip" install -q pin==4.1.0 cmeel-eigen==3.4.1 cmeel-urdfdom-headers==3.0.0
fi
[ "${1:-}" = reference ] && exec "$VENV/bin/python" scripts/pinocchio/reference.py
P=$(ls -d "$VENV"/lib/python3*/site-packages/cmeel.prefix)
BIN=$DIR/bench
if [ ! -x $BIN ] || [ scripts/pinocchio/bench.cpp -nt $BIN ]; then
    # The defines are those of Pinocchio's CMake targets (Boost.MPL limits, urdfdom).
    g++ -O3 -DNDEBUG -std=c++17 \
        -DBOOST_MPL_LIMIT_LIST_SIZE=30 -DBOOST_MPL_LIMIT_VECTOR_SIZE=30 \
        -DBOOST_MPL_CFG_NO_PREPROCESSED_HEADERS -DBOOST_FUSION_INVOKE_MAX_ARITY=12 \
        -DPINOCCHIO_WITH_URDFDOM -DPINOCCHIO_URDFDOM_HEADERS_MAJOR_VERSION=3 \
        -DPINOCCHIO_URDFDOM_HEADERS_MINOR_VERSION=0 -DPINOCCHIO_URDFDOM_HEADERS_PATCH_VERSION=0 \
        -DPINOCCHIO_ENABLE_TEMPLATE_INSTANTIATION \
        -I"$P/include" -I"$P/include/eigen3" -I"$P/include/urdfdom_headers" \
        scripts/pinocchio/bench.cpp -o $BIN -L"$P/lib" -Wl,-rpath,"$(cd "$P/lib" && pwd)" \
        -lpinocchio_parsers -lpinocchio_default -lurdfdom_model -lconsole_bridge \
        -lboost_filesystem -lboost_serialization
fi
if [ "${1:-}" = compare ]; then
    for r in $(seq "${2:-3}"); do
        echo "### round $r $(date -u +%T) load $(cut -d' ' -f1-3 /proc/loadavg)"
        $BIN config/robots/baxter/baxter.urdf 20 100000 | sed -n '/^function/,$p'
        # Only our Baxter left-arm group: bench.cpp times that arm.
        cargo bench -q -p lfd-model --bench dynamics -- baxter-left/ --warm-up-time 1 \
            --measurement-time 3 2>&1 | grep -E 'time:' -B1 | grep -v '^--'
    done
else
    $BIN config/robots/baxter/baxter.urdf 20 100000
fi
