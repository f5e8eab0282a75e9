"""lfd against its peers on the shipped demonstrations (BENCHMARKS.md, "Against peers").

Usage: python3 peers.py LFDCTL OUT.md [--sets DIR] [--oriented DIR ...] [--timing DIR]
                        [--peer-figures FILE.tsv]
LFDCTL is the worktree's built `lfdctl`. Writes the Markdown tables to OUT.md and prints them;
with --peer-figures also the peers' held-out figures per set as tab-separated values (what
client/motion/tests/real_sets.rs asserts lfd's default against).

Held-out error (what `lfdctl learn --compare --json` reports as `heldout_rms_m`): for each
demonstration k, a model learned from the others runs from k's first sample to its last over
k's duration and is compared with k at the same fractions of the motion (k resampled linearly
at 101 normalized instants, as lfd's `Demo::normalize` with dt_s = 0.01): the RMS position
distance over every held-out sample of the set. The peers here, computed the same way:
* movement_primitives' `DMP` (10 weights per dimension, its defaults otherwise) imitating the
  mean of the other demonstrations (each resampled on normalized time at its default 10 ms
  spacing over their mean duration), then set to k's start, goal and duration;
* the minimum-jerk straight line from k's start to k's goal, the no-learning floor.
lfd's rows (its default, GMM(2), FGMM(2)) are `lfdctl learn --compare --json`'s.

Oriented reproduction: the mean demonstration (positions averaged per normalized instant,
quaternions by their sign-aligned normalized sum, duration the mean) against lfd's default
model of all demonstrations rolled out by `lfdctl rollout --json --csv` with no `--tau`, and
against movement_primitives' `CartesianDMP` (10 weights per dimension) imitating the mean
demonstration (at 10 ms spacing) and run at its duration; both compared with the mean at 101
normalized instants: RMS position distance and RMS angle.

Learning time: the wall time of `lfdctl learn --demos D` (a process: start-up, CSV reading and
the held-out figure's n further learnings included, and the default's tuning inside each) for the first n demonstrations of the
--timing set, each method, interleaved over rounds; and of movement_primitives' `DMP.imitate`
on their mean, in process. Medians.
"""
import argparse
import glob
import json
import os
import shutil
import statistics
import subprocess
import sys
import tempfile
import time

import numpy as np
from movement_primitives.dmp import DMP, CartesianDMP

GRID = 101
WEIGHTS = 10
# movement_primitives' default dt: its imitation differentiates the samples, so it gets them
# at the spacing it is made for (at GRID's ~50 ms it fits sink's mean 1.7x worse).
MP_DT_S = 0.01
ROOT = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..")
# (label, extra `lfdctl learn` arguments) of the timed lfd methods.
TIMED = [("lfd default", []), ("GMM(2)", ["--method", "gmm", "--components", "2"]),
         ("FGMM(2)", ["--method", "fgmm", "--components", "2"])]
TIMING_COUNTS = [2, 4, 8, 16, 21]
TIMING_ROUNDS = 5


def read_demo(path):
    """(t_s, positions n x 3, quaternions n x 4 w,x,y,z sign-unwrapped or None)."""
    with open(path) as f:
        header = f.readline().strip().split(",")
    data = np.loadtxt(path, delimiter=",", skiprows=1, ndmin=2)
    if header[:4] != ["t", "x", "y", "z"]:
        sys.exit(f"peers.py: {path}: header {header}, expected t,x,y,z[,qw,qx,qy,qz]")
    quats = None
    if len(header) == 8:
        quats = data[:, 4:8].copy()
        for i in range(1, len(quats)):
            if quats[i] @ quats[i - 1] < 0.0:
                quats[i] = -quats[i]
    return data[:, 0], data[:, 1:4], quats


def normalize(t, values, n=GRID):
    """`values` (rows) at `n` evenly spaced fractions of the motion, linearly interpolated."""
    u = (t - t[0]) / (t[-1] - t[0])
    s = np.linspace(0.0, 1.0, n)
    return np.column_stack([np.interp(s, u, values[:, j]) for j in range(values.shape[1])])


def normalize_quats(t, quats, n=GRID):
    q = normalize(t, quats, n)
    return q / np.linalg.norm(q, axis=1, keepdims=True)


