"""The ``Agent`` protocol, the built-in agents and the agent registry used by ``python -m eval``.

An agent maps one (unbatched) observation to one action. Built-ins:

* ``random`` - uniform samples from the action space, seeded;
* ``ppo`` - an SB3 PPO checkpoint, observations normalised with the VecNormalize statistics
  saved beside it (checkpoints are pickles: load only trusted files).

Other agents (e.g. the scripted grasp controllers) register themselves::

    from agents.policies import register_agent
    register_agent("scripted", make_scripted_agent, description="...")

where ``make_scripted_agent(env, checkpoint=None, seed=0) -> Agent``. Registration happens at
import time of a module in the ``agents`` package; :func:`available_agents` imports every
such module on first use, so a new agent needs no edit here. A module that fails to import
(e.g. because ``grasp_env`` is absent) is skipped and reported in the "unknown agent" error.

Agents may define ``reset(obs, info)``; ``eval`` calls it after every ``env.reset``.
"""

from __future__ import annotations

import copy
import dataclasses
import importlib
import pkgutil
from collections.abc import Callable
from pathlib import Path
from typing import Any, Protocol, runtime_checkable

import gymnasium as gym
import numpy as np

from run_tools.checkpoints import (
    CheckpointFiles,
    check_spaces,
    load_ppo,
    load_vecnormalize,
    resolve_checkpoint,
)
from run_tools.errors import CheckpointError, UsageError


@runtime_checkable
class Agent(Protocol):
    """Anything that turns an observation into an action."""

    def predict(self, obs: np.ndarray, deterministic: bool = True) -> np.ndarray:
        """Return the action for one observation (no batch dimension)."""
        ...


AgentFactory = Callable[..., Agent]


@dataclasses.dataclass(frozen=True)
class AgentEntry:
    """A registered agent: its factory and whether it needs ``--checkpoint``."""

    factory: AgentFactory
    needs_checkpoint: bool = False
    description: str = ""


class AgentRegistry:
    """The registered agents, and the discovery that imports the agent modules of a package
    once so that they can register theirs (a module that fails to import is remembered, for
    the "unknown agent" error)."""

    def __init__(self, package: str = "agents",
                 core_modules: frozenset[str] = frozenset({"policies"})) -> None:
        self.package = package
        self.core_modules = core_modules
        self.entries: dict[str, AgentEntry] = {}
        self.plugin_errors: dict[str, str] = {}
        self.discovered = False

    def register(self, name: str, factory: AgentFactory, *, needs_checkpoint: bool = False,
                 description: str = "", overwrite: bool = False) -> None:
        """Register ``factory(env, checkpoint=None, seed=0) -> Agent`` under ``name``."""
        if not isinstance(name, str) or not name or any(c.isspace() for c in name):
            raise ValueError(f"agent name must be a non-empty string without spaces, got "
                             f"{name!r}")
        if not callable(factory):
            raise ValueError(f"factory for agent {name!r} is not callable")
        if name in self.entries and not overwrite and self.entries[name].factory is not factory:
            raise ValueError(f"agent {name!r} is already registered (pass overwrite=True)")
        self.entries[name] = AgentEntry(factory, needs_checkpoint, description)

    def discover(self) -> None:
        """Import the modules of the package once, so they can register agents."""
        if self.discovered:
            return
        self.discovered = True
        package = importlib.import_module(self.package)
        for mod in pkgutil.iter_modules(package.__path__):
            if mod.name in self.core_modules or mod.name.startswith("_"):
                continue
            try:
                importlib.import_module(f"{self.package}.{mod.name}")
            except Exception as exc:  # a broken plugin must not break the built-in agents
                self.plugin_errors[mod.name] = f"{type(exc).__name__}: {exc}".replace("\n", " ")

    def available(self) -> dict[str, AgentEntry]:
        """All registered agents (after the discovery)."""
        self.discover()
        return dict(self.entries)

    def copy(self) -> AgentRegistry:
        """The same entries, with the discovery still to run (e.g. a test's own registry,
        which sees agent modules added to the package's path)."""
        other = AgentRegistry(self.package, self.core_modules)
        other.entries = dict(self.entries)
        return other


#: The registry that :func:`register_agent`, :func:`available_agents` and :func:`make_agent`
#: use (looked up at each call).
REGISTRY = AgentRegistry()


def register_agent(
    name: str,
    factory: AgentFactory,
    *,
    needs_checkpoint: bool = False,
    description: str = "",
    overwrite: bool = False,
) -> None:
    """Register ``factory(env, checkpoint=None, seed=0) -> Agent`` under ``name``."""
    REGISTRY.register(name, factory, needs_checkpoint=needs_checkpoint,
                      description=description, overwrite=overwrite)


