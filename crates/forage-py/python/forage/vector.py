"""N foraging envs stepped inside Rust, in parallel, with the GIL released."""
from __future__ import annotations

from typing import Any, Optional, Sequence, Union

import numpy as np
from gymnasium.vector import AutoresetMode, VectorEnv
from gymnasium.vector.utils import batch_space
from gymnasium.utils import seeding

from . import _forage, _action_space, _check_options, _observation_space, _scenario_of, _stats, ConfigArg

_MODES = {
    AutoresetMode.NEXT_STEP: "next_step",
    AutoresetMode.SAME_STEP: "same_step",
    AutoresetMode.DISABLED: "disabled",
}


class ForagingVectorEnv(VectorEnv):
    """``num_envs`` :class:`forage.ForagingEnv`\\ s as one ``gymnasium.vector.VectorEnv``.

    All envs step inside Rust in one call, spread over ``threads`` worker threads
    (0 = one per core) with the GIL released, writing observations, rewards and flags
    straight into numpy arrays. The results never depend on the thread count:
    ``reset(seed=s)`` gives env ``i`` the episode seed ``s + i`` (or ``seed[i]`` for a
    list), exactly as ``gymnasium.vector.SyncVectorEnv`` over ``ForagingEnv``\\ s would,
    and later episodes follow :func:`forage.next_episode_seed` — so this env equals
    N separate ``ForagingEnv``\\ s step for step.

    ``autoreset_mode`` is ``"next_step"`` unless given, as in Gymnasium's own vector
    envs (the step after an episode ends returns its reset observation,
    reward 0, and ignores the action), or ``"same_step"`` (the ending step resets and puts
    the last observation in ``info["final_obs"]``) or ``"disabled"`` (reset finished
    envs with ``reset(options={"reset_mask": mask})``); an ``AutoresetMode`` works too.

    ``copy=False`` returns the internal observation buffer itself (overwritten by the
    next step) instead of a copy.

    Other keywords are those of :class:`forage.ForagingEnv` (config, robots, ...).
    """

    def __init__(
        self,
        num_envs: int,
        config: ConfigArg = None,
        *,
        autoreset_mode: Union[str, AutoresetMode] = AutoresetMode.NEXT_STEP,
        threads: int = 0,
        copy: bool = True,
        scenario: Optional[_forage.Scenario] = None,
        render_mode: Optional[str] = None,
        **settings: Any,
    ):
        if render_mode is not None:
            raise ValueError("ForagingVectorEnv does not render: use ForagingEnv(render_mode='rgb_array')")
        if isinstance(autoreset_mode, str):
            by_name = {v: k for k, v in _MODES.items()}
            by_name.update({m.value: m for m in AutoresetMode})
            if autoreset_mode not in by_name:
                raise ValueError(
                    f"autoreset_mode={autoreset_mode!r}: expected 'next_step', 'same_step' or 'disabled'"
                )
            autoreset_mode = by_name[autoreset_mode]
        # The setting keywords (robots=, max_steps=, ...) are Scenario's, checked there.
        self.scenario = _scenario_of(scenario, dict(config=config, **settings))
        self.num_envs = int(num_envs)
        self._core = _forage.VecEnv(self.scenario, self.num_envs, _MODES[autoreset_mode], threads)
        self.metadata = {"autoreset_mode": autoreset_mode, "render_modes": []}
        self.autoreset_mode = autoreset_mode
        self.render_mode = None
        self.copy = copy
        self.single_observation_space = _observation_space(self.scenario)
        self.single_action_space = _action_space(self.scenario)
        self.observation_space = batch_space(self.single_observation_space, self.num_envs)
        self.action_space = batch_space(self.single_action_space, self.num_envs)
        n = self.num_envs
        self._obs = np.zeros((n, 6), dtype=np.float64)
        self._final_obs = np.zeros((n, 6), dtype=np.float64)
        self._rewards = np.zeros(n, dtype=np.float64)
        self._terminated = np.zeros(n, dtype=np.bool_)
        self._truncated = np.zeros(n, dtype=np.bool_)
        self._cases = np.zeros(n, dtype=np.int8)
        self._seeded = False

    def reset(
        self,
        *,
        seed: Union[int, Sequence[Optional[int]], None] = None,
        options: Optional[dict] = None,
    ):
        """Reset every env (or those of ``options["reset_mask"]``, the one option); see
        the class doc for seeds."""
        _check_options(options, ("reset_mask",))
        n = self.num_envs
        if isinstance(seed, (int, np.integer)):
            self._np_random, self._np_random_seed = seeding.np_random(int(seed))
            seeds: list = [int(seed) + i for i in range(n)]
        elif seed is None:
            seeds = [None] * n
        else:
            seeds = [None if s is None else int(s) for s in seed]
            if len(seeds) != n:
                raise ValueError(f"{len(seeds)} seeds for num_envs={n}")
        if not self._seeded:
            draw = self.np_random.integers(0, 2**63, size=n)
            seeds = [int(d) if s is None else s for s, d in zip(seeds, draw)]
        mask = None
        if options is not None and "reset_mask" in options:
            m = options["reset_mask"]
            if not isinstance(m, np.ndarray) or m.dtype != np.bool_ or m.shape != (n,):
                raise ValueError(f"options['reset_mask'] must be a bool array of shape ({n},)")
            if not m.any():
                raise ValueError("options['reset_mask'] has no True entry")
            mask = [bool(x) for x in m]
        used = self._core.reset(seeds, self._obs, mask)
        self._seeded = True
        sel = np.ones(n, dtype=np.bool_) if mask is None else np.array(mask)
        infos = {"episode_seed": np.array(used, dtype=np.uint64), "_episode_seed": sel}
        return (self._obs.copy() if self.copy else self._obs), infos

    def step(self, actions):
        """One macro step of every env: ``(obs, rewards, terminated, truncated, infos)``."""
        a = np.ascontiguousarray(actions, dtype=np.float64)
        same = self.autoreset_mode == AutoresetMode.SAME_STEP
        ended = self._core.step(
            a, self._obs, self._rewards, self._terminated, self._truncated, self._cases,
            self._final_obs if same else None,
        )
        stepped = self._cases >= 0
        infos: dict[str, Any] = {"reward_case": self._cases.copy(), "_reward_case": stepped}
        for i, stats in ended:
            stats = _stats(stats)
            if same:
                final_info = {"reward_case": int(self._cases[i]), "episode_stats": stats}
                infos = self._add_info(
                    infos, {"final_obs": self._final_obs[i].copy(), "final_info": final_info}, i
                )
            else:
                infos = self._add_info(infos, {"episode_stats": stats}, i)
        return (
            self._obs.copy() if self.copy else self._obs,
            self._rewards.copy(),
            self._terminated.copy(),
            self._truncated.copy(),
            infos,
        )

    def state(self, i: int) -> dict:
        """Robots, boxes and formation of env ``i`` as they are now."""
        return self._core.state(i)
