"""rmarl.Actor: rmarl's rollout worker on games written in Python (PettingZoo's Parallel API).

The C++ actor loop does the work (batched policy from the learner's weight broadcast,
exploration, reward uncertainty, acked chunks to the replay server with backpressure and
resend, episode reports); this module describes the game's spaces to it.
"""
from typing import Any, Callable, Dict, Iterable, List, Optional, Sequence

import numpy as np

from . import _rmarl


def _space_kind(agent: str, space: Any) -> Dict[str, Any]:
    """A Box (finite bounds) is CONTINUOUS, a Discrete(n) is DISCRETE of width n; anything else
    raises ValueError naming the agent and the space."""
    shape = getattr(space, "shape", None)
    if hasattr(space, "n") and (shape is None or tuple(shape) == ()):
        n = int(space.n)
        if n < 1:
            raise ValueError(f"agent {agent!r}: action space {space!r} has no actions")
        return {"discrete": True, "action_dim": n, "start": int(getattr(space, "start", 0)),
                "low": [], "high": []}
    if hasattr(space, "low") and hasattr(space, "high") and shape is not None and len(shape) >= 1:
        dim = int(np.prod(shape))
        low = np.broadcast_to(np.asarray(space.low, np.float64), shape).reshape(-1)
        high = np.broadcast_to(np.asarray(space.high, np.float64), shape).reshape(-1)
        if not (np.isfinite(low).all() and np.isfinite(high).all() and (high > low).all()):
            raise ValueError(f"agent {agent!r}: action space {space!r}: a Box needs finite bounds "
                             "with high > low")
        return {"discrete": False, "action_dim": dim, "start": 0,
                "low": low.astype(np.float32).tolist(), "high": high.astype(np.float32).tolist()}
    raise ValueError(f"agent {agent!r}: action space {space!r} cannot be mapped: rmarl takes a Box "
                     "(CONTINUOUS) or a Discrete (DISCRETE)")


def describe(env: Any) -> List[Dict[str, Any]]:
    """Each agent of a Parallel-API env: name, obs_dim, and its action kind and width."""
    agents = list(getattr(env, "possible_agents", None) or env.agents)
    out = []
    for a in agents:
        obs_shape = getattr(env.observation_space(a), "shape", None)
        if not obs_shape:
            raise ValueError(f"agent {a!r}: observation space {env.observation_space(a)!r} "
                             "has no shape (rmarl takes flat Box observations)")
        d = {"name": str(a), "obs_dim": int(np.prod(obs_shape))}
        d.update(_space_kind(a, env.action_space(a)))
        out.append(d)
    return out


def external_config(env_fn: Callable[[], Any], name: str,
                    adversaries: Iterable[str] = (), shared_reward: bool = False) -> str:
    """The ``env { scenario external { ... } }`` config block of the game ``env_fn`` builds:
    what the replay server and the learner need to train it (protobuf text)."""
    env = env_fn()
    adv = set(adversaries)
    lines = [f'env {{\n  scenario: "{name}"\n  external {{']
    for a in describe(env):
        kind = "DISCRETE" if a["discrete"] else "CONTINUOUS"
        lines.append(f'    agents {{ name: "{a["name"]}" obs_dim: {a["obs_dim"]} '
                     f'action_dim: {a["action_dim"]} action_space: {kind}'
                     f'{" adversary: true" if a["name"] in adv else ""} }}')
    if shared_reward:
        lines.append("    shared_reward: true")
    lines.append("  }\n}")
    close = getattr(env, "close", None)
    if callable(close):
        close()
    return "\n".join(lines) + "\n"


class Actor:
    """Runs ``num_envs`` games built by ``env_fn`` (each a PettingZoo Parallel-API env) as one
    rmarl actor: one batched policy call per agent per step, weights from the learner's
    broadcast, the config's reward uncertainty applied to the games' rewards, transitions
    streamed in acked chunks to the replay server, episodes reported to the learner.

    ``config`` is the experiment config's text (or ``config_path`` a file), with ``overrides``
    (``field.path=value``) on top; it must hold the game's ``env.external`` block
    (``external_config``). With a token (``security.token_file``) the actor's id is the
    token's (``actor_id`` 0 or that id); without, ``actor_id`` 0 is derived from the host name. A Discrete agent plays ``start + argmax`` of its Gumbel-softmax
    sample and stores that one-hot vector; a Box agent plays ``low + a * (high - low)`` for
    its action ``a`` in [0, 1]. Env k is first reset with ``seed=derive_seed(seed, k)`` and
    then with ``reset()``. An episode ends at the first step where an agent is terminated
    (done) or truncated (time limit). A game that returns bad data (a missing agent, an
    observation of the wrong size, a NaN) stops the actor with ValueError naming the game,
    agent and field; the transitions before it are flushed to the replay server.
    """

    def __init__(self, env_fn: Callable[[], Any], *, config: str = "",
                 config_path: Optional[str] = None, overrides: Sequence[str] = (),
                 actor_id: int = 0, num_envs: int = 0, seed: int = 0,
                 replay: Optional[str] = None, learner: Optional[str] = None,
                 first_weights_wait_s: float = 10.0, startup_timeout_s: float = 120.0):
        if config_path is not None:
            with open(config_path) as f:
                config = f.read()
        if int(actor_id) < 0:
            raise ValueError(f"actor_id: {actor_id} < 0")
        if int(num_envs) < 0:
            raise ValueError(f"num_envs: {num_envs} < 0")
        self._env_fn = env_fn
        self._config = config
        self._overrides = [str(o) for o in overrides]
        probe = env_fn()
        self.agents = describe(probe)
        close = getattr(probe, "close", None)
        if callable(close):
            close()
        self._options = {"actor_id": int(actor_id), "num_envs": int(num_envs), "seed": int(seed),
                         "first_weights_wait_s": float(first_weights_wait_s),
                         "startup_timeout_s": float(startup_timeout_s)}
        if replay is not None:
            self._options["replay"] = str(replay)
        if learner is not None:
            self._options["learner"] = str(learner)

    def run(self, max_env_steps: int = 0) -> Dict[str, Any]:
        """Steps until ``max_env_steps`` env steps (0: until SIGINT or SIGTERM, which stop
        it after flushing) and returns the counts: env_steps, episodes, weight_swaps,
        policy_version, flushed, chunks_acked, transitions_acked, stopped."""
        options = dict(self._options, max_env_steps=int(max_env_steps))
        return _rmarl.run_actor(self._env_fn, self.agents, self._config, self._overrides, options)


derive_seed = _rmarl.derive_seed


def read_replay_checkpoint(path: str) -> Dict[str, Any]:
    """The rows of a replay server's checkpoint file (``replay.ckpt``), oldest first:
    ``{"scenario", "rows", "<agentI>.obs" | ".action" | ".reward" | ".next_obs", "done",
    "time_limit"}``, each column a float32 ``[rows, width]`` array. ValueError for a file
    that is not one, or is truncated or corrupt."""
    return _rmarl.read_replay_checkpoint(str(path))
