#!/usr/bin/env bash
# Measures lfd-plant's command wait strategies (spin, hybrid, event) in lockstep: for each one
# it starts the plant (its [plant_process.realtime] from the embedded config: CPU 0, SCHED_FIFO
# 80, mlockall, when permitted) and lfd-plant-probe playing lfdd's part at 1 kHz (CPU 1,
# SCHED_FIFO 80 when permitted), and prints the probe's round-trip percentiles and the plant's
# CPU use.
#
# Usage: plant/scripts/measure-wait.sh [SECONDS]   (from the workspace root; builds release)
set -euo pipefail
seconds="${1:-10}"
cargo build --release -q -p lfd-plant
bin=target/release
rt=()
if chrt -f 80 true 2>/dev/null; then rt=(chrt -f 80); fi
for wait in spin hybrid event; do
    prefix="measure_${wait}_$$"
    "$bin/lfd-plant" --prefix "$prefix" --wait "$wait" 2>"/tmp/$prefix.log" &
    pid=$!
    notify=()
    [ "$wait" = event ] && notify=(--notify)
    sleep 0.5
    result=$(taskset -c 1 "${rt[@]}" "$bin/lfd-plant-probe" --prefix "$prefix" \
        --seconds "$seconds" --plant-pid "$pid" "${notify[@]}" 2>/dev/null)
    printf '%-6s %s\n' "$wait" "$result"
    kill -TERM "$pid"
    wait "$pid"
    grep -h 'stopped at tick' "/tmp/$prefix.log" | sed 's/^/       /'
    rm -f "/tmp/$prefix.log"
done
