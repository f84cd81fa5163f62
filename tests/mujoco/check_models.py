#!/usr/bin/env python3
"""Load MJCF files and our canonical output of them in real MuJoCo and compare.

Usage: check_models.py MANIFEST.json

The manifest (written by the Rust test `mjcf/tests/mujoco_check.rs`) lists entries
  {"name": ..., "original": path, "canonical": path, "ours": path-to-our-Model-as-JSON}.
For every entry this script loads the original and the canonical XML in MuJoCo and checks
  1. our compiled model (the JSON) against MuJoCo's compilation of the original:
     sizes, body frames, masses, COM frames, principal inertias, joints, qpos0, geoms,
     actuators, height-field data, options;
  2. MuJoCo's compilation of our canonical XML against MuJoCo's compilation of the original:
     nq, nv, nu, body masses and inertias (and the rest of the list above).
It prints one table row per file and exits with status 1 if anything differs.
"""

import json
import sys

import numpy as np
import mujoco

REL = 1e-9  # relative tolerance (the compilers do the same arithmetic; this absorbs printing)
ABS = 1e-12


def close(a, b, rel=REL, abs_=ABS):
    a = np.asarray(a, dtype=float)
    b = np.asarray(b, dtype=float)
    if a.shape != b.shape:
        return False, float("inf")
    if a.size == 0:
        return True, 0.0
    err = np.abs(a - b)
    ok = np.all(err <= abs_ + rel * np.abs(b))
    return bool(ok), float(err.max())


def quat_close(a, b, tol=1e-9):
    """Quaternions equal up to sign (q and -q are the same rotation)."""
    a = np.asarray(a, dtype=float).reshape(-1, 4)
    b = np.asarray(b, dtype=float).reshape(-1, 4)
    if a.shape != b.shape:
        return False, float("inf")
    worst = 0.0
    for x, y in zip(a, b):
        worst = max(worst, min(np.abs(x - y).max(), np.abs(x + y).max()))
    return worst <= tol, float(worst)


class Report:
    def __init__(self, name):
        self.name = name
        self.problems = []
        self.max_mass_err = 0.0
        self.max_inertia_err = 0.0

    def check(self, what, ok_err):
        ok, err = ok_err
        if not ok:
            self.problems.append(f"{what}: max error {err:.3g}")
        return err

    def equal(self, what, a, b):
        if a != b:
            self.problems.append(f"{what}: {a!r} != {b!r}")


JOINT_TYPES = {"Free": 0, "Ball": 1, "Slide": 2, "Hinge": 3}
GEOM_TYPES = {"Plane": 0, "HField": 1, "Sphere": 2, "Capsule": 3, "Ellipsoid": 4,
              "Cylinder": 5, "Box": 6}
INTEGRATORS = {"Euler": 0, "Rk4": 1, "Implicit": 2, "ImplicitFast": 3}


