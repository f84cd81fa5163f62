#!/usr/bin/env python3
"""Writes the MuJoCo reference rollouts in tests/data/reference/ (format: README.md there).

Every scenario is a model (a repository file or an XML string below), an initial state, a
control sequence (one row per env step, held for `frame_skip` physics steps, rounded to 6
decimals so the stored values are exactly the ones simulated) and a length. For each, this
script records MuJoCo's state after every `mj_step` and measures how fast MuJoCo's own
trajectories separate: the same scenario is run again with every initial qvel raised by
PERTURBATION, and the comparison window is the time before that spread first exceeds
WINDOW_THRESHOLD in any qpos or qvel entry. Pointwise checks are meaningful only inside it.

Scenarios with `contacts=True` also store every active contact of every row (geoms, distance,
position, normal), so a collider can be compared with MuJoCo's contact by contact.

The output is deterministic (same files on every run with the same MuJoCo build).
`physics/tests/mujoco_regenerate.rs` runs this script into a temporary directory and compares
its output with the stored files.

With `--set features` it writes the articulated backend's feature rollouts in
tests/data/articulated/ instead (small models for ball and slide joints, welds, friction,
contact mixing, height fields; `features.py`).

Usage: python3 tests/mujoco/references.py [--set reference|features] [--outdir DIR]
       [--only NAME[,NAME...]]
Needs: pip install mujoco==4.0.1 numpy
"""
import argparse
import hashlib
import json
import math
import os
import sys

import numpy as np

os.environ.setdefault("MUJOCO_GL", "disable")
import mujoco  # noqa: E402

import features  # noqa: E402  (tests/mujoco/features.py)

HERE = os.path.dirname(os.path.abspath(__file__))
REPO = os.path.normpath(os.path.join(HERE, "..", ".."))
PERTURBATION = 1e-9
WINDOW_THRESHOLD = 1e-6


# ------------------------------------------------------------------------------ numbers
def rounded(a, sig):
    """Nested lists of floats with `sig` significant digits."""
    a = np.asarray(a, dtype=np.float64)
    flat = [float(f"{v:.{sig}g}") for v in a.ravel().tolist()]
    return np.array(flat, dtype=object).reshape(a.shape).tolist()


def enum_name(enum, value):
    return enum(value).name


# ------------------------------------------------------------------------------ model summary
def options(m):
    o = m.opt
    return dict(
        timestep=o.timestep, integrator=enum_name(mujoco.mjtIntegrator, o.integrator),
        solver=enum_name(mujoco.mjtSolver, o.solver), iterations=int(o.iterations),
        tolerance=o.tolerance, ls_iterations=int(o.ls_iterations), ls_tolerance=o.ls_tolerance,
        noslip_iterations=int(o.noslip_iterations), cone=enum_name(mujoco.mjtCone, o.cone),
        jacobian=enum_name(mujoco.mjtJacobian, o.jacobian), impratio=o.impratio,
        gravity=o.gravity.tolist(), wind=o.wind.tolist(), density=o.density,
        viscosity=o.viscosity, o_margin=o.o_margin, ccd_iterations=int(o.ccd_iterations),
        ccd_tolerance=o.ccd_tolerance, disableflags=int(o.disableflags),
        enableflags=int(o.enableflags),
    )


def names(m, obj, n):
    return [mujoco.mj_id2name(m, obj, i) or f"<{i}>" for i in range(n)]


