#!/usr/bin/env python3
"""Peer of `taskframe-side-by-side sim`: MuJoCo with the LWR 4+ of
robots/model/urdf/lwr4plus.urdf (its inertias; no meshes), a 1 cm sphere
as tool on the flange and a plane 5 mm below it, at 1 kHz (timestep 1 ms,
`implicitfast`, joint damping 2 N m s/rad, MuJoCo's soft contact), while a Cartesian impedance law written in
Python (as a user of MuJoCo's Python bindings would write it:
`mj_jacSite`, τ = Jᵀ(K e − D v + F) + bias) presses 20 N down and slides
the tool ±5 cm in x. Prints the real-time factor (simulated s / wall s)
over 5 s simulated; higher is better.

    pip install mujoco numpy
    python3 benches/peers/mujoco_press.py
"""
import os
import time

import mujoco
import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
URDF = os.path.join(HERE, "..", "..", "robots", "model", "urdf", "lwr4plus.urdf")

spec = mujoco.MjSpec.from_file(URDF)
spec.option.timestep = 1e-3
spec.option.integrator = mujoco.mjtIntegrator.mjINT_IMPLICITFAST
for j in spec.joints:  # joint damping 2 N m s/rad, integrated implicitly
    j.damping = [2.0, 0.0, 0.0]
flange = spec.body("lwr_link_7")
site = flange.add_site(name="tool", pos=[0, 0, 0.0])
flange.add_geom(type=mujoco.mjtGeom.mjGEOM_SPHERE, size=[0.01, 0, 0], pos=[0, 0, 0.0])
for g in spec.geoms:  # only the tool touches the plane
    g.contype, g.conaffinity = (0, 0)
tool_geom = spec.geoms[-1]
tool_geom.contype, tool_geom.conaffinity = (1, 1)
m = spec.compile()
d = mujoco.MjData(m)
q0 = np.array([0.0, 0.5, 0.0, -1.2, 0.0, 0.9, 0.0])
d.qpos[:7] = q0
mujoco.mj_forward(m, d)
sid = m.site("tool").id
p0 = d.site_xpos[sid].copy()
# The plane, 5 mm below the tool (rebuild with it).
spec.worldbody.add_geom(type=mujoco.mjtGeom.mjGEOM_PLANE, size=[1, 1, 0.01],
                        pos=[0, 0, p0[2] - 0.015], contype=1, conaffinity=1)
m = spec.compile()
d = mujoco.MjData(m)
d.qpos[:7] = q0
mujoco.mj_forward(m, d)

K = np.diag([1000.0, 1000.0, 0.0])
D = np.diag([60.0, 60.0, 20.0])
F = np.array([0.0, 0.0, -20.0])
jacp = np.zeros((3, m.nv))
jacr = np.zeros((3, m.nv))
seconds = 5
steps = seconds * 1000


def run():
    t0 = time.perf_counter()
    for k in range(steps):
        target = p0.copy()
        target[0] += 0.05 * abs((k % 4000) * 1e-3 - 2.0)
        mujoco.mj_jacSite(m, d, jacp, jacr, sid)
        v = jacp @ d.qvel
        wrench = K @ (target - d.site_xpos[sid]) - D @ v + F
        d.qfrc_applied[:] = jacp.T @ wrench + d.qfrc_bias
        mujoco.mj_step(m, d)
    return seconds / (time.perf_counter() - t0)


rt = run()
f = np.zeros(6)
fz = 0.0
for i in range(d.ncon):
    mujoco.mj_contactForce(m, d, i, f)
    fz += f[0]
assert 15.0 < fz < 25.0, f"contact normal force {fz} N, expected about 20 N"
print("%.1f" % rt)
