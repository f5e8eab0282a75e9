#!/usr/bin/env bash
# Latency benchmark of the real processes (targets in BENCHMARKS.md): for each daemon wait
# strategy it runs lfd-plant + lfdd holding (no client) for N seconds, stops them with SIGTERM
# and collects the daemon's final stats.json, the plant's own step timing and the CPU use of
# each process; cyclictest (rt-tests) runs alone before each run, in the same invocation (A B A
# B), as the machine's wake-up latency floor beside it, and every window records the host's
# steal time on the daemon's CPU. Prints a Markdown table with lfdd ÷ floor ratios and, with
# --write FILE, puts it
# into FILE between the markers <!-- bench-latency:begin --> and <!-- bench-latency:end -->.
#
#   scripts/bench-latency.sh [--seconds N] [--runs "sleep hybrid spin"] [--write BENCHMARKS.md]
#                            [--out-dir DIR] [--build] [--no-cyclictest] [--spin-fifo]
#                            [--spin-window-us US] [--idle-poll]
#
# Runs (daemon on CPU 1, plant on CPU 0, both mlockall'ed):
# (100 µs is the default hybrid window; --spin-window-us changes both sides' windows.)
#   sleep   daemon `sleep`            SCHED_FIFO 80 | plant `hybrid` 100 µs SCHED_FIFO 80
#   hybrid  daemon `hybrid` 100 µs    SCHED_FIFO 80 | plant `hybrid` 100 µs SCHED_FIFO 80
#   spin    daemon `spin`             SCHED_OTHER   | plant `spin`          SCHED_OTHER
#   event   (only when named in --runs) daemon `sleep` FIFO 80 | plant `sleep` FIFO 80: the
#           plant blocks on the `command_event` listener and lfdd's notify wakes it
#   <run>-norec  the same as <run> with lfdd's replay log off ([daemon] replay_log_max_mb = 0);
#           name runs more than once to interleave them, e.g. --runs "hybrid hybrid-norec hybrid
#           hybrid-norec" measures what recording costs the loop, A B A B in one invocation
#   spin-fifo (only with --spin-fifo) daemon `spin` SCHED_FIFO 80 with kernel RT throttling
#           off (sched_rt_runtime_us = -1, restored on exit) | plant `hybrid` 100 µs FIFO 80.
# A thread that never sleeps under SCHED_FIFO is suspended by the kernel for 50 ms of every
# second (sched_rt_runtime_us = 950000), hence SCHED_OTHER for the plain spin run. Two FIFO
# spinners with throttling off would starve this very script on a 2-core machine, so
# spin-fifo keeps the plant sleeping between commands.
#
# --idle-poll starts one SCHED_IDLE busy loop per CPU for the whole benchmark (cyclictest
# included): it runs only when nothing else wants the CPU, so the guest never halts its vCPU
# (the effect of booting with idle=poll). On this KVM guest waking a halted vCPU is what
# makes sleeping wake-ups late; the option measures that.
#
# Histograms are reset (lfdctl stats --reset) once the daemon holds and after a 1 s warm-up,
# so they and the CPU figures cover the same N seconds (plus the controlled stop after SIGTERM, which is a few ticks at rest).
set -euo pipefail

seconds=60
runs="sleep hybrid spin"
write_file=""
out_dir=""
build=0
cyclictest_on=1
spin_fifo=0
daemon_cpu=1
plant_cpu=0
warmup_s=1
window_us=100
idle_poll=0

usage() { awk 'NR > 1 && /^#/ { sub(/^# ?/, ""); print; next } NR > 1 { exit }' "$0"; }
while [[ $# -gt 0 ]]; do
    case "$1" in
        --seconds) seconds="$2"; shift 2 ;;
        --runs) runs="$2"; shift 2 ;;
        --write) write_file="$2"; shift 2 ;;
        --out-dir) out_dir="$2"; shift 2 ;;
        --build) build=1; shift ;;
        --no-cyclictest) cyclictest_on=0; shift ;;
        --spin-fifo) spin_fifo=1; shift ;;
        --spin-window-us) window_us="$2"; shift 2 ;;
        --idle-poll) idle_poll=1; shift ;;
        -h|--help) usage; exit 0 ;;
        *) echo "bench-latency: unknown argument '$1' (see --help)" >&2; exit 2 ;;
    esac
