#!/usr/bin/env bash
# Measures lfd-plant's command wait strategies (spin, hybrid, event) in lockstep: for each one
# it starts the plant (its [plant_process.realtime] from the embedded config: CPU 0, SCHED_FIFO
# 80, mlockall, when permitted) and `lfd-echo-probe loop --hold-torque` playing lfdd's part at
# 1 kHz with lfdd's tick driver (hybrid wait, CPU 1, SCHED_FIFO 80 when permitted), and prints
# the probe's round-trip percentiles and the plant's CPU use.
#
# Usage: plant/scripts/measure-wait.sh [SECONDS]   (from the workspace root; builds release)
set -euo pipefail
seconds="${1:-10}"
cargo build --release -q -p lfd-plant -p lfd-echo-probe
bin=target/release
rt=()
if chrt -f 80 true 2>/dev/null; then rt=(chrt -f 80); fi
for wait in spin hybrid event; do
    prefix="measure_${wait}_$$"
    "$bin/lfd-plant" --prefix "$prefix" --wait "$wait" 2>"/tmp/$prefix.log" &
    pid=$!
    sleep 0.5
    result=$(taskset -c 1 "${rt[@]}" "$bin/lfd-echo-probe" loop --prefix "$prefix" \
        --seconds "$seconds" --warmup-s 0 --hold-torque --wait hybrid --answer-wait-us 500 \
        --cpu -1 --priority 0 --plant-pid "$pid" 2>/dev/null | jq -r '
        "commands \(.commands) answered \(.commands - .answers_missing) late(>500 us) \(.answers_missing) ticks-without-fresh-state \(.stale_ticks) | rtt_ns p50 \(.histograms.plant_rtt_ns.p50) p90 \(.histograms.plant_rtt_ns.p90) p99 \(.histograms.plant_rtt_ns.p99) p99.9 \(.histograms.plant_rtt_ns.p999) max \(.histograms.plant_rtt_ns.max) | plant cpu \(.plant_cpu_percent * 10 | round / 10)%"')
    printf '%-6s %s\n' "$wait" "$result"
    kill -TERM "$pid"
    wait "$pid"
    grep -h 'stopped at tick' "/tmp/$prefix.log" | sed 's/^/       /'
    rm -f "/tmp/$prefix.log"
done
