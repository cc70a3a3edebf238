"""rmarl from Python: the multi-agent particle games, their reward uncertainty, trained policies.

The engine is rmarl's C++ one, numerically identical to OpenAI's MPE, with the paper's reward
model error (r~ = R + lam * z, z a standard normal truncated to (-kappa, kappa)).

- ``parallel_env(name, lam=..., ...)``: one game with PettingZoo's Parallel API.
- ``VectorEnv(name, num_envs, ...)``: many games stepped together; the arrays it returns are
  read-only numpy views of the engine's buffers (no copy), overwritten by the next step.
- ``Policy.load(run_dir)``: the actor networks of a trained run (``rmarl-train`` or
  ``rmarl-learner``), batched inference.
- ``evaluate(agents_run, adversaries_run, lam, episodes, seed)``: the cross-play metrics of
  ``rmarlctl eval``.

Scenario names are MPE's (simple_spread, simple_push, simple_adversary, simple_tag) or the
paper's (cooperative_navigation, keep_away, physical_deception, predator_prey). Agents are
named as in PettingZoo's MPE: ``adversary_<k>`` and ``agent_<k>``.
"""
from __future__ import annotations

from typing import Any, Dict, List, Mapping, Optional, Sequence, Tuple, Union

import numpy as np

from . import _rmarl

__all__ = ["parallel_env", "ParallelEnv", "VectorEnv", "Policy", "evaluate", "scenarios", "Box",
           "Discrete", "Actor", "external_config", "read_replay_checkpoint", "derive_seed"]

ACTION_DIM = 5  # The movement part: [no-op, +x, -x, +y, -y], MPE's real action vector.


def scenarios() -> List[Tuple[str, str]]:
    """The scenarios: (MPE name, the paper's name) pairs; both are accepted everywhere."""
    return [tuple(p) for p in _rmarl.scenarios()]


class Box:
    """A minimal stand-in for ``gymnasium.spaces.Box`` (used when gymnasium is not installed).

    It has ``low``, ``high``, ``shape``, ``dtype``, ``sample()``, ``contains(x)`` and ``seed()``,
    with gymnasium's meaning; nothing else of gymnasium's Space.
    """

    def __init__(self, low: float, high: float, shape: Tuple[int, ...], dtype=np.float32):
        self.dtype = np.dtype(dtype)
        self.shape = tuple(int(s) for s in shape)
        self.low = np.full(self.shape, low, dtype=self.dtype)
        self.high = np.full(self.shape, high, dtype=self.dtype)
        self._rng = np.random.default_rng()

    def seed(self, seed: Optional[int] = None) -> List[int]:
        self._rng = np.random.default_rng(seed)
        return [seed]

    def sample(self) -> np.ndarray:
        low = np.where(np.isfinite(self.low), self.low, -1e6)
        high = np.where(np.isfinite(self.high), self.high, 1e6)
        return self._rng.uniform(low, high).astype(self.dtype)

    def contains(self, x: Any) -> bool:
        a = np.asarray(x)
        return (a.shape == self.shape and np.can_cast(a.dtype, self.dtype, "same_kind")
                and bool(np.all(a >= self.low)) and bool(np.all(a <= self.high)))

    def __contains__(self, x: Any) -> bool:
        return self.contains(x)

    def __eq__(self, other: Any) -> bool:
        return (isinstance(other, Box) and self.shape == other.shape and self.dtype == other.dtype
                and np.array_equal(self.low, other.low) and np.array_equal(self.high, other.high))

    def __repr__(self) -> str:
        return f"Box({self.low.flat[0]}, {self.high.flat[0]}, {self.shape}, {self.dtype})"