done
[[ "$seconds" =~ ^[0-9]+$ && "$seconds" -ge 2 ]] || { echo "bench-latency: --seconds must be an integer >= 2" >&2; exit 2; }
[[ "$window_us" =~ ^[0-9]+$ && "$window_us" -ge 1 && "$window_us" -lt 1000 ]] || { echo "bench-latency: --spin-window-us must be an integer in 1..999" >&2; exit 2; }
if [[ $spin_fifo -eq 1 && " $runs " != *" spin-fifo"* ]]; then runs="$runs spin-fifo"; fi
for r in $runs; do
    case "${r%-norec}" in sleep|hybrid|spin|spin-fifo|event) ;; *) echo "bench-latency: unknown run '$r' (sleep hybrid spin spin-fifo event, each optionally -norec)" >&2; exit 2 ;; esac
done
command -v jq >/dev/null || { echo "bench-latency: needs jq" >&2; exit 2; }

root="$(cd "$(dirname "$0")/.." && pwd)"
bin="$root/target/release"
if [[ $build -eq 1 || ! -x "$bin/lfdd" || ! -x "$bin/lfd-plant" || ! -x "$bin/lfdctl" ]]; then
    (cd "$root" && cargo build --release --workspace --bins)
fi
[[ -z "$out_dir" ]] && out_dir="/tmp/lfd-bench-latency-$(date -u +%Y%m%dT%H%M%SZ)"
mkdir -p "$out_dir"
echo "bench-latency: results in $out_dir" >&2

# ---- clean-up: processes we started, and the RT throttling setting ----
rt_runtime_file=/proc/sys/kernel/sched_rt_runtime_us
rt_runtime_saved="$(cat "$rt_runtime_file" 2>/dev/null || echo unknown)"
started_pids=()
cleanup() {
    local pid
    for pid in "${started_pids[@]}"; do
        if kill -0 "$pid" 2>/dev/null; then kill -TERM "$pid" 2>/dev/null || true; fi
    done
    sleep 0.5
    for pid in "${started_pids[@]}"; do
        if kill -0 "$pid" 2>/dev/null; then kill -KILL "$pid" 2>/dev/null || true; fi
    done
    if [[ "$rt_runtime_saved" != unknown && "$(cat "$rt_runtime_file")" != "$rt_runtime_saved" ]]; then
        echo "$rt_runtime_saved" > "$rt_runtime_file" || echo "bench-latency: could not restore $rt_runtime_file to $rt_runtime_saved" >&2
    fi
}
trap cleanup EXIT
trap 'exit 130' INT TERM

if [[ $idle_poll -eq 1 ]]; then
    command -v chrt >/dev/null && command -v taskset >/dev/null || { echo "bench-latency: --idle-poll needs chrt and taskset (util-linux)" >&2; exit 2; }
    for cpu in "$plant_cpu" "$daemon_cpu"; do
        chrt -i 0 taskset -c "$cpu" sh -c 'while :; do :; done' &
        started_pids+=("$!")
    done
fi

clk_tck="$(getconf CLK_TCK)"
# utime + stime of every thread of a process, in clock ticks.
cpu_ticks() { awk '{ sub(/^.*\) /, ""); print $12 + $13 }' "/proc/$1/stat"; }
now_ns() { date +%s%N; }
loadavg() { cut -d' ' -f1-3 /proc/loadavg; }
# What else ran: compilers, other lfd processes (e.g. other people's end-to-end tests) and
# other user-space SCHED_FIFO threads (kernel threads excluded).
busy_others() {
    local rustc lfd fifo
    rustc=$(pgrep -c -x rustc || true)
    lfd=$(pgrep -c '^lfd' || true)
    fifo=$(ps -eLo cls=,rtprio=,comm= | awk '$1 == "FF" && $3 !~ /^(migration|watchdog|irq|rcu|ksoftirqd|cpuhp|idle_inject)/' | wc -l)
    echo "${rustc:-0} rustc, ${lfd:-0} lfd*, $fifo FIFO thr"
}
us() { awk -v ns="$1" 'BEGIN { printf "%.1f", ns / 1000 }'; }

