"""Converts the 3-D kinesthetic demonstrations of ds-opt (KUKA LWR 4+) into lfd demonstration CSVs.

Usage: python3 convert.py DATASET_DIR OUT_DIR
DATASET_DIR holds ds-opt's 3-D .mat files (its datasets/ folder). Each file has a `data` cell
array, one 6 x N matrix per demonstration: rows 1-3 the end-effector position (m), rows 4-6 its
velocity, which is the position difference divided by the sample spacing. Where the file carries
that spacing (`dt`, s) it is used; the two C-shape files carry none, so it is recovered as the
median |dx| / |v| over samples moving faster than 2 cm/s (on the files that do carry `dt` this
recovers it within 0.5 %). Every STRIDE-th sample is kept, and the last one (the demonstrated
goal); each demonstration becomes OUT_DIR/<task>/demo_<k>.csv with columns t (s), x, y, z (m).
"""
import os
import sys

import numpy as np
import scipy.io

# ds-opt's file -> the task folder written here.
TASKS = {
    "3D_Cshape_bottom.mat": "cshape-bottom",
    "3D_Cshape_top.mat": "cshape-top",
    "3D-cube-pick.mat": "cube-pick",
    "3D-pick-box.mat": "pick-box",
    "3D_sink.mat": "sink",
    "3D_viapoint_1.mat": "viapoint-1",
    "3D_viapoint_2.mat": "viapoint-2",
    "3D_viapoint_3.mat": "viapoint-3",
}
# Samples are ~10 ms apart; one in five (~50 ms) keeps every set's shape and the files small.
STRIDE = 5
MOVING_M_S = 0.02


def sample_spacing_s(mat, demos):
    if "dt" in mat:
        return float(mat["dt"])
    ratios = []
    for d in demos:
        dx = np.linalg.norm(np.diff(d[:3], axis=1), axis=0)
        v = np.linalg.norm(d[3:6, :-1], axis=0)
        moving = v > MOVING_M_S
        ratios.extend(dx[moving] / v[moving])
    if not ratios:
        sys.exit("convert.py: no sample moves faster than 2 cm/s; cannot recover the spacing")
    return float(np.median(ratios))


def main(src, out):
    for name, task in TASKS.items():
        path = os.path.join(src, name)
        if not os.path.exists(path):
            sys.exit(f"convert.py: {path} is missing")
        mat = scipy.io.loadmat(path, squeeze_me=True)
        demos = [np.asarray(d, dtype=float) for d in mat["data"]]
        dt_s = sample_spacing_s(mat, demos)
        os.makedirs(os.path.join(out, task), exist_ok=True)
        for k, d in enumerate(demos, start=1):
            if d.shape[0] != 6:
                sys.exit(f"convert.py: {name} demonstration {k} has {d.shape[0]} rows, expected 6")
            keep = np.unique(np.append(np.arange(0, d.shape[1], STRIDE), d.shape[1] - 1))
            rows = np.column_stack([keep * dt_s, d[:3, keep].T])
            np.savetxt(os.path.join(out, task, f"demo_{k}.csv"), rows, delimiter=",",
                       fmt=["%.4f", "%.5f", "%.5f", "%.5f"], header="t,x,y,z", comments="")
        print(f"convert.py: {task}: {len(demos)} demonstrations, spacing {dt_s * 1e3:.2f} ms")


if __name__ == "__main__":
    if len(sys.argv) != 3:
        sys.exit(__doc__)
    main(sys.argv[1], sys.argv[2])