class Discrete:
    """A minimal stand-in for ``gymnasium.spaces.Discrete`` (for games written without
    gymnasium): ``n``, ``start``, ``shape == ()``, ``sample()``, ``contains(x)``, ``seed()``."""

    def __init__(self, n: int, start: int = 0):
        if int(n) < 1:
            raise ValueError(f"n: {n} < 1")
        self.n, self.start, self.shape, self.dtype = int(n), int(start), (), np.dtype(np.int64)
        self._rng = np.random.default_rng()

    def seed(self, seed: Optional[int] = None) -> List[int]:
        self._rng = np.random.default_rng(seed)
        return [seed]

    def sample(self) -> int:
        return self.start + int(self._rng.integers(self.n))

    def contains(self, x: Any) -> bool:
        return (isinstance(x, (int, np.integer)) and not isinstance(x, bool)
                and self.start <= int(x) < self.start + self.n)

    def __contains__(self, x: Any) -> bool:
        return self.contains(x)

    def __eq__(self, other: Any) -> bool:
        return isinstance(other, Discrete) and (self.n, self.start) == (other.n, other.start)

    def __repr__(self) -> str:
        return f"Discrete({self.n}, start={self.start})"


def _box(low: float, high: float, shape: Tuple[int, ...], dtype) -> Any:
    try:
        import gymnasium  # Optional: not a dependency.
        return gymnasium.spaces.Box(low, high, shape, dtype)
    except ImportError:
        return Box(low, high, shape, dtype)


def _agent_action(agent: str, action: Any, dim: int) -> np.ndarray:
    a = np.asarray(action)
    if a.dtype.kind != "f":
        raise TypeError(f"actions[{agent!r}]: dtype {a.dtype}, want float32 or float64")
    if a.shape != (dim,):
        raise ValueError(f"actions[{agent!r}]: shape {a.shape}, want ({dim},)")
    bad = np.flatnonzero(~np.isfinite(a))
    if bad.size:
        raise ValueError(f"actions[{agent!r}][{bad[0]}] = {a[bad[0]]}: not finite")
    return a


