#!/usr/bin/env python3
"""PPO training throughput against the simulator's, side by side in one session.

For every robot file and policy, in interleaved rounds:
  1. `morphogen bench physics --xml FILE --json` (one thread, random controls): env-steps/s;
  2. `morphogen train TASK --xml FILE --policy P --steps N --eval-every 0 --json` under
     `/usr/bin/time -v` (all cores; the PPO settings are the defaults unless --config):
     `env_steps_per_s` of the run's summary and the peak resident set size;
and prints, per robot and policy, the medians over the rounds and the ratio train/physics as a
markdown table. The machine load (1-minute average) is printed before and after: `bench
physics` reports thread CPU time but `train` wall-clock time, so only a quiet machine gives a
fair ratio.

Usage:
  python3 benches/ppo_speed.py --morphogen target/release/morphogen \
      --robot hopper:assets/seeds/hopper/gym_hopper.xml --robot ant:assets/seeds/ant/gym_ant.xml \
      [--policy graph --policy mlp] [--steps 40960] [--rounds 3] [--config PPO.json]
"""
import argparse
import json
import os
import re
import statistics
import subprocess
import tempfile


def physics(args, xml):
    out = subprocess.run(
        [args.morphogen, "bench", "physics", "--xml", xml, "--seconds", str(args.physics_seconds), "--json"],
        check=True, capture_output=True, text=True).stdout
    return json.loads(out)["robots"][0]["env_steps_per_s"]


def train(args, task, xml, policy, out_dir):
    cmd = ["/usr/bin/time", "-v", args.morphogen, "train", task, "--xml", xml, "--policy", policy,
           "--steps", str(args.steps), "--seed", "1", "--out", out_dir, "--eval-every", "0",
           "--eval-episodes", "1", "--quiet", "--json"]
    if args.config:
        cmd += ["--config", args.config]
    res = subprocess.run(cmd, check=True, capture_output=True, text=True)
    summary = json.loads(res.stdout)
    rss_kb = int(re.search(r"Maximum resident set size \(kbytes\): (\d+)", res.stderr).group(1))
    return summary["env_steps_per_s"], rss_kb / 1024.0


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--morphogen", required=True)
    ap.add_argument("--robot", action="append", required=True, help="TASK:XML")
    ap.add_argument("--policy", action="append", default=[])
    ap.add_argument("--steps", type=int, default=40960)
    ap.add_argument("--rounds", type=int, default=3)
    ap.add_argument("--physics-seconds", type=float, default=2.0)
    ap.add_argument("--config", help="PPO config JSON for train (default: the defaults)")
    args = ap.parse_args()
    policies = args.policy or ["graph", "mlp"]
    print(f"load before: {os.getloadavg()[0]:.2f}")
    phys, rates, rss = {}, {}, {}
    with tempfile.TemporaryDirectory() as tmp:
        for r in range(args.rounds):
            for robot in args.robot:
                task, xml = robot.split(":", 1)
                phys.setdefault(xml, []).append(physics(args, xml))
                for p in policies:
                    rate, mb = train(args, task, xml, p, os.path.join(tmp, f"{task}-{p}-{r}"))
                    rates.setdefault((xml, p), []).append(rate)
                    rss.setdefault((xml, p), []).append(mb)
    print(f"load after: {os.getloadavg()[0]:.2f}\n")
    print("| robot | policy | physics env-steps/s (1 thread) | train env-steps/s (2 threads) | ratio | peak RSS (MB) |")
    print("| --- | --- | --- | --- | --- | --- |")
    for robot in args.robot:
        _, xml = robot.split(":", 1)
        ph = statistics.median(phys[xml])
        for p in policies:
            tr = statistics.median(rates[(xml, p)])
            per = ", ".join(f"{x:.0f}" for x in rates[(xml, p)])
            print(f"| `{xml}` | {p} | {ph:.0f} | {tr:.0f} ({per}) | {tr / ph:.2f} | {max(rss[(xml, p)]):.0f} |")


if __name__ == "__main__":
    main()
