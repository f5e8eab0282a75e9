"""Reference dynamics of every lfd robot preset from Pinocchio, for plant/model/tests/reference.rs.

Writes plant/model/tests/data/<preset>_reference.json for each preset below: the full URDF
parsed by Pinocchio, every joint but the preset's arm joints locked at 0
(pinocchio.buildReducedModel, as lfd-model locks them), gravity (0, 0, -9.81) in the URDF
root frame, no joint damping, friction or armature. Each file names its URDF, joints, end
frame and gravity, and holds seeded random cases (q uniform within the joint limits, v and
a uniform in +-2) with:

    M         n x n joint-space inertia (CRBA, both triangles)
    G         gravity torque
    Cv        Coriolis and centrifugal torque C(q, v) v
    tau       RNEA torque M a + C v + G
    fk        4 x 4 pose of the end frame in the URDF root frame
    jacobian  6 x n frame Jacobian, LOCAL_WORLD_ALIGNED (linear velocity of the end-frame
              origin in rows 0..3, angular velocity in 3..6, root-frame axes)

Run through `bash scripts/pinocchio/run.sh reference`, which installs the pinned Pinocchio.
"""

import json
import os
import sys
import xml.etree.ElementTree as ET

import numpy as np
import pinocchio as pin

ROOT = os.path.normpath(os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", ".."))
OUT_DIR = os.path.join("plant", "model", "tests", "data")
GRAVITY_MPS2 = [0.0, 0.0, -9.81]
CASES = 20
# Joint velocities and accelerations are drawn from [-VA_RANGE, VA_RANGE] (rad/s, rad/s²).
VA_RANGE = 2.0

BAXTER_JOINTS = ["s0", "s1", "e0", "e1", "w0", "w1", "w2"]
PRESETS = [
    {
        "preset": "baxter-left",
        "urdf": "config/robots/baxter/baxter.urdf",
        "joints": ["left_" + j for j in BAXTER_JOINTS],
        "end_frame": "left_gripper",
        "seed": 1,
    },
    {
        "preset": "baxter-right",
        "urdf": "config/robots/baxter/baxter.urdf",
        "joints": ["right_" + j for j in BAXTER_JOINTS],
        "end_frame": "right_gripper",
        "seed": 2,
    },
    {
        "preset": "panda",
        "urdf": "config/robots/panda/panda.urdf",
        "joints": ["panda_joint%d" % i for i in range(1, 8)],
        "end_frame": "panda_hand_tcp",
        "seed": 3,
    },
    {
        "preset": "ur5",
        "urdf": "config/robots/ur5/ur5.urdf",
        "joints": [
            "shoulder_pan_joint",
            "shoulder_lift_joint",
            "elbow_joint",
            "wrist_1_joint",
            "wrist_2_joint",
            "wrist_3_joint",
        ],
        "end_frame": "tool0",
        "seed": 4,
    },
]


def urdf_root_link(path):
    """The URDF link that is no joint's child: the frame lfd-model and Pinocchio's universe share."""
    robot = ET.parse(path).getroot()
    # Top-level elements only: <transmission> holds <joint> elements too.
    children = {j.find("child").get("link") for j in robot.findall("joint")}
    roots = [l.get("name") for l in robot.findall("link") if l.get("name") not in children]
    if len(roots) != 1:
        sys.exit("%s: expected one root link, found %s" % (path, roots))
    return roots[0]


def arm_model(path, joints):
    """The full URDF with every joint not in `joints` locked at 0."""
    full = pin.buildModelFromUrdf(path)
    keep = set(joints)
    missing = keep - set(full.names)
    if missing:
        sys.exit("%s: no joints %s" % (path, sorted(missing)))
    lock = [i for i in range(1, full.njoints) if full.names[i] not in keep]
    # Neutral is 0 for revolute and prismatic joints (angle 0 for continuous ones).
    model = pin.buildReducedModel(full, lock, pin.neutral(full))
    names = list(model.names)[1:]
    if names != joints:
        sys.exit("%s: reduced model joints %s, not the preset's order %s" % (path, names, joints))
    if model.nq != len(joints) or model.nv != len(joints):
        sys.exit("%s: a joint has more than one coordinate (nq %d, nv %d)" % (path, model.nq, model.nv))
    # The references are the rigid-body terms only; Pinocchio's RNEA adds armature · a.
    model.armature = np.zeros(model.nv)
    model.gravity.linear = np.array(GRAVITY_MPS2)
    return model


def case(model, data, frame, q, v, a):
    n = model.nv
    m = pin.crba(model, data, q)
    m = np.triu(m) + np.triu(m, 1).T  # CRBA fills the upper triangle only
    g = pin.computeGeneralizedGravity(model, data, q).copy()
    cv = pin.rnea(model, data, q, v, np.zeros(n)) - g
    tau = pin.rnea(model, data, q, v, a).copy()
    pin.forwardKinematics(model, data, q)
    pin.updateFramePlacements(model, data)
    fk = data.oMf[frame].homogeneous.copy()
    jac = pin.computeFrameJacobian(model, data, q, frame, pin.LOCAL_WORLD_ALIGNED).copy()
    # Self-checks that keep a wrong call from becoming the reference.
    assert np.allclose(m @ a + cv + g, tau, atol=1e-10), "M a + C v + G != RNEA"
    assert np.allclose(pin.computeCoriolisMatrix(model, data, q, v) @ v, cv, atol=1e-10)
    return {
        "q": q.tolist(),
        "v": v.tolist(),
        "a": a.tolist(),
        "M": m.tolist(),
        "G": g.tolist(),
        "Cv": cv.tolist(),
        "tau": tau.tolist(),
        "fk": fk.tolist(),
        "jacobian": jac.tolist(),
    }


def reference(p):
    path = os.path.join(ROOT, p["urdf"])
    model = arm_model(path, p["joints"])
    data = model.createData()
    if not model.existFrame(p["end_frame"]):
        sys.exit("%s: no frame %s" % (path, p["end_frame"]))
    frame = model.getFrameId(p["end_frame"])
    lower, upper = model.lowerPositionLimit, model.upperPositionLimit
    if not (np.all(np.isfinite(lower)) and np.all(np.isfinite(upper))):
        sys.exit("%s: unlimited joints need a sampling range" % path)
    rng = np.random.default_rng(p["seed"])
    n = model.nv
    cases = []
    for _ in range(CASES):
        q = rng.uniform(lower, upper)
        v = rng.uniform(-VA_RANGE, VA_RANGE, n)
        a = rng.uniform(-VA_RANGE, VA_RANGE, n)
        cases.append(case(model, data, frame, q, v, a))
    return {
        "preset": p["preset"],
        "urdf": p["urdf"],
        "root_frame": urdf_root_link(path),
        "joints": p["joints"],
        "end_frame": p["end_frame"],
        "gravity_mps2": GRAVITY_MPS2,
        "note": (
            "Pinocchio %s (PyPI pin==%s), scripts/pinocchio/reference.py: the full URDF with every "
            "joint not in 'joints' locked at 0 (buildReducedModel), no damping, friction or "
            "armature; %d cases seeded with numpy default_rng(%d), q uniform within the joint "
            "limits, v and a uniform in [-%g, %g]. M = CRBA (both triangles), G = gravity torque, "
            "Cv = C(q,v) v, tau = RNEA = M a + Cv + G, fk = 4x4 pose of end_frame in root_frame, "
            "jacobian = 6xn frame Jacobian LOCAL_WORLD_ALIGNED (linear rows first, root-frame "
            "axes)."
            % (pin.__version__, pin.__version__, CASES, p["seed"], VA_RANGE, VA_RANGE)
        ),
        "cases": cases,
    }


def main():
    for p in PRESETS:
        out = os.path.join(ROOT, OUT_DIR, p["preset"] + "_reference.json")
        ref = reference(p)
        with open(out, "w") as f:
            json.dump(ref, f, indent=1)
            f.write("\n")
        print("wrote %s" % os.path.relpath(out, ROOT))


if __name__ == "__main__":
    main()