class ParallelEnv:
    """One game with PettingZoo's Parallel API (use ``parallel_env`` to make one).

    ``step`` takes a dict agent -> action vector (float32, decoded in float32 as MADDPG's
    actions are, or float64) of that agent's ``action_space(agent)`` width: the 5-value
    movement part if it moves, then its communication part if it speaks and returns ``(observations, rewards, terminations, truncations, infos)``:
    rewards with the model error (what agents learn from); each agent's info holds
    ``true_reward`` (without it), ``individual_reward`` (before any sharing) and ``metrics``
    (the scenario's episode metrics so far). The games have no terminal states: after
    ``max_cycles`` steps every agent is truncated and ``agents`` becomes empty.
    """

    def __init__(self, name: str, lam: float = 0.0, kappa: float = 2.0, max_cycles: int = 25,
                 seed: Optional[int] = None, obs_dtype=np.float32,
                 continuous_actions: bool = False):
        self._env = _rmarl.Env(name, float(lam), float(kappa), int(max_cycles),
                               bool(continuous_actions))
        self.continuous_actions = bool(continuous_actions)
        info = self._env.info()
        self._info = info
        self._f64 = np.dtype(obs_dtype) == np.float64
        if np.dtype(obs_dtype) not in (np.float32, np.float64):
            raise TypeError(f"obs_dtype: {np.dtype(obs_dtype)}, want float32 or float64")
        self.possible_agents: List[str] = list(info["agents"])
        self.agents: List[str] = []
        self.max_cycles = int(max_cycles)
        self.metadata = {"name": info["name"], "render_modes": [], "is_parallelizable": True}
        self.render_mode = None
        self._seed = seed
        self._started = False
        dt = np.float64 if self._f64 else np.float32
        self._obs_spaces = {a: _box(-np.inf, np.inf, (d,), dt)
                            for a, d in zip(self.possible_agents, info["obs_dims"])}
        self._act_dims = dict(zip(self.possible_agents, info["action_dims"]))
        self._act_spaces = {a: _box(0.0, 1.0, (d,), np.float32)
                            for a, d in self._act_dims.items()}

    @property
    def num_agents(self) -> int:
        return len(self.agents)

    @property
    def max_num_agents(self) -> int:
        return len(self.possible_agents)

    @property
    def unwrapped(self) -> "ParallelEnv":
        return self

    def observation_space(self, agent: str) -> Any:
        return self._obs_spaces[self._check_agent(agent)]

    def action_space(self, agent: str) -> Any:
        return self._act_spaces[self._check_agent(agent)]

    def reset(self, seed: Optional[int] = None,
              options: Optional[Mapping[str, Any]] = None) -> Tuple[Dict[str, np.ndarray], Dict[str, dict]]:
        """Starts an episode: reseeded when ``seed`` is given (or, the first time, the seed given
        to ``parallel_env``), else the next episode of the current random streams.
        ``options={"state": {...}}`` then sets the world state (positions, velocities,
        communication, colors, goal; the layout of the golden files)."""
        if seed is None and not self._started and self._seed is not None:
            seed = self._seed
        if seed is not None:
            if int(seed) < 0:
                raise ValueError(f"seed: {seed} < 0")
            self._env.reset(int(seed))
        elif not self._started:
            self._env.reset(int(np.random.SeedSequence().entropy % (2**63)))
        else:
            self._env.reset_next()
        self._started = True
        if options and "state" in options:
            self._env.load_state(dict(options["state"]))
        self.agents = list(self.possible_agents)
        return self._observations(), {a: {} for a in self.agents}

    def step(self, actions: Mapping[str, Any]):
        if not self.agents:
            raise RuntimeError("the episode is over (every agent truncated): call reset()")
        unknown = [a for a in actions if a not in self.possible_agents]
        if unknown:
            raise ValueError(f"actions: unknown agent {unknown[0]!r}; agents: {self.agents}")
        missing = [a for a in self.agents if a not in actions]
        if missing:
            raise ValueError(f"actions: no action for agent {missing[0]!r}")
        rows = [_agent_action(a, actions[a], self._act_dims[a]) for a in self.possible_agents]
        f64 = any(r.dtype == np.float64 for r in rows)
        joint = np.concatenate(rows).astype(np.float64 if f64 else np.float32)
        self._env.step(joint)
        noisy = self._env.noisy_rewards()
        true = self._env.rewards()
        individual = self._env.individual_rewards()
        metrics = self._env.episode()["metrics"]
        obs = self._observations()
        done = self._env.time_limit_reached()
        rewards = {a: noisy[i] for i, a in enumerate(self.possible_agents)}
        terminations = {a: False for a in self.possible_agents}
        truncations = {a: done for a in self.possible_agents}
        infos = {a: {"true_reward": true[i], "individual_reward": individual[i],
                     "metrics": dict(metrics)} for i, a in enumerate(self.possible_agents)}
        if done:
            self.agents = []
        return obs, rewards, terminations, truncations, infos

    def episode(self) -> dict:
        """The current episode: steps, true and noisy returns per agent, the metrics."""
        return self._env.episode()

    def render(self) -> None:
        return None

    def close(self) -> None:
        self.agents = []

    def _observations(self) -> Dict[str, np.ndarray]:
        return {a: self._env.observe(i, self._f64) for i, a in enumerate(self.possible_agents)}

    def _check_agent(self, agent: str) -> str:
        if agent not in self._obs_spaces:
            raise KeyError(f"unknown agent {agent!r}; agents: {self.possible_agents}")
        return agent


