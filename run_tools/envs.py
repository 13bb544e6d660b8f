"""Env construction for the CLIs: id checks, ``gym.make`` with named errors, SB3 vector envs."""

from __future__ import annotations

import difflib
import importlib
from collections.abc import Callable
from pathlib import Path
from typing import Any

import gymnasium as gym

from run_tools.errors import UsageError
from run_tools.runtime import ignore_interrupts_in_worker, route_mujoco_warnings
from run_tools.seeds import check_n_envs


def ensure_env_registered(env_id: str, arg: str = "--env") -> str:
    """Make sure ``env_id`` is registered and return the id to pass to ``gym.make``.

    Accepts ``"module:EnvId"`` (the module is imported first, as in ``gym.make``) and
    namespaced ids such as ``grasp_env/GraspCylinder-v0`` (the namespace is imported if it is
    an importable package, so ``import grasp_env`` registers its envs, also in subprocesses).
    """
    if not isinstance(env_id, str) or not env_id.strip():
        raise UsageError(f"{arg} must be a non-empty env id, got {env_id!r}")
    module_name, _, bare_id = env_id.rpartition(":")
    if module_name:
        try:
            importlib.import_module(module_name)
        except ImportError as exc:
            raise UsageError(
                f"{arg} {env_id!r}: cannot import module {module_name!r} ({exc})"
            ) from None
    if bare_id not in gym.registry and "/" in bare_id:
        namespace = bare_id.split("/", 1)[0]
        try:
            importlib.import_module(namespace)
        except ModuleNotFoundError as exc:
            if exc.name != namespace:  # the package exists but is broken
                raise UsageError(
                    f"{arg} {env_id!r}: importing {namespace!r} failed ({exc})"
                ) from None
        except ImportError as exc:
            raise UsageError(f"{arg} {env_id!r}: importing {namespace!r} failed ({exc})") from None
    if bare_id not in gym.registry:
        close = difflib.get_close_matches(bare_id, list(gym.registry), n=3)
        hint = f"; did you mean {', '.join(close)}?" if close else ""
        raise UsageError(f"{arg}: unknown env id {bare_id!r}{hint}")
    return env_id


def make_env(env_id: str, env_kwargs: dict[str, Any] | None = None) -> gym.Env:
    """``gym.make`` with the registration check and constructor errors tied to the env id.

    A ``render_mode`` that is not a string is refused here: gymnasium's own ``make`` fails on
    one with an AttributeError from inside itself (``'int' object has no attribute
    'endswith'``, gymnasium 1.4)."""
    ensure_env_registered(env_id)
    render_mode = (env_kwargs or {}).get("render_mode")
    if render_mode is not None and not isinstance(render_mode, str):
        raise UsageError(f"--env-kwargs render_mode={render_mode!r}: a render mode is a name "
                         "such as rgb_array or human")
    try:
        return gym.make(env_id, **(env_kwargs or {}))
    except (TypeError, ValueError) as exc:
        raise UsageError(
            f"--env {env_id!r}: gym.make failed with env kwargs {env_kwargs or {}}: {exc}"
        ) from None


class EnvFactory:
    """Picklable env constructor for ``SubprocVecEnv`` workers.

    A class rather than a closure: SB3 starts workers with ``forkserver``/``spawn``, so the
    factory is pickled, and it re-runs the registration (``import grasp_env``) in the worker.
    In a worker it also leaves SIGINT/SIGTERM to the main process (which saves a checkpoint)
    and sends MuJoCo's warnings to the ``mujoco`` logger (and ``mujoco_log``, if given).
    ``wrap``, if given, wraps the env inside the Monitor (``Monitor(wrap(gym.make(...)))``,
    so the Monitor records the episodes as the wrapper ran them); it is pickled with the
    factory, so it must be picklable too (a module-level function or a class instance).
    """

    def __init__(
        self,
        env_id: str,
        env_kwargs: dict[str, Any] | None = None,
        monitor_file: str | None = None,
        mujoco_log: str | None = None,
        wrap: Callable[[gym.Env], gym.Env] | None = None,
    ) -> None:
        self.env_id = env_id
        self.env_kwargs = dict(env_kwargs or {})
        self.monitor_file = monitor_file
        self.mujoco_log = mujoco_log
        self.wrap = wrap

    def __call__(self) -> gym.Env:
        from stable_baselines3.common.monitor import Monitor

        ignore_interrupts_in_worker()
        route_mujoco_warnings(self.mujoco_log)
        env = make_env(self.env_id, self.env_kwargs)
        if self.wrap is not None:
            try:
                env = self.wrap(env)
            except BaseException:
                env.close()
                raise
        return Monitor(env, filename=self.monitor_file)


def make_vec_env(
    env_id: str,
    n_envs: int,
    env_kwargs: dict[str, Any] | None = None,
    vec_env: str = "auto",
    monitor_dir: Path | None = None,
    monitor_prefix: str = "env",
    mujoco_log: Path | None = None,
    wrap: Callable[[gym.Env], gym.Env] | None = None,
) -> Any:
    """Build a Monitor-wrapped ``DummyVecEnv``/``SubprocVecEnv`` (not yet seeded or normalised).

    ``vec_env="auto"`` uses ``SubprocVecEnv`` when ``n_envs > 1``: on the 2-core target
    machine stepping the MuJoCo envs in parallel is where PPO spends its time. MuJoCo's
    warnings of every worker go to ``mujoco_log`` when it is given. ``wrap`` (picklable)
    wraps every worker's env inside its Monitor (see :class:`EnvFactory`).
    """
    from stable_baselines3.common.vec_env import DummyVecEnv, SubprocVecEnv

    check_n_envs(n_envs)
    if vec_env not in ("auto", "dummy", "subproc"):
        raise UsageError(f"--vec-env must be auto, dummy or subproc, got {vec_env!r}")
    ensure_env_registered(env_id)
    if monitor_dir is not None:
        monitor_dir.mkdir(parents=True, exist_ok=True)
    fns = [
        EnvFactory(
            env_id,
            env_kwargs,
            None if monitor_dir is None else str(monitor_dir / f"{monitor_prefix}_{rank:02d}"),
            None if mujoco_log is None else str(mujoco_log),
            wrap,
        )
        for rank in range(n_envs)
    ]
    # Build one env in this process first: constructor (and ``wrap``) errors then surface
    # as a clear error here instead of an EOFError from a dead worker.
    fns[0]().close()
    use_subproc = vec_env == "subproc" or (vec_env == "auto" and n_envs > 1)
    return SubprocVecEnv(fns) if use_subproc else DummyVecEnv(fns)


