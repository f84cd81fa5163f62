#!/usr/bin/env python3
"""A MuJoCo reference rollout of a model with passive joints, in the format of
tests/data/reference/README.md (the fields `morphogen crosscheck` reads).

  g_double_pendulum_passive.json  gymnasium inverted_double_pendulum.xml (one motor on the cart
                                  slider, both hinges passive), hanging down and released from
                                  hinge angles (pi + 0.3, -0.2) rad at rest, ctrl = 0,
                                  300 env steps x frame_skip 5 (RK4, dt 0.01 s).

Every physics step is recorded (row i = state after i mj_step calls, row 0 = the initial
state); derived quantities come from mj_forward on a separate MjData. Numbers have 8
significant digits (time 10). The run is deterministic; it also stores the spread after a
1e-9 qvel perturbation (`checks.perturbation_spread`) to show the motion is not chaotic.

Usage: python tests/mujoco/passive_reference.py [OUT.json]   (needs mujoco==4.0.1, numpy)
"""
import hashlib
import json
import math
import os
import sys

import numpy as np
import mujoco

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(os.path.dirname(HERE))
XML = os.path.join(ROOT, "tests/data/mjcf/gymnasium/inverted_double_pendulum.xml")
OUT = os.path.join(ROOT, "tests/data/reference/g_double_pendulum_passive.json")
FRAME_SKIP, ENV_STEPS = 5, 300
QPOS0 = [0.0, math.pi + 0.3, -0.2]


def rnd(a, sig=8):
    a = np.asarray(a, dtype=np.float64)
    return np.array([float(f"{v:.{sig}g}") for v in a.ravel()], dtype=object).reshape(a.shape).tolist()


def rollout(m, qvel0):
    d, probe = mujoco.MjData(m), mujoco.MjData(m)
    d.qpos[:], d.qvel[:] = QPOS0, qvel0
    rows = {k: [] for k in ("time", "qpos", "qvel", "xpos", "com", "energy", "ncon")}

    def record():
        probe.qpos[:], probe.qvel[:], probe.time = d.qpos, d.qvel, d.time
        mujoco.mj_forward(m, probe)
        for k, v in (("time", d.time), ("qpos", d.qpos.copy()), ("qvel", d.qvel.copy()),
                     ("xpos", probe.xpos[1:].copy()), ("com", probe.subtree_com[1].copy()),
                     ("energy", probe.energy.copy()), ("ncon", int(probe.ncon))):
            rows[k].append(v)

    record()
    for _ in range(ENV_STEPS):
        d.ctrl[:] = 0.0
        for _ in range(FRAME_SKIP):
            mujoco.mj_step(m, d)
            record()
    return rows


def main():
    out = sys.argv[1] if len(sys.argv) > 1 else OUT
    text = open(XML).read()
    m = mujoco.MjModel.from_xml_string(text)
    m.opt.enableflags |= int(mujoco.mjtEnableBit.mjENBL_ENERGY)
    rows = rollout(m, [0.0] * m.nv)
    spread = np.abs(np.array(rollout(m, [0.0, 1e-9, 0.0])["qpos"]) - np.array(rows["qpos"])).max()
    name = lambda i: mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_BODY, i) or f"<{i}>"  # noqa: E731
    ref = dict(
        scenario="g_double_pendulum_passive",
        description="gymnasium inverted_double_pendulum.xml (passive hinges, one slider motor), "
                    "hanging down, released at rest from hinge angles (pi + 0.3, -0.2) rad, ctrl = 0, "
                    f"{ENV_STEPS} env steps x frame_skip {FRAME_SKIP}",
        mujoco_version=mujoco.__version__,
        xml_source="tests/data/mjcf/gymnasium/inverted_double_pendulum.xml",
        xml_sha256=hashlib.sha256(text.encode()).hexdigest(), xml=text,
        runtime_model_changes="mjENBL_ENERGY turned on (no effect on the dynamics)",
        opt=dict(timestep=m.opt.timestep, integrator=mujoco.mjtIntegrator(m.opt.integrator).name,
                 density=m.opt.density, viscosity=m.opt.viscosity),
        model=dict(nq=m.nq, nv=m.nv, nu=m.nu, nbody=m.nbody,
                   body_names=[name(i) for i in range(m.nbody)],
                   body_mass=rnd(m.body_mass), body_inertia_principal=rnd(m.body_inertia),
                   total_mass=float(sum(m.body_mass))),
        frame_skip=FRAME_SKIP, n_env_steps=ENV_STEPS, n_physics_steps=ENV_STEPS * FRAME_SKIP,
        initial_qpos=QPOS0, initial_qvel=[0.0] * m.nv,
        ctrl=[[0.0] * m.nu for _ in range(ENV_STEPS)],
        checks=dict(perturbation_spread=dict(
            what="max |qpos difference| over the run after a 1e-9 rad/s perturbation of the first hinge's velocity",
            value=float(spread))),
        time=rnd(rows["time"], 10), qpos=rnd(rows["qpos"]), qvel=rnd(rows["qvel"]),
        xpos=rnd(rows["xpos"]), com=rnd(rows["com"]), energy=rnd(rows["energy"]),
        ncon=rows["ncon"],
    )
    with open(out, "w") as f:
        json.dump(ref, f, separators=(",", ":"))
    print(f"wrote {out}: {len(rows['time'])} rows, perturbation spread {spread:.2e}, "
          f"max |cart x| {np.abs(np.array(rows['qpos'])[:, 0]).max():.3f} m")


if __name__ == "__main__":
    main()