def parallel_env(name: str, *, lam: float = 0.0, kappa: float = 2.0, max_cycles: int = 25,
                 seed: Optional[int] = None, obs_dtype=np.float32,
                 continuous_actions: bool = False) -> ParallelEnv:
    """A game with PettingZoo's Parallel API. ``lam`` is the reward uncertainty level (the
    paper's lambda), ``kappa`` its truncation; ``obs_dtype=np.float64`` returns the engine's
    double observations (what OpenAI's MPE returns), float32 (the default) what PettingZoo's
    MPE returns. ``continuous_actions=True`` is PettingZoo MPE's flag: every action value
    must lie in the ``Box(0, 1)`` (a value outside raises ValueError naming agent and index);
    the decoding is the same as for the soft one-hot vectors of the default. Unknown names
    raise ValueError listing the valid ones."""
    return ParallelEnv(name, lam=lam, kappa=kappa, max_cycles=max_cycles, seed=seed,
                       obs_dtype=obs_dtype, continuous_actions=continuous_actions)


class VectorEnv:
    """``num_envs`` games of one scenario stepped together, auto-resetting like the C++
    VectorEnv (env k is seeded from ``seed`` and k).

    ``step(actions)`` takes float32 actions: a ``[num_envs, num_agents, action_dim]`` array
    where every agent's action has one width (``action_dims``), a ``[num_envs, sum of
    action_dims]`` array (each env's agents' vectors concatenated), or a list of per-agent
    ``[num_envs, action_dims[i]]`` arrays. It returns
    ``(observations, rewards, true_rewards, dones, time_limits)``: a tuple of per-agent
    ``[num_envs, obs_dim]`` arrays (the observation to act on next: an episode that just ended
    shows the new episode's first), ``[num_envs, num_agents]`` rewards with and without the
    model error, and ``[num_envs]`` uint8 flags (dones are always 0). They are read-only views
    of the engine's buffers: no copy, overwritten by the next step (copy what you keep). The
    GIL is released while stepping; calls from several threads (step, reset, take_episodes)
    run one at a time. ``next_observations()`` gives the transitions' next
    observations (before any reset). After ``close()`` steps are refused; views taken before
    stay valid.
    """

    def __init__(self, name: str, num_envs: int, *, lam: float = 0.0, kappa: float = 2.0,
                 max_cycles: int = 25, seed: int = 0, continuous_actions: bool = False):
        if int(seed) < 0:
            raise ValueError(f"seed: {seed} < 0")
        self._vec = _rmarl.VectorEnv(name, int(num_envs), float(lam), float(kappa),
                                     int(max_cycles), int(seed), bool(continuous_actions))
        info = self._vec.info()
        self.scenario: str = info["name"]
        self.agents: List[str] = list(info["agents"])
        self.obs_dims: List[int] = list(info["obs_dims"])
        self.action_dims: List[int] = list(info["action_dims"])
        self.metric_names: List[str] = list(info["metric_names"])
        self.num_envs: int = int(num_envs)

    @property
    def num_agents(self) -> int:
        return len(self.agents)

    @property
    def closed(self) -> bool:
        return self._vec.closed

    def reset(self, seed: Optional[int] = None) -> Tuple[np.ndarray, ...]:
        """Reseeds every game (``seed`` None: 0) and returns the first observations."""
        seed = 0 if seed is None else int(seed)
        if seed < 0:
            raise ValueError(f"seed: {seed} < 0")
        self._vec.reset(seed)
        return self._vec.observations()

    def step(self, actions: Any):
        if isinstance(actions, (list, tuple)):
            if len(actions) != self.num_agents:
                raise ValueError(f"actions: {len(actions)} arrays, want one per agent "
                                 f"({self.num_agents})")
            for i, a in enumerate(actions):
                shape = np.shape(a)
                if shape != (self.num_envs, self.action_dims[i]):
                    raise ValueError(f"actions[{i}] ({self.agents[i]}): shape {shape}, want "
                                     f"({self.num_envs}, {self.action_dims[i]})")
            actions = np.concatenate([np.asarray(a, dtype=np.float32) for a in actions], axis=1)
        self._vec.step(actions)
        v = self._vec
        return v.observations(), v.rewards(), v.true_rewards(), v.dones(), v.time_limits()

    def observations(self) -> Tuple[np.ndarray, ...]:
        return self._vec.observations()

    def next_observations(self) -> Tuple[np.ndarray, ...]:
        return self._vec.next_observations()

    def take_episodes(self) -> List[dict]:
        """The episodes finished since the last call: steps, true and noisy returns, metrics."""
        return self._vec.take_episodes()

    def close(self) -> None:
        self._vec.close()

    def __enter__(self) -> "VectorEnv":
        return self

    def __exit__(self, *exc) -> None:
        self.close()


