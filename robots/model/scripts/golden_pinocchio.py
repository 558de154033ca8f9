#!/usr/bin/env python3
"""Golden data for taskframe-robot-model from pinocchio (`pip install pin example-robot-data`).

Writes tests/data/golden_lwr4plus.json, tests/data/golden_panda.json and
tests/data/golden_{iiwa7,iiwa14,med7,med14}.json (the bundled LBR URDFs): at N random
configurations (q within the joint limits, qd and qdd uniform in [-2, 2]) the tip-frame
pose, the tip-frame Jacobian in pin.LOCAL_WORLD_ALIGNED (6 x n, linear rows first, at
the tip-frame origin, base axes), M(q) (pin.crba, symmetrised), RNEA tau (pin.rnea),
g(q) (pin.computeGeneralizedGravity) and C(q, qd) qd (pin.nonLinearEffects - g), plus
the poses of every link frame of the chain.

The Panda URDF is example-robot-data's robots/panda_description/urdf/panda.urdf
(Apache-2.0, copied to tests/data/panda.urdf with its LICENSE); its finger joints are
locked at 0 with pin.buildReducedModel, which merges the fingers' inertias into the
hand, the same as taskframe-robot-model does for branches of the end body.

Run from robots/model:  python3 scripts/golden_pinocchio.py
"""
import json
import os
import sys

import numpy as np
import pinocchio as pin

HERE = os.path.dirname(os.path.abspath(__file__))
DATA = os.path.join(HERE, "..", "tests", "data")
N = 60
SEED = 20261213



def load(urdf, lock=()):
    model = pin.buildModelFromUrdf(urdf)
    if lock:
        ids = [model.getJointId(n) for n in lock]
        model = pin.buildReducedModel(model, ids, pin.neutral(model))
    return model


def pose(m):
    return {"p": m.translation.tolist(), "r": m.rotation.tolist()}


def golden(name, urdf, base, tip, links, lock=(), out=None):
    model = load(urdf, lock)
    data = model.createData()
    assert model.nq == model.nv, "continuous joints (nq != nv) not handled"
    n = model.nv
    rng = np.random.default_rng(SEED)
    lo, hi = model.lowerPositionLimit, model.upperPositionLimit
    tip_id = model.getFrameId(tip)
    cases = []
    for k in range(N):
        q = rng.uniform(lo, hi)
        qd = rng.uniform(-2, 2, n)
        qdd = rng.uniform(-2, 2, n)
        pin.forwardKinematics(model, data, q)
        pin.updateFramePlacements(model, data)
        pin.computeJointJacobians(model, data, q)
        jac = pin.getFrameJacobian(model, data, tip_id, pin.LOCAL_WORLD_ALIGNED)
        tau = pin.rnea(model, data, q, qd, qdd)
        M = pin.crba(model, data, q).copy()
        M = np.triu(M) + np.triu(M, 1).T
        g = pin.computeGeneralizedGravity(model, data, q)
        nle = pin.nonLinearEffects(model, data, q, qd)
        pin.forwardKinematics(model, data, q)
        pin.updateFramePlacements(model, data)
        cases.append({
            "q": q.tolist(), "qd": qd.tolist(), "qdd": qdd.tolist(),
            "tip": pose(data.oMf[tip_id]),
            "links": {l: pose(data.oMf[model.getFrameId(l)]) for l in links},
            "jacobian": jac.tolist(),
            "mass_matrix": M.tolist(),
            "tau": tau.tolist(),
            "gravity": g.tolist(),
            "coriolis": (nle - g).tolist(),
        })
    doc = {
        "generator": "robots/model/scripts/golden_pinocchio.py with pinocchio " + pin.__version__,
        "robot": name, "base": base, "tip": tip,
        "joints": [model.names[i] for i in range(1, model.njoints)],
        "gravity": model.gravity.linear.tolist(),
        "jacobian_frame": "pin.LOCAL_WORLD_ALIGNED at the tip origin; rows vx vy vz wx wy wz",
        "cases": cases,
    }
    with open(out, "w") as f:
        json.dump(doc, f, indent=None, separators=(",", ":"))
        f.write("\n")
    print(f"{name}: {N} cases, n = {n}, joints {doc['joints']} -> {out}")


def main():
    lwr = os.path.join(HERE, "..", "urdf", "lwr4plus.urdf")
    golden("kuka_lwr4plus", lwr, "lwr_base_link", "lwr_flange",
           [f"lwr_link_{i}" for i in range(1, 8)] + ["lwr_flange"],
           out=os.path.join(DATA, "golden_lwr4plus.json"))
    for name in ("iiwa7", "iiwa14", "med7", "med14"):
        urdf = os.path.join(HERE, "..", "urdf", name + ".urdf")
        golden("lbr_" + name, urdf, "lbr_link_0", "lbr_link_ee",
               [f"lbr_link_{i}" for i in range(1, 8)] + ["lbr_link_ee"],
               out=os.path.join(DATA, f"golden_{name}.json"))
    panda = os.path.join(DATA, "panda.urdf")
    golden("panda", panda, "panda_link0", "panda_hand_tcp",
           [f"panda_link{i}" for i in range(1, 9)] + ["panda_hand", "panda_leftfinger"],
           lock=("panda_finger_joint1", "panda_finger_joint2"),
           out=os.path.join(DATA, "golden_panda.json"))


if __name__ == "__main__":
    sys.exit(main())
