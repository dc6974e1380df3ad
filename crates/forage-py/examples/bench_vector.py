#!/usr/bin/env python3
"""Throughput of forage.vector.ForagingVectorEnv (a benchmark, not a test).

For each N, runs N envs under uniform random actions in [-1, 1] (drawn in numpy,
cost included), autoreset next_step, for about --seconds after a warm-up, and
prints the median of --repeats repeats: env-steps/s (one env-step = one macro step
= 2/3 s simulated, 40 physics steps at 60 Hz), robot-steps/s (× robots) and
simulated robot-seconds per wall second (robot-steps/s × 2/3 s), the figure that
compares with VMAS's env-steps/s × agents × 0.1 s.

    python crates/forage-py/examples/bench_vector.py --num-envs 1 64 1024 --engine rapier fast
"""
import argparse
import json
import statistics
import time

import numpy as np

from forage.vector import ForagingVectorEnv


def measure(n, engine, threads, seconds, repeats, robots):
    v = ForagingVectorEnv(n, autoreset_mode="next_step", engine=engine, threads=threads, robots=robots)
    rng = np.random.default_rng(0)
    v.reset(seed=0)
    for _ in range(2):
        v.step(rng.uniform(-1, 1, size=(n, 3)))
    rates = []
    for _ in range(repeats):
        steps, t0 = 0, time.perf_counter()
        while True:
            v.step(rng.uniform(-1, 1, size=(n, 3)))
            steps += 1
            if time.perf_counter() - t0 >= seconds and steps >= 2:
                break
        rates.append(n * steps / (time.perf_counter() - t0))
    return statistics.median(rates), v.scenario.macro_step


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--num-envs", type=int, nargs="+", default=[1, 64, 1024])
    ap.add_argument("--engine", nargs="+", default=["rapier", "fast"])
    ap.add_argument("--threads", type=int, nargs="+", default=[0], help="0 = one per core")
    ap.add_argument("--robots", type=int, default=3)
    ap.add_argument("--seconds", type=float, default=3.0)
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--json")
    a = ap.parse_args()
    out = []
    print(f"{'engine':>7} {'threads':>7} {'envs':>5} {'env-steps/s':>12} {'robot-steps/s':>14} {'robot-s/s':>10}")
    for engine in a.engine:
        for threads in a.threads:
            for n in a.num_envs:
                r, dt = measure(n, engine, threads, a.seconds, a.repeats, a.robots)
                row = dict(engine=engine, threads=threads, num_envs=n, env_steps_per_s=r,
                           robot_steps_per_s=r * a.robots, robot_seconds_per_s=r * a.robots * dt)
                out.append(row)
                print(f"{engine:>7} {threads:>7} {n:>5} {r:>12.0f} {r * a.robots:>14.0f} {r * a.robots * dt:>10.0f}", flush=True)
    if a.json:
        with open(a.json, "w") as f:
            json.dump(out, f, indent=1)


if __name__ == "__main__":
    main()