def compare_ours(rep, ours, m):
    """Our compiled model (JSON of mjcf::Model) against MuJoCo's compilation."""
    rep.equal("nq", ours["nq"], m.nq)
    rep.equal("nv", ours["nv"], m.nv)
    rep.equal("nu", ours["nu"], m.nu)
    rep.equal("nbody", len(ours["bodies"]), m.nbody)
    rep.equal("njnt", len(ours["joints"]), m.njnt)
    rep.equal("ngeom", len(ours["geoms"]), m.ngeom)
    rep.equal("nhfield", len(ours["hfields"]), m.nhfield)
    if rep.problems:
        return
    b = ours["bodies"]
    rep.equal("body_parent", [x["parent"] for x in b], list(m.body_parentid))
    rep.check("body_pos", close([x["pos"] for x in b], m.body_pos))
    rep.check("body_quat", quat_close([x["quat"] for x in b], m.body_quat))
    rep.max_mass_err = rep.check("body_mass", close([x["mass"] for x in b], m.body_mass))
    rep.max_inertia_err = rep.check("body_inertia", close([x["inertia"] for x in b], m.body_inertia))
    rep.check("body_ipos", close([x["ipos"] for x in b], m.body_ipos))
    rep.check("body_iquat", quat_close([x["iquat"] for x in b], m.body_iquat, tol=1e-7))
    rep.check("body_gravcomp", close([x["gravcomp"] for x in b], m.body_gravcomp))
    j = ours["joints"]
    if j:
        rep.equal("jnt_type", [JOINT_TYPES[x["kind"]] for x in j], list(m.jnt_type))
        rep.equal("jnt_bodyid", [x["body"] for x in j], list(m.jnt_bodyid))
        rep.equal("jnt_qposadr", [x["qpos_adr"] for x in j], list(m.jnt_qposadr))
        rep.equal("jnt_dofadr", [x["dof_adr"] for x in j], list(m.jnt_dofadr))
        rep.check("jnt_pos", close([x["pos"] for x in j], m.jnt_pos))
        rep.check("jnt_axis", close([x["axis"] for x in j], m.jnt_axis))
        rep.equal("jnt_limited", [bool(x["limited"]) for x in j], [bool(v) for v in m.jnt_limited])
        rep.check("jnt_range", close([x["range"] for x in j], m.jnt_range))
        rep.check("jnt_stiffness", close([x["stiffness"] for x in j], m.jnt_stiffness))
        rep.check("jnt_margin", close([x["margin"] for x in j], m.jnt_margin))
        rep.check("jnt_solref", close([x["solref_limit"] for x in j], m.jnt_solref))
        rep.check("jnt_solimp", close([x["solimp_limit"] for x in j], m.jnt_solimp))
        dof_damping, dof_armature, dof_friction = [], [], []
        nv_of = {"Free": 6, "Ball": 3, "Slide": 1, "Hinge": 1}
        for x in j:
            for _ in range(nv_of[x["kind"]]):
                dof_damping.append(x["damping"])
                dof_armature.append(x["armature"])
                dof_friction.append(x["frictionloss"])
        rep.check("dof_damping", close(dof_damping, m.dof_damping))
        rep.check("dof_armature", close(dof_armature, m.dof_armature))
        rep.check("dof_frictionloss", close(dof_friction, m.dof_frictionloss))
        springref = []
        for x in j:
            if x["kind"] in ("Slide", "Hinge"):
                springref.append((x["qpos_adr"], x["springref"]))
        for adr, v in springref:
            rep.check(f"qpos_spring[{adr}]", close(v, m.qpos_spring[adr]))
    rep.check("qpos0", close(ours["qpos0"], m.qpos0))
    g = ours["geoms"]
    if g:
        rep.equal("geom_type", [GEOM_TYPES[x["kind"]] for x in g], list(m.geom_type))
        rep.equal("geom_bodyid", [x["body"] for x in g], list(m.geom_bodyid))
        # MuJoCo keeps leftovers in unused size entries; we zero them. Compare used entries.
        used = {0: 3, 1: 3, 2: 1, 3: 2, 4: 3, 5: 2, 6: 3}
        for i, x in enumerate(g):
            n = used[m.geom_type[i]]
            rep.check(f"geom_size[{i}]", close(x["size"][:n], m.geom_size[i][:n]))
        rep.check("geom_pos", close([x["pos"] for x in g], m.geom_pos))
        rep.check("geom_quat", quat_close([x["quat"] for x in g], m.geom_quat))
        rep.check("geom_friction", close([x["friction"] for x in g], m.geom_friction))
        rep.equal("geom_contype", [x["contype"] for x in g], list(m.geom_contype))
        rep.equal("geom_conaffinity", [x["conaffinity"] for x in g], list(m.geom_conaffinity))
        rep.equal("geom_condim", [x["condim"] for x in g], list(m.geom_condim))
        rep.equal("geom_priority", [x["priority"] for x in g], list(m.geom_priority))
        rep.check("geom_margin", close([x["margin"] for x in g], m.geom_margin))
        rep.check("geom_gap", close([x["gap"] for x in g], m.geom_gap))
        rep.check("geom_solref", close([x["solref"] for x in g], m.geom_solref))
        rep.check("geom_solimp", close([x["solimp"] for x in g], m.geom_solimp))
        rep.check("geom_solmix", close([x["solmix"] for x in g], m.geom_solmix))
        # MuJoCo stores rgba in float32.
        rep.check("geom_rgba", close([x["rgba"] for x in g], m.geom_rgba, rel=1e-6, abs_=1e-7))
    a = ours["actuators"]
    if a:
        rep.equal("actuator_trnid", [x["joint"] for x in a], [int(t[0]) for t in m.actuator_trnid])
        rep.check("actuator_gear", close([x["gear"] for x in a], m.actuator_gear))
        rep.equal("actuator_ctrllimited", [bool(x["ctrllimited"]) for x in a],
                  [bool(v) for v in m.actuator_ctrllimited])
        rep.check("actuator_ctrlrange", close([x["ctrlrange"] for x in a], m.actuator_ctrlrange))
        rep.equal("actuator_forcelimited", [bool(x["forcelimited"]) for x in a],
                  [bool(v) for v in m.actuator_forcelimited])
        rep.check("actuator_forcerange", close([x["forcerange"] for x in a], m.actuator_forcerange))
        rep.check("actuator_gainprm0", close([1.0] * len(a), m.actuator_gainprm[:, 0]))
        rep.equal("actuator_biastype", [0] * len(a), list(m.actuator_biastype))
        rep.equal("actuator_dyntype", [0] * len(a), list(m.actuator_dyntype))
    for i, h in enumerate(ours["hfields"]):
        rep.equal(f"hfield[{i}] nrow", h["nrow"], int(m.hfield_nrow[i]))
        rep.equal(f"hfield[{i}] ncol", h["ncol"], int(m.hfield_ncol[i]))
        rep.check(f"hfield[{i}] size", close(h["size"], m.hfield_size[i]))
        adr = int(m.hfield_adr[i])
        n = int(m.hfield_nrow[i] * m.hfield_ncol[i])
        rep.check(f"hfield[{i}] data", close(h["data"], m.hfield_data[adr:adr + n], rel=0, abs_=1e-7))
    o = ours["option"]
    rep.check("opt.timestep", close(o["timestep"], m.opt.timestep))
    rep.check("opt.gravity", close(o["gravity"], m.opt.gravity))
    rep.check("opt.wind", close(o["wind"], m.opt.wind))
    rep.check("opt.density", close(o["density"], m.opt.density))
    rep.check("opt.viscosity", close(o["viscosity"], m.opt.viscosity))
    rep.check("opt.impratio", close(o["impratio"], m.opt.impratio))
    rep.check("opt.tolerance", close(o["tolerance"], m.opt.tolerance))
    rep.equal("opt.iterations", o["iterations"], int(m.opt.iterations))
    rep.equal("opt.integrator", INTEGRATORS[o["integrator"]], int(m.opt.integrator))
    rep.equal("opt.cone", {"Pyramidal": 0, "Elliptic": 1}[o["cone"]], int(m.opt.cone))
    flags = int(m.opt.disableflags)
    rep.equal("flag contact", bool(o["disable_contact"]), bool(flags & mujoco.mjtDisableBit.mjDSBL_CONTACT))
    rep.equal("flag limit", bool(o["disable_limit"]), bool(flags & mujoco.mjtDisableBit.mjDSBL_LIMIT))
    rep.equal("flag gravity", bool(o["disable_gravity"]), bool(flags & mujoco.mjtDisableBit.mjDSBL_GRAVITY))
    excl = sorted(tuple(sorted(p)) for p in ours["contact_excludes"])
    mj_excl = []
    for sig in m.exclude_signature:
        mj_excl.append(tuple(sorted((int(sig) >> 16, int(sig) & 0xFFFF))))
    rep.equal("contact excludes", excl, sorted(mj_excl))


