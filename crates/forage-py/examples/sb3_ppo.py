#!/usr/bin/env python3
"""PPO from Stable-Baselines3 on forage's formation MDP (needs torch; not run in CI).

    python -m pip install stable-baselines3    # pulls torch
    python crates/forage-py/examples/sb3_ppo.py --timesteps 200000 --out runs/sb3

SB3 wants its own VecEnv, so this uses SB3's `make_vec_env` over `ForagingEnv`
(registered as "forage/Foraging-v0"); each env is one Rust world. The trained
actor is an SB3 network, not a forage policy file: evaluate it here, with the
same episode seeds `forage eval` uses (`forage.eval_seeds`).
"""
import argparse

import gymnasium as gym
import numpy as np

import forage  # noqa: F401  (registers forage/Foraging-v0)


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--timesteps", type=int, default=200_000)
    ap.add_argument("--envs", type=int, default=8)
    ap.add_argument("--engine", default="fast", choices=["rapier", "fast"])
    ap.add_argument("--out", default="runs/sb3")
    ap.add_argument("--eval-episodes", type=int, default=20)
    a = ap.parse_args()

    from stable_baselines3 import PPO
    from stable_baselines3.common.env_util import make_vec_env

    venv = make_vec_env("forage/Foraging-v0", n_envs=a.envs, seed=1, env_kwargs={"engine": a.engine})
    model = PPO("MlpPolicy", venv, n_steps=700, batch_size=700, gamma=0.99, verbose=1)
    model.learn(total_timesteps=a.timesteps)
    model.save(f"{a.out}/ppo")

    env = gym.make("forage/Foraging-v0", engine=a.engine)
    wins, rets, reached = 0, [], 0
    for s in forage.eval_seeds(1, a.eval_episodes):
        obs, _ = env.reset(seed=s)
        done = False
        while not done:
            act, _ = model.predict(obs, deterministic=True)
            obs, r, term, trunc, info = env.step(np.asarray(act, dtype=np.float64))
            done = term or trunc
        st = info["episode_stats"]
        wins += st["success"]
        rets.append(st["return"])
        reached += st["reached_box_step"] >= 0
    print(f"on the first {a.eval_episodes} episodes of `forage eval --seed 1 --engine {a.engine}`: "
          f"success {wins} / {a.eval_episodes}, mean return {np.mean(rets):.1f}, "
          f"reached the box {reached} / {a.eval_episodes}")

if __name__ == "__main__":
    main()
