#!/usr/bin/env python3
"""Side-by-side physics throughput: real MuJoCo (pip `mujoco`) against our backends.

Runs, in one session on the same machine:
  1. `morphogen bench physics --export DIR` to get the benchmark robots' XML files (the
     built-in hopper, ant, swimmer and the generated 4/9/15/30-body trees), or --xml FILES;
  2. MuJoCo on each file with the same control pattern as `physics::bench` (one uniform random
     control in ctrlrange per env step, held for frame_skip physics steps via
     `mj_step(nstep=frame_skip)`, reset every 1000 env steps), timed in thread CPU time;
  3. `morphogen bench physics --backend B --xml FILES --json` for every backend asked for;
and prints physics steps/s of each and the ratio ours/MuJoCo, plus the fitted exponent of the
cost per physics step against body count over the generated trees. MuJoCo is measured before
and after our runs (--reps rounds, interleaved) and the median is used, because the machine
is shared and its speed drifts.

Usage:
  python3 benches/mujoco_speed.py --morphogen target/release/morphogen \
      [--backends rapier,articulated] [--seconds 2] [--reps 3] [--frame-skip 4] \
      [--xml a.xml b.xml] [--json out.json] [--markdown]
Needs `pip install mujoco==4.0.1 numpy`.
"""
import argparse
import json
import math
import os
import statistics
import subprocess
import sys
import tempfile
import time

import numpy as np

os.environ.setdefault("MUJOCO_GL", "disable")
import mujoco  # noqa: E402

EPISODE = 1000


def mujoco_rate(path, seconds, frame_skip, seed):
    """Physics steps per thread-CPU second of MuJoCo on one file."""
    model = mujoco.MjModel.from_xml_path(path)
    data = mujoco.MjData(model)
    rng = np.random.default_rng(seed)
    lo = np.where(model.actuator_ctrllimited > 0, model.actuator_ctrlrange[:, 0], -1.0)
    hi = np.where(model.actuator_ctrllimited > 0, model.actuator_ctrlrange[:, 1], 1.0)
    ctrl = rng.uniform(lo, hi, size=(EPISODE, model.nu))
    steps = 0
    k = 0
    t0 = time.thread_time()
    elapsed = 0.0
    while elapsed < seconds:
        for _ in range(50):
            if k == EPISODE:
                mujoco.mj_resetData(model, data)
                k = 0
            if model.nu:
                data.ctrl[:] = ctrl[k]
            mujoco.mj_step(model, data, nstep=frame_skip)
            steps += frame_skip
            k += 1
        elapsed = time.thread_time() - t0
    integrator = mujoco.mjtIntegrator(model.opt.integrator).name
    return dict(physics_steps_per_s=steps / elapsed, nbody=model.nbody - 1, nv=model.nv,
                timestep=model.opt.timestep, integrator=integrator)


def ours(morphogen, backend, files, seconds, frame_skip):
    cmd = [morphogen, "bench", "physics", "--backend", backend, "--seconds", str(seconds),
           "--frame-skip", str(frame_skip), "--json", "--xml", *files]
    p = subprocess.run(cmd, capture_output=True, text=True)
    if p.returncode != 0:
        return None, p.stderr.strip() or p.stdout.strip()
    return json.loads(p.stdout), None