def model_summary(m):
    """The compiled quantities a reimplementation must reproduce (8 significant digits)."""
    geom_types = {int(v): k[len("mjGEOM_"):].lower() for k, v in mujoco.mjtGeom.__members__.items()}
    joint_types = {0: "free", 1: "ball", 2: "slide", 3: "hinge"}
    r = lambda a: rounded(a, 8)  # noqa: E731
    return dict(
        nq=m.nq, nv=m.nv, nu=m.nu, nbody=m.nbody, njnt=m.njnt, ngeom=m.ngeom,
        body_names=names(m, mujoco.mjtObj.mjOBJ_BODY, m.nbody),
        body_parent=m.body_parentid.tolist(), body_pos=r(m.body_pos), body_quat=r(m.body_quat),
        body_mass=r(m.body_mass), body_inertia_principal=r(m.body_inertia),
        body_ipos=r(m.body_ipos), body_iquat=r(m.body_iquat), total_mass=float(sum(m.body_mass)),
        joint_names=names(m, mujoco.mjtObj.mjOBJ_JOINT, m.njnt),
        joint_type=[joint_types[int(t)] for t in m.jnt_type], joint_body=m.jnt_bodyid.tolist(),
        joint_qposadr=m.jnt_qposadr.tolist(), joint_dofadr=m.jnt_dofadr.tolist(),
        joint_range=r(m.jnt_range), dof_damping=r(m.dof_damping),
        dof_armature=r(m.dof_armature), qpos0=r(m.qpos0),
        geom_names=names(m, mujoco.mjtObj.mjOBJ_GEOM, m.ngeom),
        geom_type=[geom_types.get(int(t), int(t)) for t in m.geom_type],
        geom_body=m.geom_bodyid.tolist(), geom_size=r(m.geom_size),
        actuator_names=names(m, mujoco.mjtObj.mjOBJ_ACTUATOR, m.nu),
        actuator_gear=r(m.actuator_gear[:, 0]) if m.nu else [],
        actuator_ctrlrange=r(m.actuator_ctrlrange),
    )


# ------------------------------------------------------------------------------ rollouts
def rollout(m, qpos, qvel, ctrl, frame_skip, contacts):
    """MuJoCo's state after every mj_step (row 0 = initial state). Derived quantities come
    from mj_forward on a separate MjData, so they describe the stored qpos/qvel exactly."""
    d = mujoco.MjData(m)
    d.qpos[:] = qpos
    d.qvel[:] = qvel
    probe = mujoco.MjData(m)
    rows = dict(time=[], qpos=[], qvel=[], xpos=[], energy=[], com=[], ncon=[])
    if contacts:
        rows["contacts"] = []

    def record():
        probe.qpos[:] = d.qpos
        probe.qvel[:] = d.qvel
        probe.ctrl[:] = d.ctrl
        probe.time = d.time
        mujoco.mj_forward(m, probe)
        rows["time"].append(d.time)
        rows["qpos"].append(d.qpos.copy())
        rows["qvel"].append(d.qvel.copy())
        rows["xpos"].append(probe.xpos[1:].copy())
        rows["energy"].append(probe.energy.copy())
        rows["com"].append(probe.subtree_com[1].copy())
        rows["ncon"].append(int(probe.ncon))
        if contacts:
            rows["contacts"].append([
                [int(c.geom1), int(c.geom2), float(c.dist), *c.pos.tolist(), *c.frame[:3].tolist()]
                for c in probe.contact[:probe.ncon]])

    record()
    for u in ctrl:
        if m.nu:
            d.ctrl[:] = u
        for _ in range(frame_skip):
            mujoco.mj_step(m, d)
            record()
    return rows


def spread(m, s, ctrl, base):
    """Per row and joint tree (a child of the world and its subtree): max |Δqpos|, |Δqvel|
    between the scenario and the runs with every initial qvel raised and lowered by
    PERTURBATION. Returns {tree root body: (dq, dv)} and the whole model's (dq, dv)."""
    trees = {}
    for j in range(m.njnt):
        b = int(m.jnt_bodyid[j])
        while m.body_parentid[b] != 0:
            b = int(m.body_parentid[b])
        nq = {0: 7, 1: 4}.get(int(m.jnt_type[j]), 1)
        nv = {0: 6, 1: 3}.get(int(m.jnt_type[j]), 1)
        q, v = trees.setdefault(b, ([], []))
        q += range(m.jnt_qposadr[j], m.jnt_qposadr[j] + nq)
        v += range(m.jnt_dofadr[j], m.jnt_dofadr[j] + nv)
    qb, vb = np.array(base["qpos"]), np.array(base["qvel"])
    dq, dv = np.zeros_like(qb), np.zeros_like(vb)
    for sign in (1.0, -1.0):
        qvel = np.asarray(s["initial_qvel"], float) + sign * PERTURBATION
        pert = rollout(m, s["initial_qpos"], qvel, ctrl, s["frame_skip"], False)
        dq = np.maximum(dq, np.abs(np.array(pert["qpos"]) - qb))
        dv = np.maximum(dv, np.abs(np.array(pert["qvel"]) - vb))
    per_tree = {b: (dq[:, q].max(axis=1), dv[:, v].max(axis=1)) for b, (q, v) in trees.items()}
    return per_tree, (dq.max(axis=1), dv.max(axis=1))