# ---- host steal time: what the hypervisor took from this guest over a window ----
# Jiffies (total, steal) of /proc/stat's line for CPU $1 ("" = all CPUs).
cpu_jiffies() {
    awk -v want="cpu$1" '$1 == want { t = 0; for (i = 2; i <= 9; i++) t += $i; print t, $9; exit }' /proc/stat
}
# Steal as a percentage of the window between two cpu_jiffies snapshots.
steal_pct() { # "total0 steal0" "total1 steal1"
    awk -v a="$1" -v b="$2" 'BEGIN { split(a, x, " "); split(b, y, " "); d = y[1] - x[1];
        printf "%.2f", (d > 0 ? 100 * (y[2] - x[2]) / d : 0) }'
}

# ---- cyclictest: the machine's wake-up latency at SCHED_FIFO 80, 1 ms, pinned like lfdd ----
# Run before every lfdd run (A B A B), so each run has a floor measured beside it. Prints
# "samples p50 p99 p99.9 max over_1ms steal_pct" (µs; over_1ms = samples later than one
# period, the floor of lfdd's deadline misses).
cyclictest_window() { # index
    local dir="$out_dir/cyclictest-$1" j0 j1
    mkdir -p "$dir"
    j0="$(cpu_jiffies "$daemon_cpu")"
    cyclictest -m -p 80 -i 1000 -t 1 -a "$daemon_cpu" -l $((seconds * 1000)) -q -h 20000 \
        > "$dir/cyclictest.txt" 2> "$dir/cyclictest.err"
    j1="$(cpu_jiffies "$daemon_cpu")"
    # Percentiles from the 1 µs histogram; overflows (> 20 ms) count at the reported max.
    awk -v steal="$(steal_pct "$j0" "$j1")" '
        /^# Max Latencies:/ { max = $4 + 0 }
        /^# Histogram Overflows:/ { over = $4 + 0 }
        /^[0-9]+[ \t]+[0-9]+/ { bin[n] = $1 + 0; cnt[n] = $2 + 0; total += $2; if ($1 + 0 > 1000) late += $2; n++ }
        END {
            total += over; late += over
            split("0.5 0.99 0.999", ps, " ")
            for (k = 1; k <= 3; k++) {
                want = ps[k] * total; acc = 0; v[k] = max
                for (i = 0; i < n; i++) { acc += cnt[i]; if (acc >= want) { v[k] = bin[i]; break } }
            }
            printf "%d %d %d %d %d %d %s\n", total, v[1], v[2], v[3], max, late, steal
        }' "$dir/cyclictest.txt" | tee "$dir/summary"
}
have_cyclictest=0
if [[ $cyclictest_on -eq 1 ]]; then
    if command -v cyclictest >/dev/null; then
        have_cyclictest=1
    else
        echo "bench-latency: cyclictest not installed (apt-get install rt-tests); no floor" >&2
    fi
fi

# ---- one run of plant + daemon ----
write_config() { # run cfg_file state_dir
    local run="${1%-norec}" cfg="$2" state="$3" replay_mb=256
    local d_wait d_prio p_wait p_prio
    [[ "$1" == *-norec ]] && replay_mb=0
    case "$run" in
        sleep) d_wait=sleep; d_prio=80; p_wait=hybrid; p_prio=80 ;;
        hybrid) d_wait=hybrid; d_prio=80; p_wait=hybrid; p_prio=80 ;;
        spin) d_wait=spin; d_prio=0; p_wait=spin; p_prio=0 ;;
        spin-fifo) d_wait=spin; d_prio=80; p_wait=hybrid; p_prio=80 ;;
        event) d_wait=sleep; d_prio=80; p_wait=sleep; p_prio=80 ;;
    esac
    cat > "$cfg" <<EOF
