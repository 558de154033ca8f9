#!/usr/bin/env python3
"""Peer of `taskframe-side-by-side dmp`: movement_primitives 0.9.1, discrete
DMP, 3-D, 50 weights per dimension, the 1000-sample demonstration of
controllers/dmp/scripts/bench_movement_primitives.py: `imitate` plus
`open_loop` with the compiled `rk4-cython` step. Prints the median of 7
calls in µs.

    pip install movement_primitives==0.9.1 numpy
    python3 benches/peers/dmp.py
"""
import os
import statistics
import sys
import time

sys.path.insert(0, os.path.join(os.path.dirname(__file__), "..", "..",
                                "controllers", "dmp", "scripts"))
from bench_movement_primitives import K, N, TAU, demo  # noqa: E402
from movement_primitives.dmp import DMP  # noqa: E402

t, y = demo()
dt = TAU / (N - 1)


def fit_rollout():
    d = DMP(n_dims=3, execution_time=TAU, dt=dt, n_weights_per_dim=K)
    d.imitate(t, y)
    return d.open_loop(step_function="rk4-cython")


fit_rollout()
ts = []
for _ in range(7):
    t0 = time.perf_counter()
    fit_rollout()
    ts.append(time.perf_counter() - t0)
print("%.1f" % (statistics.median(ts) * 1e6))
