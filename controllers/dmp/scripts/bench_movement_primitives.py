#!/usr/bin/env python3
"""Speed of movement_primitives 0.9.1 on the data of benches/dmp.rs.

3-D discrete demonstration (sigmoid push, minimum jerk, bump), 1000 samples
over tau = 1.5 s, 50 weights per dimension: `imitate` (fit) plus
`open_loop` (full rollout with dt = tau/999, compiled `rk4-cython` step and
pure-Python `rk4`), and one `step` call. Prints median times.

    python3 controllers/dmp/scripts/bench_movement_primitives.py
"""
import timeit

import numpy as np
from movement_primitives.dmp import DMP

N, TAU, K = 1000, 1.5, 50


def demo():
    t = np.linspace(0.0, TAU, N)
    p = t / TAU
    s = lambda q: 1.0 / (1.0 + np.exp(-12.0 * (q - 0.5)))
    push = 0.08 * (s(p) - s(0.0)) / (s(1.0) - s(0.0))
    minjerk = 0.3 + 0.2 * (10 * p**3 - 15 * p**4 + 6 * p**5)
    bump = -0.05 + 0.03 * np.sin(np.pi * p) ** 2 + 0.01 * p
    return t, np.stack([push, minjerk, bump], axis=1)


def main():
    t, y = demo()
    dt = TAU / (N - 1)

    def fit_rollout(step_function):
        dmp = DMP(n_dims=3, execution_time=TAU, dt=dt, n_weights_per_dim=K)
        dmp.imitate(t, y)
        return dmp.open_loop(step_function=step_function)

    def med(f, number, repeat=7):
        return float(np.median(timeit.repeat(f, number=number, repeat=repeat))) / number

    dmp = DMP(n_dims=3, execution_time=TAU, dt=dt, n_weights_per_dim=K)
    fit_only = med(lambda: dmp.imitate(t, y), 20)
    fr_cy = med(lambda: fit_rollout("rk4-cython"), 5)
    fr_py = med(lambda: fit_rollout("rk4"), 2, repeat=3)
    dmp.imitate(t, y)
    dmp.configure(start_y=y[0], goal_y=y[-1])
    last_y, last_yd = y[0].copy(), np.zeros(3)

    def one_step():
        dmp.step(last_y, last_yd, step_function="rk4-cython")
        if dmp.t > TAU:
            dmp.reset()

    step = med(one_step, 2000)
    print(f"movement_primitives fit (imitate), 3-D K=50 N=1000: {fit_only * 1e3:.3f} ms")
    print(f"fit + open_loop rk4-cython: {fr_cy * 1e3:.3f} ms")
    print(f"fit + open_loop rk4 (Python): {fr_py * 1e3:.1f} ms")
    print(f"one step (rk4-cython, 3-D): {step * 1e6:.2f} us = {step * 1e9 / 3:.0f} ns per dimension")


if __name__ == "__main__":
    main()
