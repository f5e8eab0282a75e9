#!/usr/bin/env bash
# Latency benchmark of the real processes (targets in BENCHMARKS.md): for each daemon wait
# strategy it runs lfd-plant + lfdd holding (no client) for N seconds, stops them with SIGTERM
# and collects the daemon's final stats.json, the plant's own step timing and the CPU use of
# each process. Before each lfdd run, in the same invocation (A B A B), it measures the floors
# of that run's configuration, each for the same N seconds:
#   (a)  cyclictest alone on the daemon's CPU (SCHED_FIFO 80, 1 ms, mlockall);
#   (a') cyclictest on the daemon's CPU while the companion load of the run runs: the run's
#        lfd-plant (its own config) on the plant's CPU, driven at 1 kHz by
#        `lfd-echo-probe loop --hold-torque` pinned to the plant's CPU at SCHED_FIFO 90 with
#        the `sleep` wait and no answer polling: it sends one real command (gravity + PD hold,
#        for the newest state's tick) per fresh state, so the plant waits, steps and answers as
#        in the run while nothing but cyclictest runs on the daemon's CPU. Above the plant's
#        priority and sleeping, because below it the plant's spin window would hold the
#        driver off the CPU until the window ends (the commands would come 600 µs late);
#   (b)  the bare iceoryx2 echo pair, `lfd-echo-probe pair`: lfdd's scheduling, wait and
#        answer polling against lfd-plant's command wait on the same CPUs, the same messages,
#        no controller and no plant step;
# then lfdd. Every window records the host's steal time on the daemon's CPU. Prints a Markdown
# table and lfdd ÷ floor ratios (the sleep's wake-up p99, p99.9, max against (a), (a') and
# (b); the plant round trip p99 against (b)'s; deadline misses against each floor's samples
# later than one period) and, with --write FILE, puts them into FILE between the markers
# <!-- bench-latency:begin --> and <!-- bench-latency:end -->.
#
# Two wake-up measures, kept apart: the sleep's wake-up error (`sleep_wake_error_ns`: how late
# clock_nanosleep returned against the time it asked for — the deadline with `sleep`, the
# deadline − the spin window with `hybrid`; none with `spin`), the quantity cyclictest
# measures and the one compared with it; and the tick's start error (`wake_error_ns`: the
# tick's start − its deadline, after a hybrid wait's spin), shown beside it.
#
#   scripts/bench-latency.sh [--seconds N] [--runs "sleep hybrid spin"] [--write BENCHMARKS.md]
#                            [--out-dir DIR] [--build] [--no-cyclictest] [--no-echo]
#                            [--spin-fifo] [--spin-window-us US] [--idle-poll]
#                            [--profile release|debug]
#
# Binaries: $CARGO_TARGET_DIR/<profile> (default target/release), built with --build or when
# missing. cyclictest comes from Debian's rt-tests: installed with apt-get when missing and
# running as root; otherwise (or with --no-cyclictest) floors (a) and (a') are skipped, with a
# note. --no-echo skips floor (b).
#
# Runs (daemon on CPU 1, plant on CPU 0, both mlockall'ed):
# (100 µs is the default hybrid window; --spin-window-us changes both sides' windows.)
#   sleep   daemon `sleep`            SCHED_FIFO 80 | plant `hybrid` 100 µs SCHED_FIFO 80
#   hybrid  daemon `hybrid` 100 µs    SCHED_FIFO 80 | plant `hybrid` 100 µs SCHED_FIFO 80
#   hybrid-warm  as hybrid with [daemon] warm_tick = true: a dry run of the controller in the
#           spin window; name both to alternate them, e.g. --runs "hybrid hybrid-warm hybrid
#           hybrid-warm"
#   spin    daemon `spin`             SCHED_OTHER   | plant `spin`          SCHED_OTHER
#   event   (only when named in --runs) daemon `sleep` FIFO 80 | plant `sleep` FIFO 80: the
#           plant blocks on the `command_event` listener and lfdd's notify wakes it
#   <run>-norec  the same as <run> with lfdd's replay log off ([daemon] replay_log_max_mb = 0);
#           name runs more than once to interleave them, e.g. --runs "hybrid hybrid-norec hybrid
#           hybrid-norec" measures what recording costs the loop, A B A B in one invocation
#   <run>-fox  the same as <run> with `lfd-foxglove record` (what `lfdctl record` runs: default
#           200 Hz, not pinned, default niceness) subscribed to the telemetry over the whole window;
#           --runs "hybrid hybrid-fox hybrid hybrid-fox" measures what a Foxglove recording costs
#   spin-fifo (only with --spin-fifo) daemon `spin` SCHED_FIFO 80 with kernel RT throttling
#           off (sched_rt_runtime_us = -1, restored on exit) | plant `hybrid` 100 µs FIFO 80.
# A thread that never sleeps under SCHED_FIFO is suspended by the kernel for 50 ms of every
# second (sched_rt_runtime_us = 950000), hence SCHED_OTHER for the plain spin run. Two FIFO
# spinners with throttling off would starve this very script on a 2-core machine, so
# spin-fifo keeps the plant sleeping between commands.
#
# --idle-poll starts one SCHED_IDLE busy loop per CPU for the whole benchmark (the floors
# included): it runs only when nothing else wants the CPU, so the guest never halts its vCPU
# (the effect of booting with idle=poll). On this KVM guest waking a halted vCPU is what
# makes sleeping wake-ups late; the option measures that.
#
# Histograms are reset (lfdctl stats --reset) once the daemon holds and after a 1 s warm-up,
# so they and the CPU figures cover the same N seconds (plus the controlled stop after SIGTERM, which is a few ticks at rest).
# The echo pair and the companion driver skip the same 1 s warm-up.
set -euo pipefail