# bench-latency run '$run' (generated)
[daemon]
state_dir = "$state"
replay_log_max_mb = $replay_mb

[daemon.wait]
strategy = "$d_wait"
spin_window_us = $window_us

[daemon.realtime]
cpu = $daemon_cpu
priority = $d_prio
lock_memory = true

[plant_process.wait]
strategy = "$p_wait"
spin_window_us = $window_us

[plant_process.realtime]
cpu = $plant_cpu
priority = $p_prio
lock_memory = true
EOF
    sched_desc="daemon ${d_wait}$([[ $d_wait == hybrid ]] && echo " $window_us µs") $([[ $d_prio -gt 0 ]] && echo "FIFO $d_prio" || echo OTHER), plant $([[ $p_wait == sleep ]] && echo event || echo "$p_wait")$([[ $p_wait == hybrid ]] && echo " $window_us µs") $([[ $p_prio -gt 0 ]] && echo "FIFO $p_prio" || echo OTHER), replay log $([[ $replay_mb -gt 0 ]] && echo on || echo off)"
}

wait_for() { # timeout_s command...
    local deadline=$((SECONDS + $1)); shift
    until "$@" >/dev/null 2>&1; do
        [[ $SECONDS -ge $deadline ]] && return 1
        sleep 0.1
    done
}