def fit_exponent(bodies, rates):
    """Least-squares slope of log(cost per step) against log(body count)."""
    if len(bodies) < 2:
        return None
    x = np.log(np.asarray(bodies, float))
    y = np.log(1.0 / np.asarray(rates, float))
    return float(np.polyfit(x, y, 1)[0])


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--morphogen", default=os.path.join("target", "release", "morphogen"))
    ap.add_argument("--backends", default="rapier,articulated")
    ap.add_argument("--seconds", type=float, default=2.0)
    ap.add_argument("--reps", type=int, default=3)
    ap.add_argument("--frame-skip", type=int, default=4)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--xml", nargs="*", default=None)
    ap.add_argument("--json", default=None, help="write all numbers to this file")
    ap.add_argument("--markdown", action="store_true", help="print a Markdown table")
    args = ap.parse_args()

    if not os.path.exists(args.morphogen):
        sys.exit(f"morphogen binary not found at {args.morphogen} (build with cargo build --release)")
    tmp = tempfile.mkdtemp(prefix="mg_bench_")
    if args.xml:
        files = [os.path.abspath(f) for f in args.xml]
    else:
        out = subprocess.run([args.morphogen, "bench", "physics", "--export", tmp],
                             capture_output=True, text=True, check=True).stdout
        files = [line.strip() for line in out.splitlines() if line.strip()]
    names = [os.path.splitext(os.path.basename(f))[0] for f in files]
    backends = [b for b in args.backends.split(",") if b]

    load = [float(x) for x in open("/proc/loadavg").read().split()[:3]]
    mj = {n: [] for n in names}
    our = {b: {n: [] for n in names} for b in backends}
    errors = {}
    for rep in range(args.reps):
        for n, f in zip(names, files):
            mj[n].append(mujoco_rate(f, args.seconds, args.frame_skip, args.seed + rep))
        for b in backends:
            res, err = ours(args.morphogen, b, files, args.seconds, args.frame_skip)
            if err:
                errors[b] = err
                continue
            for r in res["robots"]:
                our[b][r["name"]].append(r)
        print(f"round {rep + 1}/{args.reps} done", file=sys.stderr, flush=True)
    load_end = [float(x) for x in open("/proc/loadavg").read().split()[:3]]

    rows = []
    for n in names:
        m = statistics.median(x["physics_steps_per_s"] for x in mj[n])
        row = dict(name=n, bodies=mj[n][0]["nbody"], dofs=mj[n][0]["nv"], timestep=mj[n][0]["timestep"],
                   integrator=mj[n][0]["integrator"], mujoco_physics_steps_per_s=m,
                   mujoco_env_steps_per_s=m / args.frame_skip)
        for b in backends:
            if our[b][n]:
                o = statistics.median(x["physics_steps_per_s"] for x in our[b][n])
                row[f"{b}_physics_steps_per_s"] = o
                row[f"{b}_ratio"] = o / m
        rows.append(row)

    trees = [r for r in rows if r["name"].startswith("tree")]
    exps = {"mujoco": fit_exponent([r["bodies"] for r in trees], [r["mujoco_physics_steps_per_s"] for r in trees])}
    for b in backends:
        t = [r for r in trees if f"{b}_physics_steps_per_s" in r]
        exps[b] = fit_exponent([r["bodies"] for r in t], [r[f"{b}_physics_steps_per_s"] for r in t])

    meta = dict(mujoco=mujoco.__version__, frame_skip=args.frame_skip, seconds=args.seconds, reps=args.reps,
                loadavg_start=load, loadavg_end=load_end, errors=errors, exponents=exps)
    if args.json:
        with open(args.json, "w") as fh:
            json.dump(dict(meta=meta, rows=rows), fh, indent=1)

    cols = ["robot", "bodies", "dofs", "dt / integrator", "MuJoCo phys/s"]
    for b in backends:
        cols += [f"{b} phys/s", f"{b}/MuJoCo"]
    sep = "|" if args.markdown else " "
    print(sep.join(cols) if not args.markdown else "| " + " | ".join(cols) + " |")
    if args.markdown:
        print("|" + "---|" * len(cols))
    for r in rows:
        cells = [r["name"], str(r["bodies"]), str(r["dofs"]), f"{r['timestep']} {r['integrator'][6:]}",
                 f"{r['mujoco_physics_steps_per_s']:,.0f}"]
        for b in backends:
            if f"{b}_ratio" in r:
                cells += [f"{r[f'{b}_physics_steps_per_s']:,.0f}", f"{r[f'{b}_ratio']:.3f}"]
            else:
                cells += ["-", "-"]
        print("| " + " | ".join(cells) + " |" if args.markdown else "  ".join(cells))
    print()
    print("cost-per-step exponent vs body count (trees): " +
          ", ".join(f"{k} {v:.2f}" if v is not None else f"{k} -" for k, v in exps.items()))
    print(f"load average {load} -> {load_end}; MuJoCo {mujoco.__version__}; frame skip {args.frame_skip}; "
          f"{args.reps} rounds x {args.seconds} s, medians")
    for b, e in errors.items():
        print(f"backend {b} failed: {e}")


if __name__ == "__main__":
    main()