seconds=60
runs="sleep hybrid spin"
write_file=""
out_dir=""
build=0
cyclictest_on=1
echo_on=1
spin_fifo=0
daemon_cpu=1
plant_cpu=0
warmup_s=1
window_us=100
idle_poll=0
profile=release

usage() { awk 'NR > 1 && /^#/ { sub(/^# ?/, ""); print; next } NR > 1 { exit }' "$0"; }
while [[ $# -gt 0 ]]; do
    case "$1" in
        --seconds) seconds="$2"; shift 2 ;;
        --runs) runs="$2"; shift 2 ;;
        --write) write_file="$2"; shift 2 ;;
        --out-dir) out_dir="$2"; shift 2 ;;
        --build) build=1; shift ;;
        --no-cyclictest) cyclictest_on=0; shift ;;
        --no-echo) echo_on=0; shift ;;
        --spin-fifo) spin_fifo=1; shift ;;
        --spin-window-us) window_us="$2"; shift 2 ;;
        --idle-poll) idle_poll=1; shift ;;
        --profile) profile="$2"; shift 2 ;;
        -h|--help) usage; exit 0 ;;
        *) echo "bench-latency: unknown argument '$1' (see --help)" >&2; exit 2 ;;
    esac
done
[[ "$seconds" =~ ^[0-9]+$ && "$seconds" -ge 2 ]] || { echo "bench-latency: --seconds must be an integer >= 2" >&2; exit 2; }
[[ "$window_us" =~ ^[0-9]+$ && "$window_us" -ge 1 && "$window_us" -lt 1000 ]] || { echo "bench-latency: --spin-window-us must be an integer in 1..999" >&2; exit 2; }
# A run's name without its -norec / -fox suffixes.
base_run() { local r="${1%-fox}"; r="${r%-norec}"; echo "${r%-fox}"; }
want_fox=0
case "$profile" in release|debug) ;; *) echo "bench-latency: --profile must be release or debug, not '$profile'" >&2; exit 2 ;; esac
if [[ $spin_fifo -eq 1 && " $runs " != *" spin-fifo"* ]]; then runs="$runs spin-fifo"; fi
for r in $runs; do
    case "$(base_run "$r")" in sleep|hybrid|hybrid-warm|spin|spin-fifo|event) ;; *) echo "bench-latency: unknown run '$r' (sleep hybrid hybrid-warm spin spin-fifo event, each optionally -norec and/or -fox)" >&2; exit 2 ;; esac
    [[ "$r" == *-fox* ]] && want_fox=1
done
command -v jq >/dev/null || { echo "bench-latency: needs jq" >&2; exit 2; }

