"""forage from Python: the paper's swarm box-foraging task on forage's Rust simulator.

- :class:`ForagingEnv` — the formation-level MDP exactly as ``forage eval`` runs it
  (a ``gymnasium.Env``; ``gymnasium.make("forage/Foraging-v0")``).
- :class:`forage.vector.ForagingVectorEnv` — N of them stepped in Rust, in parallel.
- :class:`ForagingParallelEnv` — the robot level as a PettingZoo ``ParallelEnv``.
- :class:`Policy` — forage's policy network and JSON file; :mod:`forage.fuzzy` — the
  fuzzy engine.

Errors from the Rust core are raised as :class:`ForageError` (a ``ValueError``) with
the Rust message, which names the file, field or argument.
"""
from __future__ import annotations

import inspect
import json
import os
import warnings
from typing import Any, Optional, Union

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from . import _forage
from ._forage import ForageError, eval_seeds, next_episode_seed
from .policy import Policy
from ._train import train

__all__ = [
    "ForagingEnv",
    "ForagingParallelEnv",
    "ForageError",
    "Policy",
    "Scenario",
    "eval_seeds",
    "next_episode_seed",
    "train",
    "REWARD_CASES",
]

#: Names of the reward cases of the paper's equation (7), indexed by ``info["reward_case"]``.
REWARD_CASES = ("goal", "approach", "push", "other")

ConfigArg = Union[str, "os.PathLike[str]", dict, None]


def Scenario(
    config: ConfigArg = None,
    *,
    rules: Optional[str] = None,
    engine: Optional[str] = None,
    controller: Optional[str] = None,
    robots: Optional[int] = None,
    box_mass: Optional[float] = None,
    box_size: Optional[float] = None,
    boxes: Optional[int] = None,
    max_steps: Optional[int] = None,
) -> _forage.Scenario:
    """A checked scenario: ``config`` (a TOML path such as ``"configs/paper.toml"``, a
    dict of the same tables, or None for the paper's defaults) with the overrides of
    ``forage eval``'s flags (``--robots``, ``--box-mass``, ``--box-size``, ``--boxes``,
    ``--steps``, ``--rules``, ``--engine``, ``--controller``: ``"fuzzy"``,
    ``"go-to-point"`` or ``"end-to-end"``). Raises :class:`ForageError` naming the
    field on an unknown key or an impossible value."""
    path = json_text = None
    if isinstance(config, dict):
        try:
            json_text = json.dumps(config, allow_nan=False, default=_json_scalar)
        except (TypeError, ValueError) as e:
            raise ForageError(f"config: {e}") from None
    elif config is not None:
        path = os.fspath(config)
    return _forage.Scenario(
        path,
        json_text,
        rules=None if rules is None else os.fspath(rules),
        engine=engine,
        controller=controller,
        robots=robots,
        box_mass=box_mass,
        box_size=box_size,
        boxes=boxes,
        max_steps=max_steps,
    )


def _json_scalar(x):
    # numpy scalars (np.float64 is a float already; np.int64, np.bool_ are not).
    if isinstance(x, np.generic):
        return x.item()
    raise TypeError(f"{type(x).__name__} {x!r} is not a number, string, bool, list or dict")


def _check_options(options: Optional[dict], allowed=()) -> None:
    """Warn of reset options this env does not know: a misspelt one would otherwise
    be ignored without a word (raising would break PettingZoo's API test, which
    passes an arbitrary option)."""
    if options is None:
        return
    if not isinstance(options, dict):
        raise TypeError(f"options must be a dict or None, not {type(options).__name__}")
    unknown = sorted(set(options) - set(allowed), key=str)
    if unknown:
        known = ", ".join(repr(k) for k in allowed) or "none"
        warnings.warn(f"reset options {unknown} ignored: this env's options are {known}", stacklevel=3)


def _scenario_of(scenario, kwargs) -> _forage.Scenario:
    # The vector and parallel envs pass their setting keywords through here
    # unchecked: a misspelt one is a TypeError even beside scenario=.
    inspect.signature(Scenario).bind(**kwargs)
    if scenario is not None:
        if kwargs.get("config") is not None or any(
            kwargs.get(k) is not None for k in kwargs if k != "config"
        ):
            raise TypeError("pass either scenario= or config=/setting keywords, not both")
        return scenario
    return Scenario(**kwargs)


def _observation_space(sc: _forage.Scenario) -> spaces.Box:
    return spaces.Box(
        low=np.array(sc.observation_low, dtype=np.float64),
        high=np.array(sc.observation_high, dtype=np.float64),
        dtype=np.float64,
    )


def _action_space(sc: _forage.Scenario) -> spaces.Box:
    b = sc.action_bound
    return spaces.Box(low=-b, high=b, shape=(3,), dtype=np.float64)


def _stats(d: dict) -> dict:
    # Episode seeds use all 64 bits: as np.uint64 they batch into uint64 arrays
    # (a Python int that large overflows the int64 arrays Gymnasium's vector infos make).
    d["seed"] = np.uint64(d["seed"])
    if d["reached_box_step"] is None:
        d["reached_box_step"] = -1
    return d