def window_rows(dq, dv):
    over = np.nonzero(np.maximum(dq, dv) > WINDOW_THRESHOLD)[0]
    return int(over[0]) - 1 if len(over) else len(dq) - 1


def window(m, time, per_tree, whole):
    rows = window_rows(*whole)
    out = dict(
        perturbation=PERTURBATION, threshold=WINDOW_THRESHOLD, rows=rows,
        seconds=float(f"{time[rows]:.10g}"),
        spread_qpos_end=float(f"{whole[0][-1]:.3g}"), spread_qvel_end=float(f"{whole[1][-1]:.3g}"),
        note=(f"every initial qvel raised, then lowered, by {PERTURBATION:g}: the runs agree with "
              f"this one to {WINDOW_THRESHOLD:g} in every qpos and qvel entry up to `seconds` "
              "(row `rows`); pointwise comparison is meaningful only inside this window. "
              "`trees` gives the window of each joint tree (a child of the world with its "
              "subtree) on its own coordinates."),
    )
    if len(per_tree) > 1:
        out["trees"] = []
        for b in sorted(per_tree):
            r = window_rows(*per_tree[b])
            out["trees"].append(dict(body=mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_BODY, b),
                                     rows=r, seconds=float(f"{time[r]:.10g}")))
    return out


def off_limits(m):
    """qpos0 with every limited hinge or slide that starts within 1e-3 of a range end moved
    0.05 inside: a start exactly on a limit makes a 1e-9 perturbation decide whether the limit
    row acts in the first step, which would leave no comparison window."""
    q = m.qpos0.copy()
    for j in range(m.njnt):
        if not m.jnt_limited[j] or m.jnt_type[j] not in (2, 3):
            continue
        a = m.jnt_qposadr[j]
        lo, hi = m.jnt_range[j]
        if q[a] > hi - 1e-3:
            q[a] = hi - 0.05
        elif q[a] < lo + 1e-3:
            q[a] = lo + 0.05
    return q


# ------------------------------------------------------------------------------ controls
def zeros(nu, n):
    return np.zeros((n, nu))


def constant(values, n):
    return np.tile(np.asarray(values, float), (n, 1))


def sine(nu, n, env_dt, freq, amp, lag):
    """ctrl_i(k) = amp·sin(2π·freq·k·env_dt − i·lag)."""
    t = np.arange(n)[:, None] * env_dt
    i = np.arange(nu)[None, :]
    return amp * np.sin(2 * math.pi * freq * t - i * lag)


def uniform(nu, n, seed, low=-1.0, high=1.0):
    return np.random.default_rng(seed).uniform(low, high, size=(n, nu))


def gait(n, env_dt, freq):
    """Ant trot: hips (even actuators) swing, ankles (odd) lift, diagonal legs in phase."""
    t = np.arange(n) * env_dt
    u = np.zeros((n, 8))
    for leg in range(4):
        phase = math.pi * (leg % 2) if leg in (0, 1) else math.pi * ((leg + 1) % 2)
        u[:, 2 * leg] = 0.6 * np.sin(2 * math.pi * freq * t + phase)
        u[:, 2 * leg + 1] = 0.6 * np.cos(2 * math.pi * freq * t + phase)
    return u


# ------------------------------------------------------------------------------ models
CHAIN = """<mujoco model="chain3">
  <!-- 3-link hinge chain hanging from the world; contact-free, undamped. -->
  <compiler angle="radian" inertiafromgeom="true"/>
  <option timestep="0.002" integrator="RK4" gravity="0 0 -9.81">
    <flag contact="disable"/>
  </option>
  <default>
    <joint type="hinge" damping="0" armature="0" stiffness="0" limited="false"/>
    <geom type="capsule" size="0.05" density="1000" contype="0" conaffinity="0"/>
    <motor gear="1" ctrllimited="false"/>
  </default>
  <worldbody>
    <body name="link1" pos="0 0 2">
      <joint name="j1" axis="0 1 0" pos="0 0 0"/>
      <geom name="g1" fromto="0 0 0 0 0 -0.5"/>
      <body name="link2" pos="0 0 -0.5">
        <joint name="j2" axis="0 1 0" pos="0 0 0"/>
        <geom name="g2" fromto="0 0 0 0 0 -0.5"/>
        <body name="link3" pos="0 0 -0.5">
          <joint name="j3" axis="0 1 0" pos="0 0 0"/>
          <geom name="g3" fromto="0 0 0 0 0 -0.5"/>
          <site name="tip" pos="0 0 -0.5"/>
        </body>
      </body>
    </body>
  </worldbody>
  <actuator>
    <motor name="m1" joint="j1"/>
    <motor name="m2" joint="j2"/>
    <motor name="m3" joint="j3"/>
  </actuator>
</mujoco>
"""