root="$(cd "$(dirname "$0")/.." && pwd)"
bin="${CARGO_TARGET_DIR:-$root/target}/$profile"
packages=(-p lfd-daemon -p lfd-plant -p lfd-tools -p lfd-echo-probe)
[[ $want_fox -eq 1 ]] && packages+=(-p lfd-foxglove)
if [[ $build -eq 1 || ! -x "$bin/lfdd" || ! -x "$bin/lfd-plant" || ! -x "$bin/lfdctl" || ! -x "$bin/lfd-echo-probe" || ( $want_fox -eq 1 && ! -x "$bin/lfd-foxglove" ) ]]; then
    profile_flag=(--release); [[ "$profile" == debug ]] && profile_flag=()
    (cd "$root" && cargo build "${profile_flag[@]}" "${packages[@]}")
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
cyc_note=""
if [[ $cyclictest_on -eq 1 ]]; then
    if ! command -v cyclictest >/dev/null; then
        if [[ "$(id -u)" -eq 0 ]] && command -v apt-get >/dev/null; then
            echo "bench-latency: cyclictest missing; apt-get install -y rt-tests" >&2
            apt-get install -y rt-tests >&2 || { apt-get update >&2 && apt-get install -y rt-tests >&2; } || true
        else
            echo "bench-latency: cyclictest missing and not root: install Debian's rt-tests (sudo apt-get install rt-tests) for floors (a) and (a')" >&2
        fi
    fi
    if command -v cyclictest >/dev/null; then
        have_cyclictest=1
    else
        cyc_note="cyclictest (rt-tests) was not available: floors (a) and (a') skipped."
        echo "bench-latency: $cyc_note" >&2
    fi
else
    cyc_note="--no-cyclictest: floors (a) and (a') skipped."
fi
[[ $echo_on -eq 0 ]] && cyc_note="$cyc_note --no-echo: floor (b) skipped."

# ---- one run of plant + daemon ----
write_config() { # run cfg_file state_dir
    local run; run="$(base_run "$1")"
    local cfg="$2" state="$3" replay_mb=256 warm=false
    local d_wait d_prio p_wait p_prio
    [[ "$1" == *-norec* ]] && replay_mb=0
    case "$run" in
        sleep) d_wait=sleep; d_prio=80; p_wait=hybrid; p_prio=80 ;;
        hybrid) d_wait=hybrid; d_prio=80; p_wait=hybrid; p_prio=80 ;;
        hybrid-warm) d_wait=hybrid; d_prio=80; p_wait=hybrid; p_prio=80; warm=true ;;
        spin) d_wait=spin; d_prio=0; p_wait=spin; p_prio=0 ;;
        spin-fifo) d_wait=spin; d_prio=80; p_wait=hybrid; p_prio=80 ;;
        event) d_wait=sleep; d_prio=80; p_wait=sleep; p_prio=80 ;;
    esac
    cat > "$cfg" <<EOF
# bench-latency run '$run' (generated)
[daemon]
state_dir = "$state"
replay_log_max_mb = $replay_mb
warm_tick = $warm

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
    sched_desc="daemon ${d_wait}$([[ $d_wait == hybrid ]] && echo " $window_us µs")$([[ $warm == true ]] && echo " + warm tick") $([[ $d_prio -gt 0 ]] && echo "FIFO $d_prio" || echo OTHER), plant $([[ $p_wait == sleep ]] && echo event || echo "$p_wait")$([[ $p_wait == hybrid ]] && echo " $window_us µs") $([[ $p_prio -gt 0 ]] && echo "FIFO $p_prio" || echo OTHER), replay log $([[ $replay_mb -gt 0 ]] && echo on || echo off)"
}

wait_for() { # timeout_s command...
    local deadline=$((SECONDS + $1)); shift
    until "$@" >/dev/null 2>&1; do
        [[ $SECONDS -ge $deadline ]] && return 1
        sleep 0.1
    done
}

# Stops one process we started (SIGTERM, then waits for it); never fails the script.
stop_pid() { # pid name
    kill -TERM "$1" 2>/dev/null || true
    wait "$1" || echo "bench-latency: $2 exited with $?" >&2
}