class ForagingEnv(gym.Env):
    """The paper's foraging MDP, one macro step (2/3 s) per ``step``, as ``forage eval`` runs it.

    Observation (Box(6), float64): distance and bearing formation→box, distance and
    bearing box→nest (distances / arena side, angles / π, relative to the formation
    heading), the last rotation rate, the formation scale. Action (Box(3) in
    [-1, 1]): the formation's (v_tras, v_rot, v_sca) as fractions of its limits;
    finite values outside are clipped, NaN raises. Reward: equation (7).
    ``terminated`` when every box is home, ``truncated`` after ``max_steps``.

    ``reset(seed=s)`` starts the episode of seed ``s`` — the ``seed`` column of
    ``forage eval --episodes-csv`` — so ``reset(seed=forage.eval_seeds(1, 1)[0])``
    replays ``forage eval --seed 1``'s first episode step for step. ``reset()``
    without a seed continues with :func:`next_episode_seed` of the last one.

    ``info["reward_case"]`` is the case of equation (7) (an index into
    :data:`REWARD_CASES`); at the end of an episode ``info["episode_stats"]`` holds
    the ``--episodes-csv`` columns (success, delivered, steps, final_distance_cm,
    return, reached_box_step (-1 if never), ..., the behaviour counts: clipped_steps,
    in_u_steps, in_u_homeward_steps, approach_moves, withheld_steps, first_touch_deg
    (NaN if never at the box), and the safety measures: robot_contacts,
    robot_contact_s, wall_contacts, wall_contact_s, min_wall_gap_m,
    peak_speed_near_mps).

    Args:
        config: a TOML path, a dict of the same tables, or None (the paper's setting).
        robots, box_mass, box_size, boxes, max_steps, rules, engine, controller:
            overrides, as ``forage eval``'s flags (``controller="go-to-point"``: the
            formation over robots without the fuzzy rules; end-to-end robots are
            ``ForagingParallelEnv(controller="end-to-end")``'s agents).
        render_mode: None or ``"rgb_array"`` (frames drawn by forage's renderer).
        render_width: frame width in pixels.
        scenario: an already built :func:`Scenario` instead of the above.
    """

    metadata = {"render_modes": ["rgb_array"], "render_fps": 15}

    def __init__(
        self,
        config: ConfigArg = None,
        *,
        robots: Optional[int] = None,
        box_mass: Optional[float] = None,
        box_size: Optional[float] = None,
        boxes: Optional[int] = None,
        max_steps: Optional[int] = None,
        rules: Optional[str] = None,
        engine: Optional[str] = None,
        controller: Optional[str] = None,
        render_mode: Optional[str] = None,
        render_width: int = 500,
        scenario: Optional[_forage.Scenario] = None,
    ):
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise ValueError(f"render_mode={render_mode!r}: expected None or 'rgb_array'")
        self.scenario = _scenario_of(
            scenario,
            dict(config=config, robots=robots, box_mass=box_mass, box_size=box_size,
                 boxes=boxes, max_steps=max_steps, rules=rules, engine=engine,
                 controller=controller),
        )
        if self.scenario.controller == "end-to-end":
            raise ValueError(
                "ForagingEnv moves the formation, which end-to-end robots do not follow: "
                "use ForagingParallelEnv(controller='end-to-end'), one agent per robot"
            )
        self.observation_space = _observation_space(self.scenario)
        self.action_space = _action_space(self.scenario)
        self.render_mode = render_mode
        self.render_width = int(render_width)
        self._core = _forage.Env(self.scenario, record=render_mode is not None)
        self._seeded = False
        #: The seed of the current episode.
        self.episode_seed: Optional[int] = None

    def reset(self, *, seed: Optional[int] = None, options: Optional[dict] = None):
        """Start an episode; ``seed`` is the episode seed (see the class doc). There are
        no ``options``: any key is ignored with a warning."""
        _check_options(options)
        super().reset(seed=seed)
        if seed is None and not self._seeded:
            seed = int(self.np_random.integers(0, 2**63))
        obs, self.episode_seed = self._core.reset(seed)
        self._seeded = True
        return obs, {"episode_seed": np.uint64(self.episode_seed)}

    def step(self, action):
        """One macro step: ``(obs, reward, terminated, truncated, info)``."""
        a = np.ascontiguousarray(action, dtype=np.float64)
        obs, reward, terminated, truncated, case = self._core.step(a)
        info: dict[str, Any] = {"reward_case": case}
        if terminated or truncated:
            info["episode_stats"] = _stats(self._core.stats())
        return obs, reward, terminated, truncated, info

    def render(self):
        """The current frame as an RGB array (height, width, 3) with the robots' paths."""
        if self.render_mode is None:
            gym.logger.warn("render() without render_mode='rgb_array' draws nothing")
            return None
        return self._core.render(self.render_width)

    def state(self) -> dict:
        """Robots, boxes (x, y, θ) and formation (x, y, θ, radius) as they are now."""
        return self._core.state()

    def stats(self) -> dict:
        """The statistics of the episode so far (the ``--episodes-csv`` columns)."""
        return _stats(self._core.stats())


def __getattr__(name: str):
    # The PettingZoo env is imported on first use: pettingzoo is optional.
    if name == "ForagingParallelEnv":
        from .parallel import ForagingParallelEnv

        return ForagingParallelEnv
    raise AttributeError(f"module 'forage' has no attribute {name!r}")


def _register() -> None:
    if "forage/Foraging-v0" not in gym.registry:
        gym.register(
            id="forage/Foraging-v0",
            entry_point="forage:ForagingEnv",
            vector_entry_point="forage.vector:ForagingVectorEnv",
        )


_register()
