"""MuJoCo reference rollouts for the articulated backend's feature tests.

Writes tests/data/articulated/<name>.json for small models that exercise what the gymnasium
reference files do not: ball joints, slide joints with ref/springref, welded bodies, joint
offsets, dry friction, joint springs, ball limits (a), Euler and RK4; cylinders, ellipsoids,
boxes and spheres on a plane with condim 1/3/4/6, priority and solmix mixing (b); capsule
self-collision inside one tree (c); height-field terrain (d); box terrain (e).

Each file holds the XML, the initial state, the control (constant), and every `stride`-th
state (qpos, qvel, energy, ncon) of `mj_step` with MuJoCo 4.0.1.

Written by `tests/mujoco/references.py --set features [--outdir DIR]` (default DIR:
tests/data/articulated).
"""
import json
import os

import numpy as np

import mujoco

JOINTS = """<mujoco model="joints">
  <compiler angle="radian"/>
  <option timestep="0.002" integrator="{integ}"/>
  <worldbody>
    <body name="base" pos="0 0 1">
      <joint name="slide" type="slide" axis="1 0.2 0" ref="0.3" damping="0.5" armature="0.2"
             stiffness="20" springref="0.1" range="-0.2 0.5"/>
      <geom type="box" size="0.1 0.1 0.05" density="500"/>
      <body name="welded" pos="0.2 0 0" euler="0 0 0.5">
        <geom type="sphere" size="0.05" density="800"/>
        <body name="pend" pos="0 0 -0.1">
          <joint name="ball" type="ball" pos="0 0 0.05" damping="0.05" stiffness="2"
                 frictionloss="0.1" range="0 1.0"/>
          <geom type="capsule" fromto="0 0 0 0.1 0.2 -0.4" size="0.03"/>
          <body name="tip" pos="0.1 0.2 -0.4">
            <joint name="hinge" type="hinge" axis="1 1 0" pos="0.02 0 0" ref="0.4"
                   frictionloss="0.05" damping="0.02" armature="0.01" range="-0.5 1.5"/>
            <geom type="ellipsoid" size="0.05 0.08 0.12" pos="0 0 -0.1"/>
          </body>
        </body>
      </body>
    </body>
  </worldbody>
  <actuator>
    <motor joint="hinge" gear="2" ctrlrange="-1 1" forcerange="-0.5 0.5" forcelimited="true"/>
  </actuator>
</mujoco>
"""

PRIMITIVES = """<mujoco model="primitives">
  <compiler angle="radian"/>
  <option timestep="0.002" integrator="Euler"/>
  <default>
    <geom contype="1" conaffinity="2" friction="0.8 0.02 0.002"/>
  </default>
  <worldbody>
    <geom name="floor" type="plane" size="5 5 0.1" contype="2" conaffinity="1" friction="0.6 0.01 0.001"
          solref="0.015 1" solimp="0.9 0.95 0.002 0.5 2"/>
    <body name="cyl" pos="0 0 0.3" euler="0.3 0.2 0">
      <freejoint/>
      <geom type="cylinder" size="0.08 0.06" condim="3"/>
    </body>
    <body name="ell" pos="0.5 0 0.3" euler="0.1 -0.4 0.2">
      <freejoint/>
      <geom type="ellipsoid" size="0.1 0.07 0.05" condim="4"/>
    </body>
    <body name="box" pos="1 0 0.3" euler="0.2 0.3 0.1">
      <freejoint/>
      <geom type="box" size="0.08 0.06 0.04" condim="6" priority="1" solref="0.03 0.8"/>
    </body>
    <body name="ball" pos="1.5 0 0.3">
      <freejoint/>
      <geom type="sphere" size="0.07" condim="1" solmix="3" solimp="0.85 0.9 0.01 0.5 2"/>
    </body>
    <body name="caps" pos="2 0 0.3" euler="0.5 0 0">
      <freejoint/>
      <geom type="capsule" size="0.04 0.1" condim="3" margin="0.005" gap="0.002"/>
    </body>
  </worldbody>
</mujoco>
"""

SELF = """<mujoco model="selfcollide">
  <compiler angle="radian"/>
  <option timestep="0.002" integrator="Euler"/>
  <default>
    <joint type="hinge" axis="0 1 0" damping="0.05"/>
    <geom type="capsule" size="0.04" density="1000"/>
  </default>
  <worldbody>
    <geom name="floor" type="plane" size="5 5 0.1"/>
    <body name="l1" pos="0 0 1">
      <joint name="j1"/>
      <geom fromto="0 0 0 0.3 0 0"/>
      <body name="l2" pos="0.3 0 0">
        <joint name="j2"/>
        <geom fromto="0 0 0 0.3 0 0"/>
        <body name="l3" pos="0.3 0 0">
          <joint name="j3"/>
          <geom fromto="0 0 0 0.3 0 0"/>
          <body name="l4" pos="0.3 0 0">
            <joint name="j4"/>
            <geom fromto="0 0 0 0.3 0 0"/>
          </body>
        </body>
      </body>
    </body>
  </worldbody>
  <actuator>
    <motor joint="j2" gear="10"/>
    <motor joint="j3" gear="10"/>
    <motor joint="j4" gear="10"/>
  </actuator>
</mujoco>
"""