# ---- floor (a'): cyclictest while the run's lfd-plant is driven on the plant's CPU ----
# Prints cyclictest_window's line followed by "commands plant_steps".
companion_window() { # index cfg prefix
    local dir="$out_dir/companion-$1" cfg="$2" prefix="$3" plant_pid driver_pid line steps
    mkdir -p "$dir"
    "$bin/lfd-plant" --config "$cfg" --prefix "$prefix" > "$dir/plant.log" 2>&1 &
    plant_pid=$!; started_pids+=("$plant_pid")
    wait_for 10 grep -q "serving" "$dir/plant.log" || { echo "bench-latency: lfd-plant (companion) did not start:" >&2; cat "$dir/plant.log" >&2; exit 1; }
    "$bin/lfd-echo-probe" --config "$cfg" --json "$dir/driver.json" loop --prefix "$prefix" \
        --seconds $((seconds + 30)) --warmup-s 0 --cpu "$plant_cpu" --priority 90 \
        --wait sleep --answer-wait-us 0 --hold-torque > "$dir/driver.log" 2>&1 &
    driver_pid=$!; started_pids+=("$driver_pid")
    sleep "$warmup_s"
    line="$(cyclictest_window "$1-loaded")"
    stop_pid "$driver_pid" "the companion driver"
    stop_pid "$plant_pid" "lfd-plant (companion)"
    steps=$(sed -n 's/.*after \([0-9]*\) steps.*/\1/p' "$dir/plant.log")
    echo "$line $(jq -r '.commands' "$dir/driver.json" 2>/dev/null || echo 0) ${steps:-0}"
}

# ---- floor (b): the bare iceoryx2 echo pair with the run's scheduling and waits ----
# Prints "sleep_p50 sleep_p99 sleep_p999 sleep_max sleep_count start_p99 start_max rtt_p50 rtt_p99 rtt_p999
# compute_p50 compute_p99 misses overruns missing ticks wake_over_period steal" (ns for the
# times; sleep_* = the sleep's wake-up error, start_* = the tick's start error).
echo_window() { # index cfg
    local dir="$out_dir/echo-$1" j0 j1 steal
    mkdir -p "$dir"
    j0="$(cpu_jiffies "$daemon_cpu")"
    "$bin/lfd-echo-probe" --config "$2" --json "$dir/pair.json" pair --seconds "$seconds" \
        --warmup-s "$warmup_s" > "$dir/pair.log" 2>&1 || { echo "bench-latency: the echo pair failed:" >&2; cat "$dir/pair.log" >&2; exit 1; }
    j1="$(cpu_jiffies "$daemon_cpu")"
    steal="$(steal_pct "$j0" "$j1")"
    jq -r --arg steal "$steal" '.loop as $l | $l.histograms as $h |
        [$h.sleep_wake_error_ns.p50, $h.sleep_wake_error_ns.p99, $h.sleep_wake_error_ns.p999,
         $h.sleep_wake_error_ns.max, $h.sleep_wake_error_ns.count, $h.wake_error_ns.p99,
         $h.wake_error_ns.max,
         $h.plant_rtt_ns.p50, $h.plant_rtt_ns.p99, $h.plant_rtt_ns.p999,
         $h.compute_ns.p50, $h.compute_ns.p99,
         $l.deadline_misses, $l.overruns, $l.answers_missing, $l.ticks, $l.wake_over_period, $steal]
        | map(tostring) | join(" ")' "$dir/pair.json"
}

ratio() { awk -v a="$1" -v b="$2" 'BEGIN { if (a != "–" && b != "–" && b > 0) printf "%.2f", a / b; else print "–" }'; }
# A sleep wake-up of the echo pair in µs, – when its loop never slept (count 0 gives 0 ns).
sleep_us() { if [[ "${e_wcount:-1}" -gt 0 ]]; then us "$1"; else echo "–"; fi; }