rows=()
ratios=()
run_index=0
for run in $runs; do
    run_index=$((run_index + 1))
    rdir="$out_dir/$run_index-$run"
    mkdir -p "$rdir"
    prefix="lfdbench_$$_${run_index}_${run//-/_}"
    write_config "$run" "$rdir/config.toml" "$rdir/state"
    if [[ "${run%-norec}" == spin-fifo ]]; then
        echo -1 > "$rt_runtime_file"
    fi
    cyc=""
    if [[ $have_cyclictest -eq 1 ]]; then
        echo "bench-latency: cyclictest ${seconds} s on CPU $daemon_cpu before run '$run' (load $(loadavg))" >&2
        cyc_load="$(loadavg)"
        cyc="$(cyclictest_window "$run_index")"
        read -r cyc_n cyc_p50 cyc_p99 cyc_p999 cyc_max cyc_late cyc_steal <<< "$cyc"
        rows+=("| cyclictest (floor of the next row) | \`cyclictest -m -p 80 -i 1000 -t 1 -a $daemon_cpu -l $((seconds * 1000)) -q -h 20000\` ($cyc_n samples, $cyc_late later than 1 ms) | $cyc_p50 | $cyc_p99 | $cyc_p999 | $cyc_max | | | | | | | | $cyc_late | | | $cyc_n | | | $cyc_steal | $cyc_load → $(loadavg) |")
    fi
    load_before="$(loadavg)"; others_before="$(busy_others)"
    echo "bench-latency: run '$run' ($sched_desc), ${seconds} s, load $load_before" >&2
    "$bin/lfd-plant" --config "$rdir/config.toml" --prefix "$prefix" > "$rdir/plant.log" 2>&1 &
    plant_pid=$!; started_pids+=("$plant_pid")
    wait_for 10 grep -q "serving" "$rdir/plant.log" || { echo "bench-latency: lfd-plant did not start:" >&2; cat "$rdir/plant.log" >&2; exit 1; }
    "$bin/lfdd" --config "$rdir/config.toml" --prefix "$prefix" > "$rdir/lfdd.log" 2>&1 &
    daemon_pid=$!; started_pids+=("$daemon_pid")
    holding() { "$bin/lfdctl" --prefix "$prefix" status --json | jq -e '.state == "holding"'; }
    wait_for 15 holding || { echo "bench-latency: lfdd did not reach holding:" >&2; cat "$rdir/lfdd.log" >&2; exit 1; }
    sleep "$warmup_s"
    "$bin/lfdctl" --prefix "$prefix" stats --reset --json > "$rdir/warmup-stats.json"
    t0=$(now_ns); d0=$(cpu_ticks "$daemon_pid"); p0=$(cpu_ticks "$plant_pid"); j0="$(cpu_jiffies "$daemon_cpu")"
    sleep "$seconds"
    t1=$(now_ns); d1=$(cpu_ticks "$daemon_pid"); p1=$(cpu_ticks "$plant_pid"); j1="$(cpu_jiffies "$daemon_cpu")"
    run_steal="$(steal_pct "$j0" "$j1")"
    load_after="$(loadavg)"
    kill -TERM "$daemon_pid"; wait "$daemon_pid" || echo "bench-latency: lfdd exited with $?" >&2
    kill -TERM "$plant_pid"; wait "$plant_pid" || echo "bench-latency: lfd-plant exited with $?" >&2
    others_after="$(busy_others)" # after ours have exited, so they are not counted
    if [[ "${run%-norec}" == spin-fifo ]]; then echo "$rt_runtime_saved" > "$rt_runtime_file"; fi
    wall_s=$(awk -v a="$t0" -v b="$t1" 'BEGIN { print (b - a) / 1e9 }')
    d_cpu=$(awk -v a="$d0" -v b="$d1" -v hz="$clk_tck" -v w="$wall_s" 'BEGIN { printf "%.1f", 100 * (b - a) / hz / w }')
    p_cpu=$(awk -v a="$p0" -v b="$p1" -v hz="$clk_tck" -v w="$wall_s" 'BEGIN { printf "%.1f", 100 * (b - a) / hz / w }')
    stats="$rdir/state/$prefix/stats.json"
    [[ -f "$stats" ]] || { echo "bench-latency: no $stats" >&2; exit 1; }
    cp "$stats" "$rdir/stats.json"
    h() { jq -r ".histograms.$1.$2" "$stats"; }
    c() { jq -r ".$1" "$stats"; }
    # The plant's own figure: command received -> answer published (its step), from its exit line.
    step=$(sed -n 's/.*command received → answer: p50 \([0-9]*\) p99 \([0-9]*\) max \([0-9]*\) ns.*/\1 \2 \3/p' "$rdir/plant.log")
    read -r step_p50 step_p99 step_max <<< "${step:-0 0 0}"
    # ... and daemon's send stamp -> plant's answer published (forward path + step).
    fwd=$(sed -n 's/.*command sent → state published: p50 \([0-9]*\) p99 \([0-9]*\) p99.9 [0-9]* max \([0-9]*\) ns.*/\1 \2 \3/p' "$rdir/plant.log")
    read -r fwd_p50 fwd_p99 fwd_max <<< "${fwd:-0 0 0}"
    row="| $run | $sched_desc | $(us "$(h wake_error_ns p50)") | $(us "$(h wake_error_ns p99)") | $(us "$(h wake_error_ns p999)") | $(us "$(h wake_error_ns max)") | $(us "$(h plant_rtt_ns p50)") | $(us "$(h plant_rtt_ns p99)") | $(us "$(h plant_rtt_ns p999)") | $(us "$(h compute_ns p50)") | $(us "$(h compute_ns p99)") | $(us "$fwd_p50") / $(us "$fwd_p99") | $(us "$step_p50") / $(us "$step_p99") | $(c deadline_misses) | $(c overruns) | $(c plant_late) | $(h wake_error_ns count) | $d_cpu | $p_cpu | $run_steal | $load_before → $load_after ($others_before → $others_after) |"
    rows+=("$row")
    echo "$row" >&2
    if [[ -n "$cyc" ]]; then
        ratio() { awk -v a="$1" -v b="$2" 'BEGIN { if (b > 0) printf "%.2f", a / b; else print "–" }'; }
        w99=$(us "$(h wake_error_ns p99)"); w999=$(us "$(h wake_error_ns p999)"); wmax=$(us "$(h wake_error_ns max)")
        ratios+=("| $run | $(ratio "$w99" "$cyc_p99") | $(ratio "$w999" "$cyc_p999") | $(ratio "$wmax" "$cyc_max") | $(c deadline_misses) vs $cyc_late | $run_steal / $cyc_steal |")
    fi
    jq -n --arg run "$run" --arg sched "$sched_desc" --argjson wall "$wall_s" \
        --argjson dcpu "$d_cpu" --argjson pcpu "$p_cpu" --arg lb "$load_before" --arg la "$load_after" \
        --argjson sp50 "$step_p50" --argjson sp99 "$step_p99" --argjson smax "$step_max" \
        --argjson fp50 "$fwd_p50" --argjson fp99 "$fwd_p99" --argjson fmax "$fwd_max" \
        --slurpfile s "$stats" \
        '{run: $run, sched: $sched, wall_s: $wall, lfdd_cpu_pct: $dcpu, plant_cpu_pct: $pcpu,
          load_before: $lb, load_after: $la, plant_step_ns: {p50: $sp50, p99: $sp99, max: $smax},
          plant_sent_to_published_ns: {p50: $fp50, p99: $fp99, max: $fmax},
          stats: $s[0]}' > "$rdir/summary.json"
