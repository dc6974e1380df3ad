#!/usr/bin/env python3
"""The Rust default trainer's recipe in Python: pycma's sep-CMA-ES over a forage.Policy.

`forage train`'s default is sep-CMA-ES (diagonal covariance, Ros & Hansen 2008):
population 8, sigma0 0.1, a 6 -> 64 tanh -> 64 tanh -> 3 tanh network, 3 episodes a
candidate (every candidate the same 3 each generation: common random numbers),
fitness the mean return, a budget of simulated macro steps on the fast engine,
and the best of its validations kept. This script is that recipe with pycma
(`cma.CMAEvolutionStrategy(..., {"CMA_diagonal": True})`) doing the search and
`forage.vector.ForagingVectorEnv` playing every candidate's episodes at once in
Rust:

    pip install cma
    python crates/forage-py/examples/pycma_sepcma.py --out runs/pycma
    forage eval --policy runs/pycma/best.json --episodes 1000 --seed 4

It writes `best.json` (of the `--finalists` means with the best validations —
success, then return, on `--validate-episodes` episodes no generation trains on —
the one that scores best on `--final-episodes` fresh episodes at the end, as
`forage train` ships), `mean.json` (the last mean) and `log.csv`. The search is pycma's own, not a copy of forage's
(its step-size and learning rates are pycma's defaults for a diagonal
covariance), so the same seed does not give the Rust run's numbers. What it
reaches and how long it takes on this machine: docs/PYTHON.md.
"""
from __future__ import annotations

import argparse
import os
import time

import numpy as np

import forage
from forage.vector import ForagingVectorEnv


def play(venv: ForagingVectorEnv, policies, seeds) -> tuple:
    """Every policy on every episode seed: (mean return, success rate) per policy,
    and the macro steps simulated."""
    k, e = len(policies), len(seeds)
    assert venv.num_envs == k * e
    obs, _ = venv.reset(seed=[s for _ in range(k) for s in seeds])
    live = np.ones(k * e, dtype=bool)
    ret, win = np.zeros(k * e), np.zeros(k * e)
    acts = np.zeros((k * e, 3))
    steps = 0
    while live.any():
        for j, p in enumerate(policies):
            acts[j * e:(j + 1) * e] = p.act(obs[j * e:(j + 1) * e])
        obs, _, term, trunc, info = venv.step(acts)
        steps += int(live.sum())
        for i in np.flatnonzero(live & (term | trunc)):
            ret[i] = info["episode_stats"]["return"][i]
            win[i] = info["episode_stats"]["success"][i]
        live &= ~(term | trunc)
    return ret.reshape(k, e).mean(1), win.reshape(k, e).mean(1), steps


