#!/usr/bin/env python3
"""pinocchio's own timings for the LWR 4+ URDF, for comparison with
benches/dynamics.rs (see docs/perf/model.md).

Each figure is the best of 5 repeats of `timeit` over 20000 calls from Python, so it
includes the Python -> C++ call overhead (argument conversion through eigenpy); the
`overhead` lines time trivial pinocchio calls (pin.neutral; pin.integrate with two
vector arguments) as an estimate of it.

Run from robots/model:  python3 scripts/bench_pinocchio.py
"""
import os
import timeit

import numpy as np
import pinocchio as pin

HERE = os.path.dirname(os.path.abspath(__file__))
model = pin.buildModelFromUrdf(os.path.join(HERE, "..", "urdf", "lwr4plus.urdf"))
data = model.createData()
tip = model.getFrameId("lwr_flange")
q = np.array([0.4, -0.7, 0.3, 1.4, -0.6, 0.9, 0.2])
qd = np.array([0.5, -0.2, 0.9, -1.0, 0.3, 0.8, -0.4])
qdd = np.array([1.0, -2.0, 0.5, 0.3, -1.1, 2.2, 0.9])


def lam():
    Minv = pin.computeMinverse(model, data, q)
    J = pin.computeFrameJacobian(model, data, q, tip, pin.LOCAL_WORLD_ALIGNED)
    return np.linalg.inv(J @ Minv @ J.T)


def all_four():
    pin.rnea(model, data, q, qd, qdd)
    pin.crba(model, data, q)
    J = pin.computeFrameJacobian(model, data, q, tip, pin.LOCAL_WORLD_ALIGNED)
    Minv = pin.computeMinverse(model, data, q)
    np.linalg.inv(J @ Minv @ J.T)


cases = {
    "overhead (pin.neutral)": lambda: pin.neutral(model),
    "overhead, 2 vector args (pin.integrate)": lambda: pin.integrate(model, q, qd),
    "rnea": lambda: pin.rnea(model, data, q, qd, qdd),
    "crba": lambda: pin.crba(model, data, q),
    "jacobian (computeFrameJacobian)": lambda: pin.computeFrameJacobian(
        model, data, q, tip, pin.LOCAL_WORLD_ALIGNED),
    "lambda (computeMinverse + J + numpy inv)": lam,
    "rnea+crba+jacobian+lambda": all_four,
}
n = 20000
print(f"pinocchio {pin.__version__}, numpy {np.__version__}")
for name, f in cases.items():
    t = min(timeit.repeat(f, number=n, repeat=5)) / n
    print(f"{name:45s} {t * 1e6:8.3f} us")