rows=()
ratios=()
run_index=0
for run in $runs; do
    run_index=$((run_index + 1))
    rdir="$out_dir/$run_index-$run"
    mkdir -p "$rdir"
    prefix="lfdbench_$$_${run_index}_${run//-/_}"
    write_config "$run" "$rdir/config.toml" "$rdir/state"
    if [[ "$(base_run "$run")" == spin-fifo ]]; then
        echo -1 > "$rt_runtime_file"
    fi
    cyc=""; cmp=""; ech=""
    if [[ $have_cyclictest -eq 1 ]]; then
        echo "bench-latency: cyclictest ${seconds} s on CPU $daemon_cpu before run '$run' (load $(loadavg))" >&2
        cyc_load="$(loadavg)"
        cyc="$(cyclictest_window "$run_index-alone")"
        read -r cyc_n cyc_p50 cyc_p99 cyc_p999 cyc_max cyc_late cyc_steal <<< "$cyc"
        rows+=("| (a) cyclictest alone | \`cyclictest -m -p 80 -i 1000 -t 1 -a $daemon_cpu -l $((seconds * 1000)) -q -h 20000\` ($cyc_n samples, $cyc_late later than 1 ms) | $cyc_p50 | $cyc_p99 | $cyc_p999 | $cyc_max | | | | | | | | | | $cyc_late | | | $cyc_n | | | $cyc_steal | $cyc_load → $(loadavg) |")
        echo "bench-latency: cyclictest ${seconds} s on CPU $daemon_cpu with the companion load of '$run' (load $(loadavg))" >&2
        cmp_load="$(loadavg)"
        # Not in a $(…) subshell: the processes it starts stay in started_pids for clean-up.
        companion_window "$run_index" "$rdir/config.toml" "${prefix}_cmp" > "$rdir/companion.summary"
        cmp="$(cat "$rdir/companion.summary")"
        read -r cmp_n cmp_p50 cmp_p99 cmp_p999 cmp_max cmp_late cmp_steal cmp_cmds cmp_steps <<< "$cmp"
        rows+=("| (a') cyclictest + companion | the same, while lfd-plant (CPU $plant_cpu, this run's config) is driven by \`lfd-echo-probe loop --hold-torque\` on CPU $plant_cpu, FIFO 90, sleep ($cmp_cmds commands, $cmp_steps plant steps) | $cmp_p50 | $cmp_p99 | $cmp_p999 | $cmp_max | | | | | | | | | | $cmp_late | | | $cmp_n | | | $cmp_steal | $cmp_load → $(loadavg) |")
    fi
    if [[ $echo_on -eq 1 ]]; then
        echo "bench-latency: echo pair ${seconds} s with the scheduling of '$run' (load $(loadavg))" >&2
        ech_load="$(loadavg)"
        ech="$(echo_window "$run_index" "$rdir/config.toml")"
        read -r e_w50 e_w99 e_w999 e_wmax e_wcount e_s99 e_smax e_r50 e_r99 e_r999 e_c50 e_c99 e_miss e_over e_missing e_ticks e_wlate e_steal <<< "$ech"
        rows+=("| (b) echo pair | \`lfd-echo-probe --config <this run's> pair --seconds $seconds\`: lfdd's wait and polling vs lfd-plant's command wait, no controller, no step ($e_wlate tick starts later than 1 ms) | $(sleep_us "$e_w50") | $(sleep_us "$e_w99") | $(sleep_us "$e_w999") | $(sleep_us "$e_wmax") | $(us "$e_s99") | $(us "$e_smax") | $(us "$e_r50") | $(us "$e_r99") | $(us "$e_r999") | $(us "$e_c50") | $(us "$e_c99") | | | $e_miss | $e_over | $e_missing | $e_ticks | | | $e_steal | $ech_load → $(loadavg) |")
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
    fox_pid=""
    if [[ "$run" == *-fox* ]]; then
        "$bin/lfd-foxglove" --config "$rdir/config.toml" --prefix "$prefix" record --out "$rdir/recording.mcap" > "$rdir/foxglove.log" 2>&1 &
        fox_pid=$!; started_pids+=("$fox_pid")
    fi
    sleep "$warmup_s"
    "$bin/lfdctl" --prefix "$prefix" stats --reset --json > "$rdir/warmup-stats.json"
    t0=$(now_ns); d0=$(cpu_ticks "$daemon_pid"); p0=$(cpu_ticks "$plant_pid"); j0="$(cpu_jiffies "$daemon_cpu")"
    [[ -n "$fox_pid" ]] && f0=$(cpu_ticks "$fox_pid")
    sleep "$seconds"
    t1=$(now_ns); d1=$(cpu_ticks "$daemon_pid"); p1=$(cpu_ticks "$plant_pid"); j1="$(cpu_jiffies "$daemon_cpu")"
    run_steal="$(steal_pct "$j0" "$j1")"
    load_after="$(loadavg)"
    if [[ -n "$fox_pid" ]]; then
        f1=$(cpu_ticks "$fox_pid")
        fox_cpu=$(awk -v a="$f0" -v b="$f1" -v hz="$clk_tck" -v t0="$t0" -v t1="$t1" 'BEGIN { printf "%.1f", 100 * (b - a) / hz / ((t1 - t0) / 1e9) }')
        echo "bench-latency: lfd-foxglove used $fox_cpu % of a core over the window" >&2
        kill -TERM "$fox_pid"; wait "$fox_pid" || echo "bench-latency: lfd-foxglove exited with $?" >&2
        echo "bench-latency: recorder $(tail -n 1 "$rdir/foxglove.log")" >&2
    fi
    kill -TERM "$daemon_pid"; wait "$daemon_pid" || echo "bench-latency: lfdd exited with $?" >&2
    kill -TERM "$plant_pid"; wait "$plant_pid" || echo "bench-latency: lfd-plant exited with $?" >&2
    others_after="$(busy_others)" # after ours have exited, so they are not counted
    if [[ "$(base_run "$run")" == spin-fifo ]]; then echo "$rt_runtime_saved" > "$rt_runtime_file"; fi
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
    # With `spin` (or a hybrid wait that never began before its window) nothing slept: "–".
    sw() { if [[ "$(h sleep_wake_error_ns count)" -gt 0 ]]; then us "$(h sleep_wake_error_ns "$1")"; else echo "–"; fi; }
    row="| $run | $sched_desc | $(sw p50) | $(sw p99) | $(sw p999) | $(sw max) | $(us "$(h wake_error_ns p99)") | $(us "$(h wake_error_ns max)") | $(us "$(h plant_rtt_ns p50)") | $(us "$(h plant_rtt_ns p99)") | $(us "$(h plant_rtt_ns p999)") | $(us "$(h compute_ns p50)") | $(us "$(h compute_ns p99)") | $(us "$fwd_p50") / $(us "$fwd_p99") | $(us "$step_p50") / $(us "$step_p99") | $(c deadline_misses) | $(c overruns) | $(c plant_late) | $(h wake_error_ns count) | $d_cpu | $p_cpu | $run_steal | $load_before → $load_after ($others_before → $others_after) |"
    rows+=("$row")
    echo "$row" >&2
    # lfdd ÷ each floor measured just before it: "a / a' / b", – where a floor was skipped.
    # The sleep's wake-up against cyclictest's (the same quantity); – when nothing slept.
    w99=$(sw p99); w999=$(sw p999); wmax=$(sw max)
    three() { # lfdd_value a a' b(µs)
        local x="–" y="–" z="–"
        [[ -n "$cyc" ]] && x=$(ratio "$1" "$2") && y=$(ratio "$1" "$3")
        [[ -n "$ech" ]] && z=$(ratio "$1" "$4")
        echo "$x / $y / $z"
    }
    rtt_ratio="–"; [[ -n "$ech" ]] && rtt_ratio="$(ratio "$(us "$(h plant_rtt_ns p99)")" "$(us "$e_r99")") ($(us "$(h plant_rtt_ns p99)") vs $(us "$e_r99"))"
    misses="$(c deadline_misses) vs $([[ -n "$cyc" ]] && echo "$cyc_late / $cmp_late" || echo "– / –") / $([[ -n "$ech" ]] && echo "$e_miss" || echo "–")"
    ratios+=("| $run | $(three "$w99" "${cyc_p99:-0}" "${cmp_p99:-0}" "$(sleep_us "${e_w99:-0}")") | $(three "$w999" "${cyc_p999:-0}" "${cmp_p999:-0}" "$(sleep_us "${e_w999:-0}")") | $(three "$wmax" "${cyc_max:-0}" "${cmp_max:-0}" "$(sleep_us "${e_wmax:-0}")") | $rtt_ratio | $misses | $run_steal vs $([[ -n "$cyc" ]] && echo "$cyc_steal / $cmp_steal" || echo "– / –") / $([[ -n "$ech" ]] && echo "$e_steal" || echo "–") |")
    jq -n --arg run "$run" --arg sched "$sched_desc" --argjson wall "$wall_s" \
        --argjson dcpu "$d_cpu" --argjson pcpu "$p_cpu" --arg lb "$load_before" --arg la "$load_after" \
        --argjson sp50 "$step_p50" --argjson sp99 "$step_p99" --argjson smax "$step_max" \
        --argjson fp50 "$fwd_p50" --argjson fp99 "$fwd_p99" --argjson fmax "$fwd_max" \
        --arg cyc "$cyc" --arg cmp "$cmp" --arg ech "$ech" \
        --slurpfile s "$stats" \
        '{run: $run, sched: $sched, wall_s: $wall, lfdd_cpu_pct: $dcpu, plant_cpu_pct: $pcpu,
          load_before: $lb, load_after: $la, plant_step_ns: {p50: $sp50, p99: $sp99, max: $smax},
          plant_sent_to_published_ns: {p50: $fp50, p99: $fp99, max: $fmax},
          floors: {cyclictest_alone: $cyc, cyclictest_companion: $cmp, echo_pair: $ech},
          stats: $s[0]}' > "$rdir/summary.json"
