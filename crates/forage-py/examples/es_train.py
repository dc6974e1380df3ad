#!/usr/bin/env python3
"""Train a small formation policy from Python with a numpy evolution strategy — no torch.

OpenAI-ES (Salimans et al. 2017): mirrored perturbations, centred-rank fitness
shaping, Adam on the mean with weight decay, over the flat parameter vector of a
`forage.Policy`. Every candidate of a generation plays the same `--episodes`
episodes (common random numbers; fresh ones each generation), all candidates at once
in one `forage.vector.ForagingVectorEnv` stepped in Rust. Progress is measured on
held-out episodes no generation trains on; the start and the end are saved as
forage JSON, which `forage eval --policy` runs:

    python crates/forage-py/examples/es_train.py --out runs/es
    forage eval --policy runs/es/start.json --engine fast --episodes 100 --seed 7
    forage eval --policy runs/es/policy.json --engine fast --episodes 100 --seed 7

Defaults: a 6 → 16 tanh → 3 network (163 parameters), population 32, 2 episodes of
the paper's 700 macro steps per candidate, 100 generations, the fast engine: about
6 minutes on 2 busy cores. What it learns in that budget is to bring the swarm to
the box (from never to 66–100 % of held-out episodes), not yet to push it home:
see docs/PYTHON.md for the measured runs.
"""
from __future__ import annotations

import argparse
import os
import time

import numpy as np

import forage
from forage.vector import ForagingVectorEnv


def centred_ranks(x: np.ndarray) -> np.ndarray:
    """Ranks scaled to [-0.5, 0.5] (ties broken by order): robust to the reward's scale."""
    r = np.empty(len(x))
    r[np.argsort(x, kind="stable")] = np.arange(len(x))
    return r / (len(x) - 1) - 0.5


def rollouts(venv: ForagingVectorEnv, policies, seeds) -> dict:
    """Play every policy on every episode seed; per-policy means of return, success
    and whether the swarm reached the box."""
    k, e = len(policies), len(seeds)
    assert venv.num_envs == k * e
    obs, _ = venv.reset(seed=[s for _ in range(k) for s in seeds])
    live = np.ones(k * e, dtype=bool)
    stats: list = [None] * (k * e)
    acts = np.zeros((k * e, 3))
    while live.any():
        for j, p in enumerate(policies):
            acts[j * e:(j + 1) * e] = p.act(obs[j * e:(j + 1) * e])
        obs, _, term, trunc, info = venv.step(acts)
        for i in np.flatnonzero(live & (term | trunc)):
            stats[i] = {key: info["episode_stats"][key][i] for key in ("return", "success", "reached_box_step")}
        live &= ~(term | trunc)
    ret = np.array([s["return"] for s in stats]).reshape(k, e)
    win = np.array([bool(s["success"]) for s in stats]).reshape(k, e)
    reach = np.array([s["reached_box_step"] >= 0 for s in stats]).reshape(k, e)
    return {"return": ret.mean(1), "success": win.mean(1), "reached": reach.mean(1)}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--out", default="runs/es", help="folder for start.json, policy.json and log.csv")
    ap.add_argument("--hidden", type=int, default=16)
    ap.add_argument("--population", type=int, default=32, help="even: mirrored pairs")
    ap.add_argument("--episodes", type=int, default=2, help="episodes per candidate and generation")
    ap.add_argument("--steps", type=int, default=700, help="macro steps per episode")
    ap.add_argument("--generations", type=int, default=100)
    ap.add_argument("--sigma", type=float, default=0.05, help="perturbation scale")
    ap.add_argument("--lr", type=float, default=0.02, help="Adam step size")
    ap.add_argument("--weight-decay", type=float, default=0.005)
    ap.add_argument("--heldout", type=int, default=32, help="held-out episodes for the progress line")
    ap.add_argument("--every", type=int, default=10, help="held-out check every N generations")
    ap.add_argument("--engine", default="fast", choices=["rapier", "fast"])
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--threads", type=int, default=0)
    a = ap.parse_args()
    if a.population % 2:
        ap.error("--population must be even (mirrored pairs)")

    os.makedirs(a.out, exist_ok=True)
    rng = np.random.default_rng(a.seed)
    base = forage.Policy(sizes=(6, a.hidden, 3), seed=a.seed)
    theta = base.params
    m, v = np.zeros_like(theta), np.zeros_like(theta)
    kw = dict(autoreset_mode="next_step", max_steps=a.steps, engine=a.engine, threads=a.threads)
    venv = ForagingVectorEnv(a.population * a.episodes, **kw)
    watch = ForagingVectorEnv(a.heldout, **kw)
    # Held-out episodes: the seeds `forage eval --seed 1000003` would run, never trained on
    # (training seeds come from forage.eval_seeds(a.seed, ...), another stream).
    heldout = forage.eval_seeds(1_000_003, a.heldout)
    train_seeds = iter(forage.eval_seeds(a.seed, a.generations * a.episodes))

    def check(g: int, t: float) -> str:
        h = rollouts(watch, [base.with_params(theta)], heldout)
        log.write(f"{g},,,{h['return'][0]},{h['success'][0]},{h['reached'][0]},{t:.1f}\n")
        log.flush()
        return (f"held-out ({a.heldout} ep.): return {h['return'][0]:7.1f}  success {100 * h['success'][0]:5.1f} %"
                f"  reached box {100 * h['reached'][0]:5.1f} %")

    meta = {"algorithm": "OpenAI-ES in numpy (crates/forage-py/examples/es_train.py)", "args": vars(a)}
    base.with_params(theta).save(os.path.join(a.out, "start.json"), metadata={**meta, "generation": 0})
    log = open(os.path.join(a.out, "log.csv"), "w")
    log.write("generation,mean_fitness,best_fitness,heldout_return,heldout_success,heldout_reached,seconds\n")
    print(f"{base.n_params} parameters, population {a.population}, {a.episodes} episode(s) x {a.steps} steps a candidate")
    t0 = time.time()
    print(f"gen   0  {check(0, 0.0)}", flush=True)
    for g in range(1, a.generations + 1):
        half = rng.standard_normal((a.population // 2, theta.size))
        eps = np.concatenate([half, -half])
        seeds = [next(train_seeds) for _ in range(a.episodes)]
        fit = rollouts(venv, [base.with_params(theta + a.sigma * e) for e in eps], seeds)["return"]
        grad = centred_ranks(fit) @ eps / (a.population * a.sigma) - a.weight_decay * theta
        m = 0.9 * m + 0.1 * grad
        v = 0.999 * v + 0.001 * grad**2
        theta = theta + a.lr * (m / (1 - 0.9**g)) / (np.sqrt(v / (1 - 0.999**g)) + 1e-8)
        dt = time.time() - t0
        log.write(f"{g},{fit.mean()},{fit.max()},,,,{dt:.1f}\n")
        line = f"gen {g:3d}  candidates' return mean {fit.mean():7.1f} best {fit.max():7.1f}  {dt:6.1f} s"
        if g % a.every == 0 or g == a.generations:
            line += "\n         " + check(g, time.time() - t0)
        print(line, flush=True)
    log.close()
    path = os.path.join(a.out, "policy.json")
    base.with_params(theta).save(path, metadata={**meta, "generation": a.generations,
                                                 "seconds": round(time.time() - t0, 1)})
    print(f"wrote {path} (and start.json, the generation-0 mean):\n"
          f"  forage eval --policy {path} --steps {a.steps} --engine {a.engine} --episodes 100 --seed 7")


if __name__ == "__main__":
    main()