def pair_scene(model, bodies, statics, integrator="RK4"):
    """Free bodies (name, pos, euler in degrees, geom attributes) over static world geoms."""
    world = "\n".join(f'    <geom name="{n}" {attrs}/>' for n, attrs in statics)
    free = "\n".join(
        f'    <body name="{n}" pos="{pos}" euler="{euler}">\n      <freejoint/>\n'
        f'      <geom name="{n}_geom" {attrs}/>\n    </body>' for n, pos, euler, attrs in bodies)
    return (f'<mujoco model="{model}">\n  <option timestep="0.002" integrator="{integrator}"/>\n'
            f'  <default>\n    <geom friction="0.8 0.02 0.002" density="500"/>\n  </default>\n'
            f'  <worldbody>\n{world}\n{free}\n  </worldbody>\n</mujoco>\n')


# Capsules and boxes against boxes, as on the gap terrain: across a box edge, flat on a face,
# onto a corner, on a tilted face; box on box flat (4 contacts), rotated (clipped faces), on an
# edge and on a corner; a box stacked on a free box. One row of bodies per y (1 m apart).
CAPSULE_BOX = pair_scene("capsule_box", [
    ("across_edge", "0.55 0 0.16", "0 80 0", 'type="capsule" size="0.05 0.3"'),
    ("flat", "0 1 0.16", "0 90 20", 'type="capsule" size="0.05 0.2"'),
    ("corner", "0.95 1.95 0.25", "30 40 0", 'type="capsule" size="0.04 0.15"'),
    ("tilted_face", "0 3 0.3", "0 90 0", 'type="capsule" size="0.05 0.2"'),
], [
    ("platform", 'type="box" pos="0 0 0" size="0.6 0.4 0.1"'),
    ("platform2", 'type="box" pos="0 1 0" size="0.6 0.4 0.1"'),
    ("platform3", 'type="box" pos="0 2 0" size="0.9 0.4 0.1"'),
    ("ramp", 'type="box" pos="0 3 0" size="0.6 0.4 0.1" euler="8 0 0"'),
])

BOX_BOX = pair_scene("box_box", [
    ("flat", "0 0 0.2", "0 0 0", 'type="box" size="0.1 0.1 0.08"'),
    ("rotated", "0 1 0.22", "0 0 30", 'type="box" size="0.15 0.1 0.08"'),
    ("edge", "0 2 0.3", "40 0 10", 'type="box" size="0.1 0.08 0.06"'),
    ("corner", "0.1 3 0.35", "35 30 10", 'type="box" size="0.1 0.1 0.1"'),
    ("stack_low", "0 4 0.2", "0 0 0", 'type="box" size="0.15 0.15 0.08"'),
    ("stack_high", "0.03 4 0.42", "0 0 15", 'type="box" size="0.08 0.08 0.08"'),
], [(f"platform{k}", f'type="box" pos="0 {k} 0" size="0.5 0.4 0.1"') for k in range(5)])

CYLINDER = pair_scene("cylinder_pairs", [
    ("on_box_flat", "0 0 0.2", "0 0 0", 'type="cylinder" size="0.1 0.05"'),
    ("on_box_tilted", "0 1 0.3", "30 10 0", 'type="cylinder" size="0.08 0.08"'),
    ("on_box_side", "0 2 0.22", "90 0 0", 'type="cylinder" size="0.06 0.15"'),
    ("on_capsule", "0 3 0.25", "0 20 0", 'type="cylinder" size="0.1 0.05"'),
    ("on_cylinder", "0 4 0.3", "10 0 0", 'type="cylinder" size="0.08 0.05"'),
    ("sphere_on_cylinder", "0.05 5 0.3", "0 0 0", 'type="sphere" size="0.06"'),
], [
    ("box0", 'type="box" pos="0 0 0" size="0.5 0.4 0.1"'),
    ("box1", 'type="box" pos="0 1 0" size="0.5 0.4 0.1"'),
    ("box2", 'type="box" pos="0 2 0" size="0.5 0.4 0.1"'),
    ("capsule3", 'type="capsule" pos="0 3 0.1" size="0.05 0.5" euler="0 90 0"'),
    ("cylinder4", 'type="cylinder" pos="0 4 0.1" size="0.15 0.1"'),
    ("cylinder5", 'type="cylinder" pos="0 5 0.1" size="0.15 0.1"'),
])

