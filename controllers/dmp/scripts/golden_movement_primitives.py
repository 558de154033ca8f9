#!/usr/bin/env python3
"""Golden data for taskframe-dmp from movement_primitives (DFKI, A. Fabisch).

Peer: movement_primitives 0.9.1 (`pip install movement_primitives==0.9.1`),
class `movement_primitives.dmp.DMP`. Writes
`controllers/dmp/tests/data/golden_movement_primitives.json`, read by
`controllers/dmp/tests/tests.rs` (test `movement_primitives_golden`).

The demonstration is a 3-D mean trajectory on the phase grid (N = 100 samples
over tau = 1.5 s): a sigmoid-like push, a minimum-jerk move and a bump.
Recorded: the fitted weights (joint ridge least squares, mp's own
`imitate`), the forcing term on the demonstration's time grid, and the RK4
open-loop rollout with dt = 1 ms (mp's pure-Python `rk4` step function, and
the compiled `rk4-cython` one for reference), plus a rollout to a new goal.

Run from the repository root:
    python3 controllers/dmp/scripts/golden_movement_primitives.py
"""
import json
import os

import numpy as np
import movement_primitives
from movement_primitives.dmp import DMP

N = 100
TAU = 1.5
K = 50
DT = 0.001
REG = 1e-6  # ridge coefficient: X X^T is ill-conditioned with overlap-0.8 RBFs


def demo():
    t = np.linspace(0.0, TAU, N)
    p = t / TAU
    push = 0.08 / (1.0 + np.exp(-12.0 * (p - 0.5)))
    push = (push - push[0]) / (push[-1] - push[0]) * 0.08  # exact 0 -> 0.08 m
    minjerk = 0.3 + 0.2 * (10 * p**3 - 15 * p**4 + 6 * p**5)
    bump = -0.05 + 0.03 * np.sin(np.pi * p) ** 2 + 0.01 * p
    return t, np.stack([push, minjerk, bump], axis=1)


def main():
    t, y = demo()
    dmp = DMP(n_dims=3, execution_time=TAU, dt=DT, n_weights_per_dim=K)
    dmp.imitate(t, y, regularization_coefficient=REG)
    weights = dmp.forcing_term.weights_.copy()  # (3, K)
    z = dmp.forcing_term.phase(t)
    forcing = dmp.forcing_term.forcing_term(z)  # (3, N)
    x = dmp.forcing_term.design_matrix(t)
    cond = float(np.linalg.cond(x @ x.T + REG * np.eye(K)))

    T, Y = dmp.open_loop(step_function="rk4")
    _, Yc = dmp.open_loop(step_function="rk4-cython")
    new_goal = y[-1] + np.array([0.04, -0.1, 0.02])
    dmp.configure(goal_y=new_goal)
    Tg, Yg = dmp.open_loop(step_function="rk4")

    out = {
        "peer": f"movement_primitives {movement_primitives.__version__ if hasattr(movement_primitives, '__version__') else '0.9.1'}",
        "script": "controllers/dmp/scripts/golden_movement_primitives.py",
        "n_samples": N,
        "tau": TAU,
        "n_weights_per_dim": K,
        "alpha_y": 25.0,
        "beta_y": 6.25,
        "alpha_z": float(dmp.forcing_term.alpha_z),
        "overlap": 0.8,
        "regularization_coefficient": REG,
        "condition_number": cond,
        "dt": DT,
        "demo": y.tolist(),
        "centers": dmp.forcing_term.centers.tolist(),
        "widths": dmp.forcing_term.widths.tolist(),
        "weights": weights.tolist(),
        "forcing_on_demo_grid": forcing.T.tolist(),
        "rollout_t": T.tolist(),
        "rollout_rk4": Y.tolist(),
        "rollout_rk4_cython_max_abs_diff": float(np.max(np.abs(Y - Yc))),
        "new_goal": new_goal.tolist(),
        "rollout_new_goal_rk4": Yg.tolist(),
    }
    path = os.path.join(os.path.dirname(__file__), "..", "tests", "data",
                        "golden_movement_primitives.json")
    with open(path, "w") as f:
        json.dump(out, f)
    print("wrote", os.path.normpath(path), "cond", cond,
          "rk4 vs cython", out["rollout_rk4_cython_max_abs_diff"], "steps", len(T))


if __name__ == "__main__":
    main()