done

# ---- the table ----
table="$out_dir/table.md"
{
    echo "Measured $(date -u '+%Y-%m-%d %H:%M UTC') on $(uname -n) ($(nproc) CPUs, $(uname -r)), ${seconds} s per run:"
    echo "\`scripts/bench-latency.sh --seconds $seconds --runs \"$runs\"$([[ $window_us -ne 100 ]] && echo " --spin-window-us $window_us")$([[ $idle_poll -eq 1 ]] && echo " --idle-poll")\`. All times µs."
    echo "Daemon on CPU $daemon_cpu, plant on CPU $plant_cpu, memory locked; holding, no client.$([[ $idle_poll -eq 1 ]] && echo " A SCHED_IDLE busy loop on each CPU kept the vCPUs out of HLT (--idle-poll).")"
    echo
    echo "| run | scheduling | wake p50 | wake p99 | wake p99.9 | wake max | RTT p50 | RTT p99 | RTT p99.9 | compute p50 | compute p99 | sent → plant published p50 / p99 | plant step p50 / p99 | deadline misses | overruns | plant late | ticks measured | lfdd CPU % | plant CPU % | host steal % (daemon CPU) | load avg before → after (what else ran) |"
    echo "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|"
    printf '%s\n' "${rows[@]}"
    echo
    if [[ ${#ratios[@]} -gt 0 ]]; then
        echo "lfdd against the cyclictest window just before it (floor (a) without the companion load):"
        echo
        echo "| run | wake p99 ÷ floor | wake p99.9 ÷ floor | wake max ÷ floor | deadline misses vs floor samples > 1 ms | steal % run / floor |"
        echo "|---|---|---|---|---|---|"
        printf '%s\n' "${ratios[@]}"
        echo
    fi
    echo "wake = tick wake-up error (actual − scheduled); RTT = plant round trip (command sent →"
    echo "state of that tick received); compute = the daemon's tick work (state receive → command"
    echo "published); sent → plant published = the daemon's send stamp → the plant's answer published"
    echo "(forward path + step, the plant's clock = same CLOCK_MONOTONIC); plant step = the plant's"
    echo "command received → answer published. Both from lfd-plant's exit line. CPU % = (utime +"
    echo "stime) over the run / wall time, 100 = one core. cyclictest ran alone before each run (A B A B);"
    echo "host steal % = /proc/stat steal jiffies of the daemon's CPU over the window."
} > "$table"
cat "$table"

if [[ -n "$write_file" ]]; then
    begin='<!-- bench-latency:begin -->'
    end='<!-- bench-latency:end -->'
    [[ -f "$write_file" ]] || touch "$write_file"
    if grep -qF "$begin" "$write_file" && grep -qF "$end" "$write_file"; then
        awk -v b="$begin" -v e="$end" -v t="$table" '
            $0 == b { print; while ((getline line < t) > 0) print line; skip = 1; next }
            $0 == e { skip = 0 }
            !skip { print }' "$write_file" > "$write_file.tmp"
        mv "$write_file.tmp" "$write_file"
    else
        { echo; echo "$begin"; cat "$table"; echo "$end"; } >> "$write_file"
    fi
    echo "bench-latency: table written to $write_file" >&2
fi