ELLIPSOID = pair_scene("ellipsoid_pairs", [
    ("on_box", "0 0 0.25", "20 10 0", 'type="ellipsoid" size="0.1 0.07 0.05"'),
    ("on_capsule", "0 1 0.25", "0 10 30", 'type="ellipsoid" size="0.1 0.07 0.05"'),
    ("on_ellipsoid", "0.02 2 0.3", "10 0 0", 'type="ellipsoid" size="0.08 0.06 0.05"'),
    ("on_cylinder", "0 3 0.3", "0 20 0", 'type="ellipsoid" size="0.1 0.07 0.05"'),
    ("sphere_on_ellipsoid", "0.03 4 0.3", "0 0 0", 'type="sphere" size="0.06"'),
], [
    ("box0", 'type="box" pos="0 0 0" size="0.5 0.4 0.1"'),
    ("capsule1", 'type="capsule" pos="0 1 0.1" size="0.05 0.5" euler="0 90 0"'),
    ("ellipsoid2", 'type="ellipsoid" pos="0 2 0.1" size="0.2 0.15 0.08"'),
    ("cylinder3", 'type="cylinder" pos="0 3 0.1" size="0.15 0.1"'),
    ("ellipsoid4", 'type="ellipsoid" pos="0 4 0.1" size="0.2 0.15 0.08"'),
])


def repo_file(path):
    with open(os.path.join(REPO, path)) as f:
        return f.read()


def pair_qvel(nbodies, seed):
    """Each free body slides (0.3 m/s) and spins a little, so friction is exercised."""
    rng = np.random.default_rng(seed)
    v = []
    for _ in range(nbodies):
        v += [0.3, 0.1 * rng.uniform(-1, 1), 0.0, *rng.uniform(-1, 1, 3).tolist()]
    return v