def available_agents() -> dict[str, AgentEntry]:
    """All registered agents (after importing the agent modules of this package)."""
    return REGISTRY.available()


def make_agent(
    name: str,
    env: gym.Env,
    checkpoint: str | Path | None = None,
    seed: int = 0,
    **kwargs: Any,
) -> Agent:
    """Build agent ``name`` for ``env``; bad names or checkpoint use raise ValueError."""
    agents = available_agents()
    if name not in agents:
        msg = f"--agent: unknown agent {name!r}; available: {', '.join(sorted(agents))}"
        if REGISTRY.plugin_errors:
            failed = "; ".join(f"agents.{m} ({e})"
                               for m, e in sorted(REGISTRY.plugin_errors.items()))
            msg += f"; modules that failed to import: {failed}"
        raise UsageError(msg)
    entry = agents[name]
    if entry.needs_checkpoint and checkpoint is None:
        raise UsageError(f"--checkpoint is required for agent {name!r}")
    if not entry.needs_checkpoint and checkpoint is not None:
        raise UsageError(f"--checkpoint is not used by agent {name!r}; drop it")
    try:
        agent = entry.factory(env, checkpoint=checkpoint, seed=seed, **kwargs)
    except UsageError:
        raise
    except ValueError as exc:  # a factory refusing this env/checkpoint is a usage problem
        raise UsageError(f"--agent {name}: {exc}") from exc
    if not isinstance(agent, Agent):
        raise TypeError(f"factory of agent {name!r} returned {type(agent).__name__}, no predict()")
    return agent


# --------------------------------------------------------------------------- built-ins
class RandomAgent:
    """Uniform random actions from a seeded copy of the action space (ignores observations)."""

    def __init__(self, action_space: gym.Space, seed: int = 0) -> None:
        self.action_space = action_space
        self._space = copy.deepcopy(action_space)  # own RNG: do not reseed the env's space
        self._space.seed(seed)

    def predict(self, obs: np.ndarray, deterministic: bool = True) -> np.ndarray:
        return self._space.sample()


class SB3Agent:
    """An SB3 model plus (optional) VecNormalize statistics, as an :class:`Agent`."""

    def __init__(self, model: Any, vecnormalize: Any | None = None, files: Any = None) -> None:
        self.model = model
        self.vecnormalize = vecnormalize
        self.files = files

    def predict(self, obs: np.ndarray, deterministic: bool = True) -> np.ndarray:
        if self.vecnormalize is not None:
            obs = self.vecnormalize.normalize_obs(np.asarray(obs))
        action, _ = self.model.predict(obs, deterministic=deterministic)
        return action


def load_sb3_agent(
    checkpoint: str | Path,
    env: gym.Env | None = None,
    env_id: str = "?",
    which: str = "auto",
    device: str = "cpu",
) -> SB3Agent:
    """Load a PPO run folder or zip (+ matching VecNormalize) and check it fits ``env``."""
    files: CheckpointFiles = resolve_checkpoint(checkpoint, which)
    model = load_ppo(files.model, device=device)
    vecnorm = load_vecnormalize(files.vecnormalize) if files.vecnormalize else None
    if env is not None:
        check_spaces(model.observation_space, model.action_space, env, files.model, env_id)
        if vecnorm is not None:
            check_spaces(vecnorm.observation_space, vecnorm.action_space, env,
                         files.vecnormalize, env_id)
    elif vecnorm is not None and vecnorm.observation_space.shape != model.observation_space.shape:
        raise CheckpointError(
            f"{files.vecnormalize} does not match {files.model} (observation shapes differ)"
        )
    return SB3Agent(model, vecnorm, files)


def _make_random(env: gym.Env, checkpoint: Any = None, seed: int = 0) -> Agent:
    return RandomAgent(env.action_space, seed=seed)


def _make_ppo(env: gym.Env, checkpoint: Any = None, seed: int = 0, which: str = "auto") -> Agent:
    spec = getattr(env, "spec", None)
    env_id = spec.id if spec is not None else "?"
    return load_sb3_agent(checkpoint, env, env_id=env_id, which=which)


register_agent("random", _make_random, description="uniform random actions (seeded)")
register_agent(
    "ppo",
    _make_ppo,
    needs_checkpoint=True,
    description="SB3 PPO checkpoint (run folder or .zip) with its VecNormalize statistics",
)