def read_set(folder):
    files = sorted(glob.glob(os.path.join(folder, "*.csv")))
    if len(files) < 2:
        sys.exit(f"peers.py: {folder}: {len(files)} demonstrations, need at least 2")
    return [read_demo(p) for p in files]


def min_jerk(start, goal):
    s = np.linspace(0.0, 1.0, GRID)[:, None]
    return start + (10 * s**3 - 15 * s**4 + 6 * s**5) * (goal - start)


def steps(duration_s):
    """Sample count at movement_primitives' default spacing (10 ms) over `duration_s`."""
    return int(round(duration_s / MP_DT_S)) + 1


def run_dmp(dmp, duration_s, start, goal):
    """`dmp` (already imitated) from `start` to `goal` over `duration_s`."""
    dmp.execution_time_ = duration_s
    dmp.dt_ = duration_s / (steps(duration_s) - 1)
    dmp.configure(start_y=start, goal_y=goal)
    t, y = dmp.open_loop()
    return t, y


def on_grid(t, y, duration_s):
    s = np.linspace(0.0, 1.0, GRID)
    return np.column_stack([np.interp(s, t / duration_s, y[:, j]) for j in range(y.shape[1])])


def dmp_from_mean(others):
    mean_duration = float(np.mean([t[-1] - t[0] for t, _, _ in others]))
    n = steps(mean_duration)
    mean = np.mean([normalize(t, p, n) for t, p, _ in others], axis=0)
    dmp = DMP(n_dims=3, execution_time=mean_duration, dt=mean_duration / (n - 1),
              n_weights_per_dim=WEIGHTS)
    dmp.imitate(np.linspace(0.0, mean_duration, n), mean)
    return dmp


def heldout_peers(demos):
    """Pooled held-out RMS (m) of movement_primitives' DMP and of the minimum-jerk line."""
    sq_dmp, sq_line = [], []
    for k, (t, p, _) in enumerate(demos):
        target = normalize(t, p)
        duration = t[-1] - t[0]
        dmp = dmp_from_mean([d for j, d in enumerate(demos) if j != k])
        tr, yr = run_dmp(dmp, duration, target[0], target[-1])
        rep = on_grid(tr, yr, duration)
        sq_dmp.append(np.sum((rep - target) ** 2, axis=1))
        sq_line.append(np.sum((min_jerk(target[0], target[-1]) - target) ** 2, axis=1))
    return float(np.sqrt(np.mean(sq_dmp))), float(np.sqrt(np.mean(sq_line)))


def lfd(lfdctl, *args):
    out = subprocess.run([lfdctl, *args], check=True, capture_output=True, text=True)
    return out


def lfd_heldout(lfdctl, folder):
    """{label: heldout_rms_m} of `lfdctl learn --compare --json` (default options): "lfd
    default" is its primary row (the model it saves), GMM(2) and FGMM(2) (conditional
    regression) its comparison rows; "lfd default is" names the primary."""
    out = json.loads(lfd(lfdctl, "learn", "--demos", folder, "--compare", "--json").stdout)
    rows = out["rows"]
    def label(row):
        name = row["method"].upper()
        return name if name == "LSM" else f"{name}({row['components']})"

    primary = rows[out["primary"]]
    found = {"lfd default": primary["heldout_rms_m"], "lfd default is": label(primary)}
    for row in rows:
        if row.get("regression", "conditional") == "conditional":
            found.setdefault(label(row), row["heldout_rms_m"])
    for need in ("GMM(2)", "FGMM(2)"):
        if need not in found:
            sys.exit(f"peers.py: {folder}: no {need} row in lfdctl learn --compare --json")
    return found


def quat_angle(a, b):
    d = np.abs(np.sum(a * b, axis=1)).clip(0.0, 1.0)
    return 2.0 * np.arccos(d)


def mean_demonstration(demos, n):
    """Mean duration, and mean positions and orientations at `n` fractions of the motion."""
    duration = float(np.mean([t[-1] - t[0] for t, _, _ in demos]))
    pos = np.mean([normalize(t, p, n) for t, p, _ in demos], axis=0)
    quats = [normalize_quats(t, q, n) for t, _, q in demos]
    for q in quats[1:]:
        q[np.sum(q * quats[0], axis=1) < 0.0] *= -1.0
    mean_q = np.sum(quats, axis=0)
    mean_q /= np.linalg.norm(mean_q, axis=1, keepdims=True)
    return duration, pos, mean_q


