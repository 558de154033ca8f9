#!/usr/bin/env python3
"""Golden values for the mass-spring-damper residuals (eqs. 8-10 of Peternel 2017).

Trusted peer: numpy (np.gradient with edge_order=1, i.e. central differences
inside and one-sided at the ends, applied twice for the acceleration) and the
amplitude normalisation of method.md section 3, v* = (v - mean v)/(range v / 2).

Writes ../tests/data/q_golden.json (inputs and expected outputs), read by
tests/tests.rs. Run: python3 classifiers/dynamics/scripts/golden_q.py
"""
import json
import os

import numpy as np


def norm(v):
    r = v.max() - v.min()
    if r == 0:
        return np.zeros_like(v)
    return (v - v.mean()) / (r / 2)


def case(name, x, f, duration):
    n = len(x)
    dt = duration / (n - 1)
    xd = np.gradient(x, dt)
    xdd = np.gradient(xd, dt)
    fs = norm(f)
    return {
        "name": name,
        "duration": duration,
        "x": x.tolist(),
        "force": f.tolist(),
        "xd": xd.tolist(),
        "xdd": xdd.tolist(),
        "q_k": float(np.mean(np.abs(fs - norm(x)))),
        "q_b": float(np.mean(np.abs(fs - norm(xd)))),
        "q_m": float(np.mean(np.abs(fs - norm(xdd)))),
    }


phi = np.linspace(0.0, 1.0, 100)
rng = np.random.default_rng(20170101)
cases = [
    case(
        "mixed-harmonics",
        0.1 * np.sin(2 * np.pi * phi) + 0.03 * np.sin(6 * np.pi * phi + 0.4),
        3.0 + 2.0 * np.cos(2 * np.pi * phi) - 0.5 * np.sin(4 * np.pi * phi),
        1.3,
    ),
    case(
        "discrete-reach",
        0.2 * (10 * phi**3 - 15 * phi**4 + 6 * phi**5),
        -12.0 + 4.0 * np.exp(-((phi - 0.4) ** 2) / 0.02),
        0.8,
    ),
    case(
        "noisy",
        rng.normal(size=100),
        rng.normal(size=100),
        2.0,
    ),
]
out = os.path.join(os.path.dirname(__file__), "..", "tests", "data", "q_golden.json")
with open(out, "w") as fh:
    json.dump({"generator": "classifiers/dynamics/scripts/golden_q.py (numpy %s)" % np.__version__, "cases": cases}, fh, indent=1)
print("wrote", out)