# 9 x 9 height field over 4 x 4 m: a flat plateau (z 0.3) for x < -0.5, a planar ramp down to
# flat ground (z 0) at x > 0.5; planar in each cell so the triangulation does not matter
HFIELD = """<mujoco model="hfield">
  <compiler angle="radian"/>
  <option timestep="0.002" integrator="Euler"/>
  <asset>
    <hfield name="terrain" nrow="9" ncol="9" size="2 2 0.3 0.1" elevation="{elev}"/>
  </asset>
  <worldbody>
    <geom name="ground" type="hfield" hfield="terrain" friction="1 0.005 0.0001"/>
    <body name="sphere" pos="-1.2 0.3 0.6">
      <freejoint/>
      <geom type="sphere" size="0.1"/>
    </body>
    <body name="capsule" pos="1.3 -0.6 0.3" euler="0 1.5 0.3">
      <freejoint/>
      <geom type="capsule" size="0.05 0.2"/>
    </body>
    <body name="boxy" pos="-1.0 -1.2 0.6" euler="0.1 0.05 0.4">
      <freejoint/>
      <geom type="box" size="0.1 0.08 0.06"/>
    </body>
  </worldbody>
</mujoco>
"""

BOXES = """<mujoco model="boxes">
  <compiler angle="radian"/>
  <option timestep="0.002" integrator="RK4"/>
  <worldbody>
    <geom name="platform" type="box" pos="0 0 -0.5" size="1 30 0.5"/>
    <geom name="low" type="box" pos="2.5 0 -1.0" size="1.5 30 0.5"/>
    <body name="capsule" pos="0.6 0 0.2" euler="0 1.4 0">
      <freejoint/>
      <geom type="capsule" size="0.05 0.3"/>
    </body>
    <body name="sphere" pos="-0.4 0.5 0.3">
      <freejoint/>
      <geom type="sphere" size="0.1"/>
    </body>
    <body name="block" pos="-0.3 -0.6 0.3" euler="0.2 0.1 0.3">
      <freejoint/>
      <geom type="box" size="0.1 0.1 0.1"/>
    </body>
  </worldbody>
</mujoco>
"""


def elevation():
    z = []
    for r in range(9):
        for c in range(9):
            x = -2.0 + 0.5 * c
            if x <= -0.5:
                v = 1.0
            elif x >= 0.5:
                v = 0.0
            else:
                v = 0.5 - x
            z.append(v)
    return " ".join(f"{v:g}" for v in z)


def rollout(name, xml, nsteps, stride, qpos=None, qvel=None, ctrl=None, note=""):
    m = mujoco.MjModel.from_xml_string(xml)
    m.opt.enableflags |= int(mujoco.mjtEnableBit.mjENBL_ENERGY)
    d = mujoco.MjData(m)
    if qpos is not None:
        d.qpos[:] = qpos
    if qvel is not None:
        d.qvel[:] = qvel
    if ctrl is not None:
        d.ctrl[:] = ctrl
    q0, v0 = d.qpos.copy(), d.qvel.copy()
    probe = mujoco.MjData(m)
    rows = dict(step=[], qpos=[], qvel=[], energy=[], ncon=[])

    def record(k):
        probe.qpos[:] = d.qpos
        probe.qvel[:] = d.qvel
        probe.ctrl[:] = d.ctrl
        mujoco.mj_forward(m, probe)
        rows["step"].append(k)
        rows["qpos"].append(d.qpos.tolist())
        rows["qvel"].append(d.qvel.tolist())
        rows["energy"].append(probe.energy.tolist())
        rows["ncon"].append(int(probe.ncon))

    record(0)
    for k in range(1, nsteps + 1):
        mujoco.mj_step(m, d)
        if k % stride == 0:
            record(k)
    return dict(name=name, note=note, mujoco_version=mujoco.__version__, xml=xml,
                nsteps=nsteps, stride=stride, initial_qpos=q0.tolist(), initial_qvel=v0.tolist(),
                ctrl=(d.ctrl.tolist() if m.nu else []),
                body_mass=m.body_mass.tolist(), **rows)


def write(out):
    """Writes every feature file into `out`."""
    os.makedirs(out, exist_ok=True)
    files = []
    for integ in ["Euler", "RK4"]:
        xml = JOINTS.format(integ=integ)
        m = mujoco.MjModel.from_xml_string(xml)
        d = mujoco.MjData(m)
        q = d.qpos.copy()
        q[0] = 0.35
        quat = np.zeros(4)
        mujoco.mju_axisAngle2Quat(quat, np.array([0.6, 0.8, 0.0]), 0.7)
        q[1:5] = quat
        q[5] = 0.9
        v = np.array([0.3, 1.0, -0.5, 2.0, -1.0])
        files.append(rollout(f"joints_{integ.lower()}", xml, 1500, 5, q, v, [0.8],
                             "ball/slide/hinge, welded body, joint offsets, ref/springref, "
                             "springs, damping, armature, frictionloss, ball and hinge limits, "
                             "forcerange"))
    files.append(rollout("primitives_plane", PRIMITIVES, 1000, 5,
                         note="cylinder, ellipsoid, box, sphere, capsule dropped on a plane; "
                              "condim 1/3/4/6, priority, solmix, margin/gap"))
    m = mujoco.MjModel.from_xml_string(SELF)
    d = mujoco.MjData(m)
    files.append(rollout("self_collision", SELF, 1500, 5, None, None, [1.0, 1.0, 1.0],
                         "4-link hinge chain folding onto itself (capsule-capsule contacts "
                         "inside one tree) and onto the floor"))
    files.append(rollout("hfield_drop", HFIELD.format(elev=elevation()), 1000, 5,
                         note="sphere, capsule and box dropped on a plateau/ramp height field"))
    files.append(rollout("box_terrain", BOXES, 750, 5,
                         note="capsule across a box edge, sphere and box on a box platform"))
    for f in files:
        path = os.path.join(out, f["name"] + ".json")
        with open(path, "w") as fh:
            json.dump(f, fh, separators=(",", ":"))
        print(f"wrote {path} ({os.path.getsize(path) / 1e3:.0f} kB), final ncon {f['ncon'][-1]}")