def compare_mujoco(rep, m0, m1):
    """MuJoCo's compilation of our canonical XML against its compilation of the original."""
    for attr in ("nq", "nv", "nu", "nbody", "njnt", "ngeom", "nsite", "nhfield", "ncam", "nlight",
                 "nsensor", "nmat", "ntex"):
        rep.equal(f"canonical {attr}", getattr(m1, attr), getattr(m0, attr))
    if rep.problems:
        return
    for attr in ("body_mass", "body_inertia", "body_ipos", "body_pos", "jnt_pos", "jnt_axis",
                 "jnt_range", "dof_damping", "dof_armature", "qpos0", "geom_pos", "geom_friction",
                 "geom_margin", "actuator_gear", "actuator_ctrlrange", "hfield_data", "site_pos"):
        rep.check(f"canonical {attr}", close(getattr(m1, attr), getattr(m0, attr)))
    for attr in ("body_quat", "body_iquat", "geom_quat", "site_quat", "cam_quat"):
        rep.check(f"canonical {attr}", quat_close(getattr(m1, attr), getattr(m0, attr), tol=1e-7))
    for attr in ("jnt_limited", "actuator_ctrllimited", "geom_contype", "geom_conaffinity",
                 "geom_condim", "body_parentid", "jnt_type", "geom_type"):
        rep.equal(f"canonical {attr}", list(getattr(m1, attr)), list(getattr(m0, attr)))


def main():
    if len(sys.argv) != 2:
        print(__doc__)
        return 2
    with open(sys.argv[1]) as f:
        manifest = json.load(f)
    print(f"MuJoCo {mujoco.__version__}: {len(manifest)} files")
    header = f"{'file':42} {'nq':>3} {'nv':>3} {'nu':>3} {'nbody':>5} {'mass':>9} {'mass err':>9} {'inert err':>9}  result"
    print(header)
    print("-" * len(header))
    failed = 0
    for entry in manifest:
        rep = Report(entry["name"])
        with open(entry["ours"]) as f:
            ours = json.load(f)
        try:
            m0 = mujoco.MjModel.from_xml_path(entry["original"])
        except Exception as e:  # noqa: BLE001 - report any MuJoCo load error
            rep.problems.append(f"MuJoCo cannot load the original: {e}")
            m0 = None
        try:
            m1 = mujoco.MjModel.from_xml_path(entry["canonical"])
        except Exception as e:  # noqa: BLE001
            rep.problems.append(f"MuJoCo cannot load our canonical XML: {e}")
            m1 = None
        if m0 is not None:
            compare_ours(rep, ours, m0)
            if m1 is not None:
                compare_mujoco(rep, m0, m1)
        ok = not rep.problems
        failed += not ok
        mass = sum(b["mass"] for b in ours["bodies"])
        print(f"{rep.name[:42]:42} {ours['nq']:>3} {ours['nv']:>3} {ours['nu']:>3} "
              f"{len(ours['bodies']):>5} {mass:>9.4f} {rep.max_mass_err:>9.1e} "
              f"{rep.max_inertia_err:>9.1e}  {'OK' if ok else 'MISMATCH'}")
        for p in rep.problems[:20]:
            print(f"    {p}")
    print(f"{len(manifest) - failed} of {len(manifest)} files match")
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
