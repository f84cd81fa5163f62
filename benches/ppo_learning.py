#!/usr/bin/env python3
"""A/B learning comparisons of PPO settings: trains every (robot, policy, variant, seed) with
`rl/examples/learn_curve.rs`, evaluating at the given step counts, and prints one markdown table
per robot and policy (mean ± sample std over seeds of the deterministic evaluation return, and
the training throughput).

Each run is one training of the largest step count (the learning rate anneals over it) with
evaluations at every listed count: 5 deterministic episodes, evaluation seed 2024. Results are
appended to --out as JSON lines; jobs already there are skipped, so an interrupted sweep
resumes.

Usage:
  python3 benches/ppo_learning.py --learn-curve target/release/examples/learn_curve \
      --robot hopper:assets/seeds/hopper/gym_hopper.xml --robot ant:assets/seeds/ant/gym_ant.xml \
      --policy graph --variant 'base={}' --variant 'shared={"gnn_shared_trunk":true}' \
      --seeds 1,2,3 --steps 150000,300000 --out results.jsonl
  python3 benches/ppo_learning.py --out results.jsonl --table      # tables only
  python3 benches/ppo_learning.py --out results.jsonl --table --compare base,shared

--compare A,B adds, per robot, policy and step count, Welch's two-sample t-test of B's against
A's per-seed evaluation returns (two-sided p; p > 0.05 = no difference shown at that budget).
"""
import argparse
import json
import math
import os
import re
import statistics
import subprocess
import sys

LINE = re.compile(
    r"steps (\d+) train_return (\S+) train_len \S+ eval_return (\S+) ± (\S+) eval_distance (\S+)"
    r" ± \S+ eval_len (\S+) fps (\S+) rollout_s (\S+) update_s (\S+)"
)


def job_key(robot, policy, variant, seed):
    return f"{robot}|{policy}|{variant}|{seed}"


def load(path):
    rows = []
    if os.path.exists(path):
        with open(path) as f:
            rows = [json.loads(line) for line in f if line.strip()]
    return rows


def run_job(args, robot, xml, policy, variant, config, seed):
    cmd = [args.learn_curve, robot, xml, policy, str(seed), args.steps, config]
    print("+", " ".join(cmd), file=sys.stderr, flush=True)
    out = subprocess.run(cmd, check=True, capture_output=True, text=True).stdout
    points = []
    for line in out.splitlines():
        m = LINE.search(line)
        if m:
            s, tr, er, es, ed, el, fps, ro, up = m.groups()
            points.append({
                "steps": int(s), "train_return": float(tr), "eval_return": float(er),
                "eval_return_std": float(es), "eval_distance": float(ed),
                "eval_len": float(el), "fps": float(fps), "rollout_s": float(ro),
                "update_s": float(up),
            })
    return {"robot": robot, "xml": xml, "policy": policy, "variant": variant,
            "config": json.loads(config), "seed": seed, "points": points}


def mean_std(v):
    if not v:
        return "–"
    if len(v) == 1:
        return f"{v[0]:.0f}"
    return f"{statistics.mean(v):.0f} ± {statistics.stdev(v):.0f}"


def betacf(a, b, x):
    """Continued fraction of the regularised incomplete beta function (Numerical Recipes)."""
    qab, qap, qam = a + b, a + 1.0, a - 1.0
    c, d = 1.0, 1.0 - qab * x / qap
    d = 1.0 / (d if abs(d) > 1e-300 else 1e-300)
    h = d
    for m in range(1, 300):
        m2 = 2 * m
        for aa in (m * (b - m) * x / ((qam + m2) * (a + m2)),
                   -(a + m) * (qab + m) * x / ((a + m2) * (qap + m2))):
            d = 1.0 + aa * d
            d = 1.0 / (d if abs(d) > 1e-300 else 1e-300)
            c = 1.0 + aa / c
            c = c if abs(c) > 1e-300 else 1e-300
            h *= d * c
        if abs(d * c - 1.0) < 1e-12:
            break
    return h


def betainc(a, b, x):
    """Regularised incomplete beta I_x(a, b)."""
    if x <= 0.0 or x >= 1.0:
        return max(0.0, min(1.0, x))
    lbeta = math.lgamma(a + b) - math.lgamma(a) - math.lgamma(b)
    front = math.exp(lbeta + a * math.log(x) + b * math.log(1.0 - x))
    if x < (a + 1.0) / (a + b + 2.0):
        return front * betacf(a, b, x) / a
    return 1.0 - front * betacf(b, a, 1.0 - x) / b