# ------------------------------------------------------------------------------ scenarios
def scenarios():
    """(name, description, (xml source, xml), frame_skip, env steps, control(m, env_dt, n),
    initial qvel(m) or None, significant digits, record contacts, initial qpos (list, f(m)
    or None for qpos0))."""
    hopper = ("tests/mujoco/models/hopper.xml", repo_file("tests/mujoco/models/hopper.xml"))
    ant = ("tests/mujoco/models/ant.xml", repo_file("tests/mujoco/models/ant.xml"))
    swimmer = ("tests/mujoco/models/swimmer.xml", repo_file("tests/mujoco/models/swimmer.xml"))
    walker = ("assets/seeds/hopper/walker2d.xml", repo_file("assets/seeds/hopper/walker2d.xml"))
    gap = ("assets/robots/gap.xml", repo_file("assets/robots/gap.xml"))
    tree = ("tests/mujoco/models/tree15.xml", repo_file("tests/mujoco/models/tree15.xml"))
    pendulum = "tests/data/mjcf/gymnasium/inverted_double_pendulum.xml"
    pendulum = (pendulum, repo_file(pendulum))
    inline = "inline (this file, key 'xml')"
    return [
        ("a_chain3_swing", "3-link planar hinge chain (all axes y), released from rest at "
         "q=(0.8,0,0) rad, gravity only, RK4 dt=0.002, 2000 steps (4 s).",
         (inline, CHAIN), 1, 2000, lambda m, dt, n: zeros(3, n), None, 8, False, [0.8, 0, 0]),
        ("b_chain3_torque", "3-link planar hinge chain, from rest hanging straight down (q=0), "
         "constant motor torques (6, -3, 1.5) N m, RK4 dt=0.002, 2000 steps.",
         (inline, CHAIN), 1, 2000, lambda m, dt, n: constant([6, -3, 1.5], n), None, 8, False,
         None),
        ("c_hopper_zero", "gymnasium hopper.xml, zero control, default initial state, 1000 env "
         "steps x frame_skip 4.", hopper, 4, 1000, lambda m, dt, n: zeros(3, n), None, 8, False,
         None),
        ("e_swimmer_wave", "gymnasium swimmer.xml, travelling-wave control "
         "ctrl_i = sin(2 pi 0.5 t - 0.6 i), 1000 env steps x frame_skip 4 (40 s).", swimmer, 4,
         1000, lambda m, dt, n: sine(2, n, dt, 0.5, 1.0, 0.6), None, 8, False, None),
        ("f_ant_zero", "gymnasium ant.xml, zero control, default initial state, 500 env steps "
         "x frame_skip 5 (25 s).", ant, 5, 500, lambda m, dt, n: zeros(8, n), None, 8, False,
         None),
        ("g_hopper_sine", "gymnasium hopper.xml under ctrl_i = 0.8 sin(2 pi 2 t - i pi/3): "
         "lands at 0.07 s and is driven on the floor, 250 env steps x 4 (2 s).", hopper, 4, 250,
         lambda m, dt, n: sine(3, n, dt, 2.0, 0.8, math.pi / 3), None, 12, False, off_limits),
        ("h_hopper_random", "gymnasium hopper.xml under uniform random control in [-1, 1] "
         "(numpy default_rng(18)), 250 env steps x 4 (2 s).", hopper, 4, 250,
         lambda m, dt, n: uniform(3, n, 18), None, 12, False, off_limits),
        ("i_walker_sine", "Walker2d (assets/seeds/hopper/walker2d.xml) under "
         "ctrl_i = 0.7 sin(2 pi 1.5 t - i pi/3), 250 env steps x 4 (2 s).", walker, 4, 250,
         lambda m, dt, n: sine(6, n, dt, 1.5, 0.7, math.pi / 3), None, 12, False, off_limits),
        ("j_walker_random", "Walker2d under uniform random control in [-1, 1] "
         "(numpy default_rng(19)), 250 env steps x 4 (2 s).", walker, 4, 250,
         lambda m, dt, n: uniform(6, n, 19), None, 12, False, off_limits),
        ("k_ant_gait", "gymnasium ant.xml under a trot (hips 0.6 sin, ankles 0.6 cos at 1 Hz, "
         "diagonal legs in phase), 100 env steps x 5 (5 s).", ant, 5, 100,
         lambda m, dt, n: gait(n, dt, 1.0), None, 12, False, off_limits),
        ("l_tree15_random", "15-body evolved-size design (physics::bench::tree_xml(15): free "
         "sphere torso, four limbs of hinged capsules, 14 motors) under uniform random "
         "control (default_rng(15)), 60 env steps x 5 (3 s).", tree, 5, 60,
         lambda m, dt, n: uniform(14, n, 15), None, 12, False, off_limits),
        ("m_gap_sine", "the gap robot (assets/robots/gap.xml: stick hopper on 60 terrain "
         "boxes) under ctrl = 0.9 sin(2 pi 1.5 t), capsule-box contacts, 250 env steps x 4 "
         "(2 s).", gap, 4, 250, lambda m, dt, n: sine(1, n, dt, 1.5, 0.9, 0.0), None, 12, True,
         None),
        ("n_capsule_box", "capsules dropped sliding onto boxes: across an edge, flat, onto a "
         "corner, on a tilted face (RK4, 1 s).", (inline, CAPSULE_BOX), 1, 500,
         lambda m, dt, n: zeros(0, n), lambda m: pair_qvel(4, 1), 12, True, None),
        ("o_box_box", "boxes dropped sliding onto boxes: flat, rotated 30 deg, on an edge, on a "
         "corner, and a box on a free box (RK4, 1 s).", (inline, BOX_BOX), 1, 500,
         lambda m, dt, n: zeros(0, n), lambda m: pair_qvel(6, 2), 12, True, None),
        ("p_cylinder_pairs", "cylinders dropped sliding onto a box (flat, tilted, on its side), "
         "a capsule and a cylinder; a sphere onto a cylinder (RK4, 1 s).", (inline, CYLINDER),
         1, 500, lambda m, dt, n: zeros(0, n), lambda m: pair_qvel(6, 3), 12, True, None),
        ("q_ellipsoid_pairs", "ellipsoids dropped sliding onto a box, a capsule, an ellipsoid "
         "and a cylinder; a sphere onto an ellipsoid (RK4, 1 s).", (inline, ELLIPSOID), 1, 500,
         lambda m, dt, n: zeros(0, n), lambda m: pair_qvel(5, 4), 12, True, None),
        ("r_double_pendulum_passive", "gymnasium inverted_double_pendulum.xml: one motor (the "
         "cart slider) for three joints, both hinges passive; hanging down, released at rest "
         "from hinge angles (pi + 0.3, -0.2) rad, zero control, 300 env steps x 5 (RK4, 15 s).",
         pendulum, 5, 300, lambda m, dt, n: zeros(1, n), None, 12, False,
         [0.0, math.pi + 0.3, -0.2]),
    ]