def main() -> None:
    import cma  # pip install cma

    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--out", default="runs/pycma", help="folder for best.json, mean.json and log.csv")
    ap.add_argument("--max-sim-steps", type=int, default=12_000_000, help="budget in simulated macro steps")
    ap.add_argument("--popsize", type=int, default=8)
    ap.add_argument("--sigma0", type=float, default=0.1)
    ap.add_argument("--episodes", type=int, default=3, help="episodes a candidate and generation")
    ap.add_argument("--hidden", default="64,64", help="hidden layer widths")
    ap.add_argument("--steps", type=int, default=700, help="macro steps an episode (the paper's 700)")
    ap.add_argument("--validate-every", type=int, default=10, help="generations between validations")
    ap.add_argument("--validate-episodes", type=int, default=24)
    ap.add_argument("--finalists", type=int, default=5,
                    help="the best this many validated means are re-scored at the end (forage train's default)")
    ap.add_argument("--final-episodes", type=int, default=100,
                    help="fresh validation episodes of that re-scoring")
    ap.add_argument("--target", type=float, default=0.0,
                    help="stop once a validation reaches this success rate (0: spend the budget)")
    ap.add_argument("--engine", default="fast", choices=["rapier", "fast"])
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--threads", type=int, default=0)
    a = ap.parse_args()

    os.makedirs(a.out, exist_ok=True)
    hidden = [int(h) for h in a.hidden.split(",") if h]
    sizes = [6, *hidden, 3]
    base = forage.Policy(sizes=sizes, activations=["tanh"] * (len(sizes) - 1), seed=a.seed)
    es = cma.CMAEvolutionStrategy(base.params, a.sigma0, {
        "CMA_diagonal": True, "popsize": a.popsize, "seed": a.seed, "verbose": -9})
    # Ended envs start their next episode and run on unused until the slowest
    # ends (a vector env steps all of them): only live steps count as spent.
    kw = dict(autoreset_mode="next_step", max_steps=a.steps, engine=a.engine, threads=a.threads)
    venv = ForagingVectorEnv(a.popsize * a.episodes, **kw)
    check = ForagingVectorEnv(a.validate_episodes, **kw)
    # Training and validation seeds come from two streams forage eval's held-out
    # seeds (--seed 4, 11, 1000003, ...) are not drawn from.
    train_seeds = iter(forage.eval_seeds(a.seed * 7919 + 1, 10**7))
    val_seeds = forage.eval_seeds(a.seed * 7919 + 2, a.validate_episodes)
    final_seeds = forage.eval_seeds(a.seed * 7919 + 3, a.final_episodes)
    meta = {"algorithm": "sep-CMA-ES by pycma (crates/forage-py/examples/pycma_sepcma.py)",
            "args": vars(a), "cma_version": cma.__version__}
    log = open(os.path.join(a.out, "log.csv"), "w")
    log.write("generation,sim_steps,mean_return,best_return,val_success,val_return,seconds\n")
    best = (-1.0, -np.inf)
    # The best validated means: ((success, return), generation, params, steps then).
    finalists = []
    spent, gen, t0 = 0, 0, time.time()
    while spent < a.max_sim_steps:
        gen += 1
        xs = es.ask()
        seeds = [next(train_seeds) for _ in range(a.episodes)]
        fit, _, n = play(venv, [base.with_params(np.asarray(x)) for x in xs], seeds)
        spent += n
        es.tell(xs, list(-fit))  # pycma minimises
        val = ""
        if gen % a.validate_every == 0:
            mean = base.with_params(es.mean)
            ret, win, n = play(check, [mean], val_seeds)
            spent += n
            best = max(best, (win[0], ret[0]))
            finalists.append(((win[0], ret[0]), gen, np.array(es.mean), spent))
            finalists = sorted(finalists, key=lambda f: f[0], reverse=True)[:max(a.finalists, 1)]
            val = f"{win[0]},{ret[0]}"
        t = time.time() - t0
        log.write(f"{gen},{spent},{fit.mean()},{fit.max()},{val or ','},{t:.1f}\n")
        log.flush()
        if val:
            print(f"gen {gen:5d}  {spent / 1e6:6.2f} M steps  {t:7.1f} s  candidates' return {fit.mean():7.1f}  "
                  f"validation: success {100 * win[0]:5.1f} %  (best {100 * best[0]:5.1f} %)", flush=True)
            if a.target > 0 and best[0] >= a.target:
                break
    log.close()
    base.with_params(es.mean).save(os.path.join(a.out, "mean.json"),
                                   metadata={**meta, "generation": gen, "sim_steps": spent})
    if not finalists:  # never validated: the last mean is the best known
        finalists = [((0.0, -np.inf), gen, np.array(es.mean), spent)]
    # A 24-episode validation flatters whichever mean it happened to favour: the
    # finalists are re-scored on fresh episodes and the best of those is shipped,
    # as forage train does (its --finalists and --final-episodes).
    final = ForagingVectorEnv(a.final_episodes, **kw)
    scored = []
    for val, g, x, at in finalists:
        ret, win, n = play(final, [base.with_params(x)], final_seeds)
        spent += n
        scored.append(((win[0], ret[0]), val, g, x, at))
    (fwin, fret), val, g, x, at = max(scored, key=lambda f: f[0])
    base.with_params(x).save(os.path.join(a.out, "best.json"), metadata={
        **meta, "generation": g, "sim_steps": at, "sim_steps_total": spent,
        "validation": {"success": val[0], "return": val[1]},
        "final": {"success": fwin, "return": fret, "episodes": a.final_episodes}})
    print(f"finalists re-scored on {a.final_episodes} episodes: generation {g} shipped "
          f"({100 * fwin:.1f} %, validation {100 * val[0]:.1f} %)")
    print(f"{gen} generations, {spent} macro steps, {time.time() - t0:.0f} s; wrote {a.out}/best.json:\n"
          f"  forage eval --policy {a.out}/best.json --episodes 1000 --seed 4")


if __name__ == "__main__":
    main()