def welch(a, b):
    """Welch's t statistic of mean(b) − mean(a), its degrees of freedom and two-sided p."""
    va, vb = statistics.variance(a) / len(a), statistics.variance(b) / len(b)
    t = (statistics.mean(b) - statistics.mean(a)) / math.sqrt(va + vb)
    df = (va + vb) ** 2 / (va ** 2 / (len(a) - 1) + vb ** 2 / (len(b) - 1))
    return t, df, betainc(df / 2.0, 0.5, df / (df + t * t))


def compare(rows, base, cand):
    print(f"\nWelch t-test, {cand} vs {base} (per-seed eval returns)\n")
    print("| robot | policy | steps | " + base + " mean | " + cand + " mean | difference | t | df | p |")
    print("|" + " --- |" * 9)
    for robot, policy in sorted({(r["robot"], r["policy"]) for r in rows}):
        rs = [r for r in rows if r["robot"] == robot and r["policy"] == policy]
        budgets = sorted({p["steps"] for r in rs for p in r["points"]})
        for steps in budgets:
            vals = {v: [p["eval_return"] for r in rs if r["variant"] == v
                        for p in r["points"] if p["steps"] == steps] for v in (base, cand)}
            a, b = vals[base], vals[cand]
            if len(a) < 2 or len(b) < 2:
                continue
            t, df, p = welch(a, b)
            ma, mb = statistics.mean(a), statistics.mean(b)
            print(f"| {robot} | {policy} | {steps // 1000} k | {ma:.0f} | {mb:.0f} | {mb - ma:+.0f} "
                  f"| {t:+.2f} | {df:.1f} | {p:.2f} |")


def tables(rows, variant_order):
    groups = {}
    for r in rows:
        groups.setdefault((r["robot"], r["policy"]), []).append(r)
    for (robot, policy), rs in groups.items():
        budgets = sorted({p["steps"] for r in rs for p in r["points"]})
        variants = [v for v in variant_order if any(r["variant"] == v for r in rs)]
        variants += sorted({r["variant"] for r in rs} - set(variants))
        print(f"\n{robot}, {policy} policy (eval return, mean ± std over seeds; per seed in brackets)\n")
        head = ["variant"] + [f"{b // 1000} k" for b in budgets] + ["train env-steps/s", "update s per 100 k"]
        print("| " + " | ".join(head) + " |")
        print("|" + " --- |" * len(head))
        for v in variants:
            runs = sorted((r for r in rs if r["variant"] == v), key=lambda r: r["seed"])
            cells = [v]
            for b in budgets:
                vals = [p["eval_return"] for r in runs for p in r["points"] if p["steps"] == b]
                per = ", ".join(f"{x:.0f}" for x in vals)
                cells.append(f"{mean_std(vals)} ({per})")
            last = [r["points"][-1] for r in runs if r["points"]]
            cells.append(f"{statistics.median(p['fps'] for p in last):.0f}" if last else "–")
            ups = [p["update_s"] / p["steps"] * 1e5 for p in last]
            cells.append(f"{statistics.median(ups):.1f}" if ups else "–")
            print("| " + " | ".join(cells) + " |")


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--learn-curve", help="path of the learn_curve example binary")
    ap.add_argument("--robot", action="append", default=[], help="TASK:XML")
    ap.add_argument("--policy", action="append", default=[], help="graph or mlp")
    ap.add_argument("--variant", action="append", default=[], help="NAME=JSON PpoConfig overrides")
    ap.add_argument("--seeds", default="1,2,3")
    ap.add_argument("--steps", default="150000,300000")
    ap.add_argument("--out", required=True, help="JSON-lines results file (appended)")
    ap.add_argument("--table", action="store_true", help="only print the tables")
    ap.add_argument("--compare", help="A,B: Welch t-test of variant B against variant A")
    args = ap.parse_args()
    variants = [v.split("=", 1) for v in args.variant]
    if not args.table:
        if not args.learn_curve:
            ap.error("--learn-curve is needed to run jobs")
        done = {job_key(r["robot"], r["policy"], r["variant"], r["seed"]) for r in load(args.out)}
        for seed in [int(s) for s in args.seeds.split(",")]:
            for robot_xml in args.robot:
                robot, xml = robot_xml.split(":", 1)
                for policy in args.policy:
                    for name, config in variants:
                        if job_key(robot, policy, name, seed) in done:
                            continue
                        row = run_job(args, robot, xml, policy, name, config, seed)
                        with open(args.out, "a") as f:
                            f.write(json.dumps(row) + "\n")
    tables(load(args.out), [n for n, _ in variants])
    if args.compare:
        base, cand = args.compare.split(",", 1)
        compare(load(args.out), base, cand)


if __name__ == "__main__":
    main()