def errors(pos, quats, ref_pos, ref_quats):
    rms_m = float(np.sqrt(np.mean(np.sum((pos - ref_pos) ** 2, axis=1))))
    rms_rad = float(np.sqrt(np.mean(quat_angle(quats, ref_quats) ** 2)))
    return rms_m, rms_rad


def cartesian_dmp_reproduction(demos):
    """movement_primitives' CartesianDMP imitating the mean demonstration, run at its duration,
    on the GRID (positions, unit quaternions)."""
    duration = float(np.mean([t[-1] - t[0] for t, _, _ in demos]))
    n = steps(duration)
    _, pos, quats = mean_demonstration(demos, n)
    cdmp = CartesianDMP(execution_time=duration, dt=duration / (n - 1),
                        n_weights_per_dim=WEIGHTS)
    cdmp.imitate(np.linspace(0.0, duration, n), np.hstack([pos, quats]))
    cdmp.configure(start_y=np.hstack([pos[0], quats[0]]), goal_y=np.hstack([pos[-1], quats[-1]]))
    t, y = cdmp.open_loop()
    grid = on_grid(t, y, duration)
    return grid[:, :3], grid[:, 3:] / np.linalg.norm(grid[:, 3:], axis=1, keepdims=True)


def lfd_reproduction(lfdctl, folder, work):
    """lfd's default model of `folder` rolled out with no --tau: (τ_s, where it came from,
    positions and unit quaternions at GRID fractions of τ_s)."""
    model = os.path.join(work, "oriented.toml")
    lfd(lfdctl, "learn", "--demos", folder, "--out", model)
    csv = os.path.join(work, "oriented.csv")
    summary = json.loads(lfd(lfdctl, "rollout", "--model", model, "--json", "--csv", csv,
                             "--dt", "0.001").stdout)
    tau = summary["tau_s"]
    t, p, q = read_demo(csv)
    inside = t <= tau + 1e-9
    rq = on_grid(t[inside], q[inside], tau)
    return tau, summary["tau_s_from"], on_grid(t[inside], p[inside], tau), \
        rq / np.linalg.norm(rq, axis=1, keepdims=True)


def oriented(lfdctl, folder, work):
    demos = read_set(folder)
    if any(q is None for _, _, q in demos):
        sys.exit(f"peers.py: {folder}: every demonstration needs qw,qx,qy,qz")
    duration, pos, quats = mean_demonstration(demos, GRID)
    tau, tau_from, lp, lq = lfd_reproduction(lfdctl, folder, work)
    mp, mq = cartesian_dmp_reproduction(demos)
    return duration, tau, tau_from, errors(lp, lq, pos, quats), errors(mp, mq, pos, quats)


def timing(lfdctl, folder, work):
    files = sorted(glob.glob(os.path.join(folder, "*.csv")),
                   key=lambda p: int(os.path.basename(p).split("_")[1].split(".")[0]))
    counts = [n for n in TIMING_COUNTS if n <= len(files)]
    dirs = {}
    for n in counts:
        d = os.path.join(work, f"first{n}")
        os.makedirs(d)
        for p in files[:n]:
            shutil.copy(p, d)
        dirs[n] = d
    times = {(label, n): [] for label, _ in TIMED + [("movement_primitives DMP", [])]
             for n in counts}
    for _ in range(TIMING_ROUNDS):
        for n in counts:
            for label, extra in TIMED:
                t0 = time.perf_counter()
                lfd(lfdctl, "learn", "--demos", dirs[n], *extra)
                times[(label, n)].append(time.perf_counter() - t0)
            demos = read_set(dirs[n])
            t0 = time.perf_counter()
            dmp_from_mean(demos)
            times[("movement_primitives DMP", n)].append(time.perf_counter() - t0)
    return counts, {key: statistics.median(v) for key, v in times.items()}


def mm(v):
    return f"{v * 1e3:.2f}"