ObsBatch = Union[Mapping[str, np.ndarray], Sequence[np.ndarray]]


class Policy:
    """The actor networks of a trained run, for batched inference (``Policy.load``)."""

    def __init__(self, impl: Any):
        self._impl = impl
        info = impl.info()
        self.scenario: str = info["name"]
        self.agents: List[str] = list(info["agents"])
        self.obs_dims: List[int] = list(info["obs_dims"])
        self.action_space: str = info["action_space"]  # "DISCRETE" or "CONTINUOUS"
        self.lam: float = impl.lam()

    @staticmethod
    def load(run_dir: str, seed: int = 1) -> "Policy":
        """Reads RUN_DIR/config.textproto and RUN_DIR/policy.rmpol, the run's policy export
        (docs/policy-export.md), or RUN_DIR/algorithm.ckpt for a run written before it.
        ``seed`` seeds the exploration noise of ``act(..., deterministic=False)``.
        FileNotFoundError when the directory is not a run or holds no policy, ValueError when
        the file is damaged or does not match its config."""
        return Policy(_rmarl.Policy(str(run_dir), int(seed)))

    def act(self, observations: ObsBatch, deterministic: bool = True):
        """Actions for a batch: ``observations`` is a dict agent -> ``[K, obs_dim]`` (or one
        ``[obs_dim]`` observation) float32 array, or a sequence in agent order (what
        ``VectorEnv`` returns). Returns the same structure of ``[K, action_dim]`` (or
        ``[action_dim]``) arrays. DISCRETE runs: the softmax of the actor's logits per action
        part when deterministic (what ``rmarlctl eval`` plays), else a Gumbel-softmax sample
        (what actors explore with). CONTINUOUS runs: the squashed output, else it plus the
        run's Gaussian exploration noise, clipped to [0, 1]."""
        as_dict = isinstance(observations, Mapping)
        if as_dict:
            missing = [a for a in self.agents if a not in observations]
            if missing:
                raise ValueError(f"observations: none for agent {missing[0]!r}")
            seq = [observations[a] for a in self.agents]
        else:
            seq = list(observations)
        single = len(seq) > 0 and np.ndim(seq[0]) == 1
        batch = [np.asarray(o)[None, :] if single else np.asarray(o) for o in seq]
        out = self._impl.act(batch, bool(deterministic))
        if single:
            out = [o[0] for o in out]
        return dict(zip(self.agents, out)) if as_dict else out


def evaluate(agents_run: str, adversaries_run: Optional[str] = None, lam: Optional[float] = None,
             episodes: int = 1000, seed: int = 1, *, sample: bool = False) -> Dict[str, Any]:
    """Cross-play, as ``rmarlctl eval``: the agents team of ``agents_run`` against the
    adversaries of ``adversaries_run`` (None: the same run) at ``lam`` (None: the agents run's),
    ``episodes`` episodes from ``seed``. Returns ``{"scenario", "episodes", "lambda",
    "metrics": {name: {"mean", "ci95", "stddev"}}}`` with the scenario's metrics and the teams'
    true returns."""
    return _rmarl.evaluate(str(agents_run), "" if adversaries_run is None else str(adversaries_run),
                           -1.0 if lam is None else float(lam), int(episodes), int(seed),
                           bool(sample))


from .actor import Actor, derive_seed, external_config, read_replay_checkpoint  # noqa: E402