def euler_end(xml, qpos, qvel, ctrl, frame_skip):
    """The final qpos (full precision) of the same run with the Euler integrator."""
    m = mujoco.MjModel.from_xml_string(xml.replace('integrator="RK4"', 'integrator="Euler"'))
    rows = rollout(m, qpos, qvel, ctrl, frame_skip, False)
    return rows["qpos"][-1].tolist()


def build(entry):
    (name, desc, (source, xml), frame_skip, n_env, control, qvel_fn, sig, contacts,
     q0) = entry
    m = mujoco.MjModel.from_xml_string(xml)
    m.opt.enableflags |= int(mujoco.mjtEnableBit.mjENBL_ENERGY)
    env_dt = m.opt.timestep * frame_skip
    ctrl = np.round(np.asarray(control(m, env_dt, n_env), float).reshape(n_env, m.nu), 6) + 0.0
    qpos = m.qpos0.copy() if q0 is None else np.asarray(q0(m) if callable(q0) else q0, float)
    qvel = np.zeros(m.nv) if qvel_fn is None else np.asarray(qvel_fn(m), float)
    s = dict(
        scenario=name, description=desc, mujoco_version=mujoco.__version__,
        generator="tests/mujoco/references.py", xml_source=source,
        xml_sha256=hashlib.sha256(xml.encode()).hexdigest(), xml=xml,
        runtime_model_changes=["opt.enableflags |= mjENBL_ENERGY (energy bookkeeping only; no "
                               "effect on dynamics)"],
        opt=options(m), model=model_summary(m), frame_skip=frame_skip, n_env_steps=n_env,
        n_physics_steps=n_env * frame_skip, env_dt=env_dt, significant_digits=sig,
        initial_qpos=qpos.tolist(), initial_qvel=qvel.tolist(), ctrl=ctrl.tolist(),
    )
    rows = rollout(m, qpos, qvel, ctrl, frame_skip, contacts)
    per_tree, whole = spread(m, s, ctrl, rows)
    s["window"] = window(m, rows["time"], per_tree, whole)
    if 'integrator="RK4"' in xml and name.startswith(("a_", "b_")):
        s["checks"] = dict(euler_qpos_end=euler_end(xml, qpos, qvel, ctrl, frame_skip))
    s["time"] = rounded(rows["time"], 10)
    for key in ("qpos", "qvel", "xpos", "energy", "com"):
        s[key] = rounded(rows[key], sig)
    s["ncon"] = rows["ncon"]
    if contacts:
        s["contacts"] = [[[c[0], c[1], *rounded(c[2:], sig)] for c in row]
                         for row in rows["contacts"]]
    return s


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--set", choices=["reference", "features"], default="reference",
                    help="reference: the rollouts of tests/data/reference (default); features: "
                         "the articulated feature models of tests/data/articulated")
    ap.add_argument("--outdir", help="output directory (default: the set's tests/data folder)")
    ap.add_argument("--only", default="", help="comma-separated scenario names (reference set)")
    args = ap.parse_args()
    if args.set == "features":
        features.write(args.outdir or os.path.join(REPO, "tests", "data", "articulated"))
        return
    args.outdir = args.outdir or os.path.join(REPO, "tests", "data", "reference")
    only = {n for n in args.only.split(",") if n}
    os.makedirs(args.outdir, exist_ok=True)
    known = [e[0] for e in scenarios()]
    unknown = only - set(known)
    if unknown:
        sys.exit(f"unknown scenario(s) {sorted(unknown)}; known: {known}")
    for entry in scenarios():
        if only and entry[0] not in only:
            continue
        s = build(entry)
        path = os.path.join(args.outdir, entry[0] + ".json")
        with open(path, "w") as f:
            json.dump(s, f, separators=(",", ":"))
        w = s["window"]
        print(f"wrote {path} ({os.path.getsize(path) / 1e3:.0f} kB): window {w['seconds']:g} s "
              f"of {s['time'][-1]:g} s, max contacts {max(s['ncon'])}", flush=True)


if __name__ == "__main__":
    main()