def main(lfdctl, out_md, sets_root, oriented_dirs, timing_dir, peer_figures=None):
    lines = ["Held-out RMS position error (mm; lower is better) per shipped real set:", "",
             "| set | demos | lfd default | GMM(2) | FGMM(2) | movement_primitives DMP | "
             "minimum-jerk line | default / GMM(2) |",
             "|---|---|---|---|---|---|---|---|"]
    peers = []
    for folder in sorted(d for d in glob.glob(os.path.join(sets_root, "*")) if os.path.isdir(d)):
        demos = read_set(folder)
        ours = lfd_heldout(lfdctl, folder)
        mp_rms, line_rms = heldout_peers(demos)
        peers.append((os.path.basename(folder), len(demos), mp_rms, line_rms))
        lines.append(
            f"| {os.path.basename(folder)} | {len(demos)} | {mm(ours['lfd default'])} "
            f"({ours['lfd default is']}) | {mm(ours['GMM(2)'])} | {mm(ours['FGMM(2)'])} | "
            f"{mm(mp_rms)} | {mm(line_rms)} | {ours['lfd default'] / ours['GMM(2)']:.3f} |")
        print(lines[-1], flush=True)
    if peer_figures:
        import movement_primitives
        with open(peer_figures, "w") as f:
            f.write("# Held-out RMS position error (m) per set of "
                    f"{os.path.relpath(sets_root, ROOT)}: movement_primitives "
                    f"{movement_primitives.__version__} DMP ({WEIGHTS} weights per dimension) "
                    "imitating the mean of the other demonstrations, and the minimum-jerk line.\n"
                    "# Written by scripts/peers/run.sh (peers.py --peer-figures); do not edit.\n"
                    "set\tdemos\tmovement_primitives_dmp_m\tminimum_jerk_line_m\n")
            for name, n, mp_rms, line_rms in peers:
                f.write(f"{name}\t{n}\t{mp_rms!r}\t{line_rms!r}\n")
    with tempfile.TemporaryDirectory() as work:
        lines += ["", "Reproducing the mean demonstration at its duration (lfd: `lfdctl learn` "
                  "with default options, `lfdctl rollout` with no `--tau`):", "",
                  "| set | duration (s) | lfd τ_s (s) | lfd position / rotation RMS (mm / mrad) "
                  f"| CartesianDMP ({WEIGHTS} weights) position / rotation RMS (mm / mrad) |",
                  "|---|---|---|---|---|"]
        for folder in oriented_dirs:
            duration, tau, tau_from, (lp, lr), (mp, mr) = oriented(lfdctl, folder, work)
            lines.append(f"| {os.path.relpath(folder, ROOT)} | {duration:.3f} | {tau:.3f} "
                         f"({tau_from}) | {mm(lp)} / {lr * 1e3:.2f} | {mm(mp)} / {mr * 1e3:.2f} |")
            print(lines[-1], flush=True)
        counts, med = timing(lfdctl, timing_dir, work)
    labels = [label for label, _ in TIMED] + ["movement_primitives DMP"]
    lines += ["", f"Learning time (ms, median of {TIMING_ROUNDS} interleaved rounds) for the "
              f"first n demonstrations of {os.path.relpath(timing_dir, ROOT)}; lfd's figures are "
              "a whole `lfdctl learn` process, which learns n + 1 times (the model, then each "
              "held-out model of its held-out figure; with 3 or more demonstrations each of the "
              "default's learnings first holds out every one of its own twice per resampling "
              "step to fit its DMP form, so its time grows like n³); movement_primitives' one "
              "imitation in process:", "",
              "| n | " + " | ".join(labels) + " |", "|---" * (len(labels) + 1) + "|"]
    for n in counts:
        lines.append(f"| {n} | " + " | ".join(f"{med[(l, n)] * 1e3:.1f}" for l in labels) + " |")
    text = "\n".join(lines) + "\n"
    with open(out_md, "w") as f:
        f.write(text)
    print(text)


if __name__ == "__main__":
    cli = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    cli.add_argument("lfdctl", help="the built lfdctl")
    cli.add_argument("out", help="Markdown file for the tables")
    cli.add_argument("--sets", default=os.path.join(ROOT, "config/demos/kuka-lwr"),
                     help="folder of task folders for the held-out table")
    cli.add_argument("--oriented", action="append",
                     help="an oriented set for the mean-demonstration table (repeatable)")
    cli.add_argument("--peer-figures", help="also write the peers' held-out figures here (TSV)")
    cli.add_argument("--timing", default=os.path.join(ROOT, "config/demos/kuka-lwr/viapoint-1"),
                     help="the set whose first n demonstrations are timed")
    a = cli.parse_args()
    main(a.lfdctl, a.out, a.sets,
         a.oriented or [os.path.join(ROOT, "config/demos/pick-and-place-oriented")], a.timing,
         a.peer_figures)