done

# ---- the table ----
table="$out_dir/table.md"
{
    echo "Measured $(date -u '+%Y-%m-%d %H:%M UTC') on $(uname -n) ($(nproc) CPUs, $(uname -r)), ${seconds} s per run and per floor:"
    echo "\`scripts/bench-latency.sh --seconds $seconds --runs \"$runs\"$([[ $window_us -ne 100 ]] && echo " --spin-window-us $window_us")$([[ $idle_poll -eq 1 ]] && echo " --idle-poll")$([[ $cyclictest_on -eq 0 ]] && echo " --no-cyclictest")$([[ $echo_on -eq 0 ]] && echo " --no-echo")\`. All times µs."
    echo "Daemon on CPU $daemon_cpu, plant on CPU $plant_cpu, memory locked; holding, no client.$([[ $idle_poll -eq 1 ]] && echo " A SCHED_IDLE busy loop on each CPU kept the vCPUs out of HLT (--idle-poll).")${cyc_note:+ $cyc_note}"
    echo
    echo "| run | scheduling | sleep wake-up p50 | sleep wake-up p99 | sleep wake-up p99.9 | sleep wake-up max | tick start p99 | tick start max | RTT p50 | RTT p99 | RTT p99.9 | compute p50 | compute p99 | sent → plant published p50 / p99 | plant step p50 / p99 | deadline misses | overruns | plant late | ticks measured | lfdd CPU % | plant CPU % | host steal % (daemon CPU) | load avg before → after (what else ran) |"
    echo "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|"
    printf '%s\n' "${rows[@]}"
    echo
    echo "lfdd against the floors measured just before it, each cell \"÷ (a) / ÷ (a') / ÷ (b)\":"
    echo
    echo "| run | sleep wake-up p99 ÷ floor | sleep wake-up p99.9 ÷ floor | sleep wake-up max ÷ floor | RTT p99 ÷ echo pair's | deadline misses: lfdd vs (a) / (a') samples > 1 ms / (b) misses | steal % run vs (a) / (a') / (b) |"
    echo "|---|---|---|---|---|---|---|"
    printf '%s\n' "${ratios[@]}"
    echo
    echo "sleep wake-up = how late the wait's clock_nanosleep returned against the time it asked for"
    echo "(lfdd's and the echo pair's \`sleep_wake_error_ns\`: the deadline with sleep, the deadline −"
    echo "the spin window with hybrid, – with spin, which never sleeps): cyclictest's quantity, so the"
    echo "one its rows and the ratios compare; tick start = the tick's start − its deadline"
    echo "(\`wake_error_ns\`: with hybrid, after the spin to the deadline). RTT = plant round trip (command sent →"
    echo "state of that tick received); compute = the daemon's tick work (state receive → command"
    echo "published; the echo pair's: receive → published without a controller); sent → plant"
    echo "published = the daemon's send stamp → the plant's answer published (forward path + step,"
    echo "the plant's clock = same CLOCK_MONOTONIC); plant step = the plant's command received →"
    echo "answer published. Both from lfd-plant's exit line. CPU % = (utime + stime) over the run /"
    echo "wall time, 100 = one core. Floors, each run's own, measured just before it (A B A B): (a)"
    echo "cyclictest alone on the daemon's CPU; (a') the same while the run's lfd-plant is driven at"
    echo "1 kHz on the plant's CPU; (b) the bare iceoryx2 echo pair with the run's scheduling (its"
    echo "\"plant late\" = commands whose answer did not come within plant_wait_us). Host steal % ="
    echo "/proc/stat steal jiffies of the daemon's CPU over the window."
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
