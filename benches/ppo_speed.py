#!/usr/bin/env python3
"""PPO training throughput against the simulator's, side by side in one session.

For every robot file, policy and build of `morphogen`, in interleaved rounds:
  1. `morphogen bench physics --xml FILE --json` of the first build (one thread, random
     controls): env-steps/s;
  2. `morphogen train TASK --xml FILE --policy P --steps N --eval-every 0 --json` under
     `/usr/bin/time -v` (all cores; the PPO settings are the defaults unless --config):
     `env_steps_per_s` of the run's summary (`train_fps` in summaries from before that field)
     and the peak resident set size;
and prints, per robot, policy and build, the medians over the rounds and the ratio train/physics as a
markdown table. The machine load (1-minute average) is printed before and after: `bench
physics` reports thread CPU time but `train` wall-clock time, so only a quiet machine gives a
fair ratio. So the table also gives train's env-steps per CPU-second (user + system time of all
its threads) and that ratio: on an idle machine the 2-thread wall-clock ratio lies between it and
twice it.

Usage:
  python3 benches/ppo_speed.py --morphogen target/release/morphogen [--morphogen before=OTHER] \
      --robot hopper:assets/seeds/hopper/gym_hopper.xml --robot ant:assets/seeds/ant/gym_ant.xml \
      [--policy graph --policy mlp] [--steps 40960] [--rounds 3] [--config PPO.json] \
      [--variant 'two-trunks={"gnn_shared_trunk":false}' --variant 'default={}']

Each --variant NAME=JSON (PpoConfig overrides) is run with every build, side by side; without
one, train runs with --config (or the defaults).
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
        [args.builds[0][1], "bench", "physics", "--xml", xml, "--seconds", str(args.physics_seconds), "--json"],
        check=True, capture_output=True, text=True).stdout
    return json.loads(out)["robots"][0]["env_steps_per_s"]


def train(args, binary, config, task, xml, policy, out_dir):
    cmd = ["/usr/bin/time", "-v", binary, "train", task, "--xml", xml, "--policy", policy,
           "--steps", str(args.steps), "--seed", "1", "--out", out_dir, "--eval-every", "0",
           "--eval-episodes", "1", "--quiet", "--json"]
    if config:
        cmd += ["--config", config]
    res = subprocess.run(cmd, check=True, capture_output=True, text=True)
    summary = json.loads(res.stdout)
    rss_kb = int(re.search(r"Maximum resident set size \(kbytes\): (\d+)", res.stderr).group(1))
    cpu = sum(float(re.search(rf"{k} time \(seconds\): ([\d.]+)", res.stderr).group(1))
              for k in ("User", "System"))
    return summary.get("env_steps_per_s", summary["train_fps"]), rss_kb / 1024.0, args.steps / cpu


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--morphogen", action="append", required=True,
                    help="[NAME=]PATH of a morphogen binary (repeat to compare builds)")
    ap.add_argument("--robot", action="append", required=True, help="TASK:XML")
    ap.add_argument("--policy", action="append", default=[])
    ap.add_argument("--steps", type=int, default=40960)
    ap.add_argument("--rounds", type=int, default=3)
    ap.add_argument("--physics-seconds", type=float, default=2.0)
    ap.add_argument("--config", help="PPO config JSON for train (default: the defaults)")
    ap.add_argument("--variant", action="append", default=[],
                    help="NAME=JSON PpoConfig overrides (repeat to compare configurations)")
    args = ap.parse_args()
    policies = args.policy or ["graph", "mlp"]
    args.builds = [b.split("=", 1) if "=" in b else (b, b) for b in args.morphogen]
    print(f"load before: {os.getloadavg()[0]:.2f}")
    phys, rates, cpu_rates, rss = {}, {}, {}, {}
    with tempfile.TemporaryDirectory() as tmp:
        runs = []
        for name, binary in args.builds:
            if not args.variant:
                runs.append((name, binary, args.config))
            for v in args.variant:
                vname, vjson = v.split("=", 1)
                path = os.path.join(tmp, f"{vname}.json")
                with open(path, "w") as f:
                    f.write(vjson)
                runs.append((f"{name} {vname}" if len(args.builds) > 1 else vname, binary, path))
        args.runs = [name for name, _, _ in runs]
        for r in range(args.rounds):
            for robot in args.robot:
                task, xml = robot.split(":", 1)
                phys.setdefault(xml, []).append(physics(args, xml))
                for p in policies:
                    for i, (name, binary, config) in enumerate(runs):
                        out = os.path.join(tmp, f"{task}-{p}-{i}-{r}")
                        rate, mb, per_cpu = train(args, binary, config, task, xml, p, out)
                        rates.setdefault((xml, p, name), []).append(rate)
                        cpu_rates.setdefault((xml, p, name), []).append(per_cpu)
                        rss.setdefault((xml, p, name), []).append(mb)
    print(f"load after: {os.getloadavg()[0]:.2f}\n")
    print("| robot | policy | build | physics env-steps/s (1 thread) | train env-steps/s (2 threads) | ratio "
          "| train env-steps per CPU-s | ratio per CPU-s | peak RSS (MB) |")
    print("| --- | --- | --- | --- | --- | --- | --- | --- | --- |")
    for robot in args.robot:
        _, xml = robot.split(":", 1)
        ph = statistics.median(phys[xml])
        for p in policies:
            for name in args.runs:
                key = (xml, p, name)
                tr = statistics.median(rates[key])
                per = ", ".join(f"{x:.0f}" for x in rates[key])
                cpu = statistics.median(cpu_rates[key])
                print(f"| `{xml}` | {p} | {name} | {ph:.0f} | {tr:.0f} ({per}) | {tr / ph:.2f} "
                      f"| {cpu:.0f} | {cpu / ph:.2f} | {max(rss[key]):.0f} |")


if __name__ == "__main__":
    main()
