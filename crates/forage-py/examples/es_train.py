#!/usr/bin/env python3
"""Train a small formation policy from Python with a numpy evolution strategy — no torch.

Antithetic-sampling ES (Salimans et al. 2017) with centred-rank fitness shaping and
Adam, over the flat parameter vector of a `forage.Policy`, every candidate scored on
the same `--episodes` episodes of one generation (common random numbers) in one
`forage.vector.ForagingVectorEnv` of population × episodes envs stepped in Rust.
The result is forage's JSON, which `forage eval --policy` runs:

    python crates/forage-py/examples/es_train.py --out runs/es
    forage eval --policy runs/es/policy.json --steps 300 --engine fast

Defaults: a 6 → 16 tanh → 3 network (163 parameters), population 16, 4 episodes of
300 macro steps (200 s) per candidate, 40 generations, the fast engine — a few
minutes on 2 cores.
"""
from __future__ import annotations

import argparse
import json
import os
import time

import numpy as np

import forage
from forage.vector import ForagingVectorEnv


def centred_ranks(x: np.ndarray) -> np.ndarray:
    r = np.empty(len(x))
    r[np.argsort(x)] = np.arange(len(x))
    return r / (len(x) - 1) - 0.5


def rollouts(venv: ForagingVectorEnv, policies, episodes: int, seed: int) -> np.ndarray:
    """Mean return of each policy over `episodes` episodes (the same seeds for all)."""
    n = len(policies) * episodes
    seeds = [seed + (i % episodes) for i in range(n)]
    obs, _ = venv.reset(seed=seeds)
    ret = np.zeros(n)
    live = np.ones(n, dtype=bool)
    acts = np.zeros((n, 3))
    while live.any():
        for k, p in enumerate(policies):
            rows = slice(k * episodes, (k + 1) * episodes)
            acts[rows] = p.act(obs[rows])
        obs, rew, term, trunc, _ = venv.step(acts)
        ret += np.where(live, rew, 0.0)
        live &= ~(term | trunc)
    return ret.reshape(len(policies), episodes).mean(axis=1)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--out", default="runs/es", help="folder for policy.json and log.csv")
    ap.add_argument("--hidden", type=int, default=16)
    ap.add_argument("--population", type=int, default=16, help="even: antithetic pairs")
    ap.add_argument("--episodes", type=int, default=4, help="episodes per candidate")
    ap.add_argument("--steps", type=int, default=300, help="macro steps per episode")
    ap.add_argument("--generations", type=int, default=40)
    ap.add_argument("--sigma", type=float, default=0.1)
    ap.add_argument("--lr", type=float, default=0.05)
    ap.add_argument("--engine", default="fast", choices=["rapier", "fast"])
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--threads", type=int, default=0)
    a = ap.parse_args()
    assert a.population % 2 == 0, "--population must be even"

    os.makedirs(a.out, exist_ok=True)
    rng = np.random.default_rng(a.seed)
    base = forage.Policy(sizes=(6, a.hidden, 3), seed=a.seed)
    theta = base.params
    m = np.zeros_like(theta)
    v = np.zeros_like(theta)
    venv = ForagingVectorEnv(
        a.population * a.episodes, autoreset_mode="next_step", max_steps=a.steps,
        engine=a.engine, threads=a.threads,
    )
    # Held-out episodes to watch progress on (never trained on).
    watch = ForagingVectorEnv(16, autoreset_mode="next_step", max_steps=a.steps, engine=a.engine, threads=a.threads)
    log = open(os.path.join(a.out, "log.csv"), "w")
    log.write("generation,mean_fitness,best_fitness,heldout_return,seconds\n")
    t0 = time.time()
    print(f"{base.n_params} parameters, population {a.population}, {a.episodes} episodes x {a.steps} steps")
    for g in range(a.generations):
        eps = rng.standard_normal((a.population // 2, theta.size))
        eps = np.concatenate([eps, -eps])
        cands = [base.with_params(theta + a.sigma * e) for e in eps]
        fit = rollouts(venv, cands, a.episodes, seed=10_000 * (a.seed + 1) + a.episodes * g)
        grad = centred_ranks(fit) @ eps / (a.population * a.sigma)
        # Adam ascent on the smoothed objective.
        m = 0.9 * m + 0.1 * grad
        v = 0.999 * v + 0.001 * grad**2
        mh, vh = m / (1 - 0.9 ** (g + 1)), v / (1 - 0.999 ** (g + 1))
        theta = theta + a.lr * mh / (np.sqrt(vh) + 1e-8)
        held = None
        if g % 5 == 4 or g == a.generations - 1:
            held = rollouts(watch, [base.with_params(theta)], 16, seed=999_000)[0]
        dt = time.time() - t0
        print(f"gen {g + 1:3d}  fitness mean {fit.mean():8.1f}  best {fit.max():8.1f}"
              + (f"  held-out return {held:8.1f}" if held is not None else "") + f"  {dt:6.1f} s", flush=True)
        log.write(f"{g + 1},{fit.mean()},{fit.max()},{'' if held is None else held},{dt:.1f}\n")
    log.close()
    path = os.path.join(a.out, "policy.json")
    base.with_params(theta).save(path, metadata={
        "algorithm": "numpy antithetic ES (crates/forage-py/examples/es_train.py)",
        "args": vars(a), "generations": a.generations, "seconds": round(time.time() - t0, 1),
    })
    print(f"wrote {path}: evaluate with  forage eval --policy {path} --steps {a.steps} --engine {a.engine}")


if __name__ == "__main__":
    main()
