"""Banks of states along the scripted lift reference's successful episodes, for
:class:`grasp_env.wrappers.StartStateCurriculum`.

Why: a reset-state curriculum starts training episodes from states the learner could not
reach yet; this records them once. The scripted reference (:class:`agents.scripted_lift.
ScriptedLiftAgent`) runs on the exact env id and ``gymnasium.make`` arguments of the
training env (a state only fits an env of the same class and arguments, see
``StateMismatchError``); each successful episode keeps every ``every``-th state (step 0
included) and nothing of the reference's actions. Episodes use the seed block
``run_tools.seeds.reference_state_seed``, disjoint from training, validation, held-out
evaluation and demonstrations.

A bank is one gzip-compressed pickle: a header (format, env id and kwargs, seeds, versions)
and the trajectories. Loading checks the header against the env it is meant for.
Pickles: load only banks you trust. :func:`start_success` measures which starts a trivial
policy already holds (where a curriculum's frontier has work to do). CLI::

    python -m agents.reference_states --env grasp_env/LiftCylinder-v0 \\
        --env-kwargs '{"timestep": 0.004, "frame_skip": 10}' --episodes 32 --every 5 \\
        --out runs/states.pkl
    python -m agents.reference_states --probe runs/states.pkl --starts 120,100,80
    python -m agents.reference_states --probe RUN/start_states.pkl --starts 0,5,10,15,20 \\
        --policies '' --checkpoint RUN/checkpoints/model_1000000_steps.zip
"""

from __future__ import annotations

import argparse
import dataclasses
import gzip
import json
import pickle
import sys
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np

from grasp_env.envs.state import EnvState
from run_tools.errors import UsageError, run_cli
from run_tools.seeds import reference_state_seed

__all__ = ["BANK_FORMAT", "PROBE_POLICIES", "StateBank", "StateBankError", "load_bank", "main",
           "probe_action", "record_bank", "record_trajectory", "save_bank", "start_success"]

#: Written in every bank's header; a loader refuses any other.
BANK_FORMAT = "grasp_env.reference_states/1"
#: Episodes tried per trajectory wanted before a bank gives up (the scripted lift succeeds
#: on 75-97 % of episodes, docs/v1_physics.md).
TRIES_PER_TRAJECTORY = 4
#: Trivial policies of the start probe: the zero action (wrist still, tendons at half), every
#: tendon at -0.2 or +0.5 with the wrist still, the initial policy of a PPO run with
#: ``log_std_init: -1`` (Gaussian noise of standard deviation e^-1 around zero, clipped) and
#: uniform random actions.
PROBE_POLICIES = ("zero", "tendons-0.2", "tendons+0.5", "ppo_start", "random")


class StateBankError(UsageError):
    """A state bank file is not one, or was recorded for another env."""


@dataclasses.dataclass(frozen=True)
class StateBank:
    """Recorded trajectories and what they were recorded on.

    ``trajectories[j]``: every ``every``-th :class:`EnvState` of the successful reference
    episode reset with ``seeds[j]``; ``tried``: episodes run to get them;
    ``versions``: package versions and git commit of the recording."""

    env_id: str
    env_kwargs: dict[str, Any]
    every: int
    seed: int
    seeds: list[int]
    tried: int
    versions: dict[str, Any]
    trajectories: list[list[EnvState]]

    def header(self) -> dict[str, Any]:
        """Everything but the trajectories (what config files and logs show)."""
        return {"format": BANK_FORMAT, "env_id": self.env_id, "env_kwargs": self.env_kwargs,
                "every": self.every, "seed": self.seed, "seeds": list(self.seeds),
                "tried": self.tried, "versions": self.versions,
                "states": sum(len(t) for t in self.trajectories)}


def record_trajectory(env: gym.Env, seed: int, every: int) -> tuple[list[EnvState], bool]:
    """Run the scripted lift reference for one episode reset with ``seed``: every
    ``every``-th state (from step 0) and whether the episode succeeded."""
    from agents.scripted_lift import ScriptedLiftAgent

    base = env.unwrapped
    obs, info = env.reset(seed=seed)
    agent = ScriptedLiftAgent(env)
    agent.reset(obs, info)
    states = [base.get_state()]
    while True:
        obs, _, terminated, truncated, info = env.step(agent.predict(obs))
        if base.step_count % every == 0:
            states.append(base.get_state())
        if terminated or truncated:
            return states, bool(info["is_success"])


def record_bank(env_id: str, env_kwargs: dict[str, Any] | None = None, episodes: int = 32,
                every: int = 5, seed: int = 0) -> StateBank:
    """``episodes`` successful reference trajectories on ``gymnasium.make(env_id,
    **env_kwargs)``, episode ``i`` reset with ``reference_state_seed(seed, i)``;
    :class:`StateBankError` if fewer than that succeed in ``TRIES_PER_TRAJECTORY`` x
    ``episodes`` tries."""
    from run_tools.envs import make_env
    from run_tools.provenance import collect_versions

    for name, value in (("episodes", episodes), ("every", every)):
        if isinstance(value, bool) or not isinstance(value, int) or value < 1:
            raise UsageError(f"{name} must be a positive integer, got {value!r}")
    kwargs = dict(env_kwargs or {})
    env = make_env(env_id, kwargs)
    trajectories: list[list[EnvState]] = []
    seeds: list[int] = []
    tried = 0
    try:
        while len(trajectories) < episodes:
            if tried >= TRIES_PER_TRAJECTORY * episodes:
                raise StateBankError(
                    f"the scripted reference succeeded in only {len(trajectories)} of {tried} "
                    f"episodes of {env_id} {kwargs}; {episodes} were asked for")
            episode_seed = reference_state_seed(seed, tried)
            tried += 1
            states, success = record_trajectory(env, episode_seed, every)
            if success:
                trajectories.append(states)
                seeds.append(episode_seed)
    finally:
        env.close()
    return StateBank(env_id, kwargs, every, seed, seeds, tried, collect_versions(),
                     trajectories)


def save_bank(bank: StateBank, path: str | Path) -> Path:
    """Write ``bank`` to ``path`` (gzip-compressed pickle, written atomically)."""
    from run_tools.atomic import atomic_write

    payload = {"header": bank.header(), "trajectories": bank.trajectories}

    def write(handle: Any) -> None:
        with gzip.GzipFile(fileobj=handle, mode="wb", compresslevel=6, mtime=0) as zipped:
            pickle.dump(payload, zipped, protocol=pickle.HIGHEST_PROTOCOL)

    return atomic_write(path, write)


def load_bank(path: str | Path, env_id: str | None = None,
              env_kwargs: dict[str, Any] | None = None) -> StateBank:
    """The bank at ``path``; given ``env_id`` / ``env_kwargs``, :class:`StateBankError`
    unless it was recorded on exactly those (a pickle: load only trusted files)."""
    path = Path(path)
    try:
        with gzip.open(path, "rb") as handle:
            payload = pickle.load(handle)  # noqa: S301 - the run's own file, documented
    except (OSError, EOFError, pickle.UnpicklingError) as exc:
        raise StateBankError(f"{path} is not a state bank ({exc})") from None
    header = payload.get("header") if isinstance(payload, dict) else None
    if not isinstance(header, dict) or header.get("format") != BANK_FORMAT:
        raise StateBankError(f"{path} is not a state bank of format {BANK_FORMAT}")
    trajectories = payload.get("trajectories")
    if not isinstance(trajectories, list) or not trajectories or not all(
            isinstance(t, list) and t and all(isinstance(s, EnvState) for s in t)
            for t in trajectories):
        raise StateBankError(f"{path}: its trajectories are not lists of EnvState")
    if env_id is not None and header["env_id"] != env_id:
        raise StateBankError(f"{path} was recorded on {header['env_id']}, not {env_id}")
    if env_kwargs is not None and header["env_kwargs"] != dict(env_kwargs):
        raise StateBankError(f"{path} was recorded with env kwargs {header['env_kwargs']}, "
                             f"not {dict(env_kwargs)}")
    return StateBank(header["env_id"], dict(header["env_kwargs"]), int(header["every"]),
                     int(header["seed"]), list(header["seeds"]), int(header["tried"]),
                     dict(header["versions"]), trajectories)


def probe_action(name: str, shape: tuple[int, ...], rng: np.random.Generator) -> np.ndarray:
    """One action of the probe policy ``name`` (:data:`PROBE_POLICIES`)."""
    from grasp_env.envs.lift import WRIST_COMMANDS

    action = np.zeros(shape, dtype=np.float32)
    if name.startswith("tendons"):
        action[WRIST_COMMANDS:] = float(name[len("tendons"):])
    elif name == "ppo_start":
        action[:] = np.clip(rng.normal(0.0, np.exp(-1.0), shape), -1.0, 1.0)
    elif name == "random":
        action[:] = rng.uniform(-1.0, 1.0, shape)
    elif name != "zero":
        raise UsageError(f"unknown probe policy {name!r} (one of {', '.join(PROBE_POLICIES)})")
    return action


def start_success(env: gym.Env, trajectories: Sequence[Sequence[EnvState]], step: int,
                  policy: str | Any, seed: int = 0) -> tuple[int, int]:
    """Episodes of ``policy`` restored at recorded step ``step`` of each trajectory that has
    one and run to the env's horizon: (successes, episodes). A success ends in
    ``is_success`` without being terminated (dropped or crushed).

    ``policy``: a probe policy's name (:data:`PROBE_POLICIES`), or an agent with
    ``predict(obs, deterministic=True)`` (``agents.policies.make_agent``, e.g. a training
    checkpoint: which starts a learned policy holds shows where a curriculum stalls).
    """
    base = env.unwrapped
    rng = np.random.default_rng(seed)
    if isinstance(policy, str):
        def act(obs: np.ndarray) -> np.ndarray:
            return probe_action(policy, env.action_space.shape, rng)
    else:
        def act(obs: np.ndarray) -> np.ndarray:
            return policy.predict(obs, deterministic=True)
    successes = episodes = 0
    for trajectory in trajectories:
        state = next((s for s in trajectory if s.step == step), None)
        if state is None:
            continue
        obs, _ = env.reset(options={"state": state})
        episodes += 1
        terminated, info = False, {}
        while base.step_count < base.time_horizon and not terminated:
            obs, _, terminated, _, info = env.step(act(obs))
        successes += bool(info.get("is_success", False)) and not terminated
    return successes, episodes


def _probe(bank_file: str, starts: str, n_trajectories: int, policies: str,
           checkpoints: Sequence[str] = ()) -> None:
    from agents.policies import make_agent
    from run_tools.envs import make_env

    bank = load_bank(bank_file)
    env = make_env(bank.env_id, bank.env_kwargs)
    names = [name for name in policies.split(",") if name]
    columns: list[tuple[str, str | Any]] = [(name, name) for name in names]
    columns += [(f"ppo {Path(path).name}", make_agent("ppo", env, checkpoint=path))
                for path in checkpoints]
    if not columns:
        raise UsageError("--probe: give --policies or --checkpoint (nothing to run)")
    trajectories = bank.trajectories[:n_trajectories]
    print(f"{bank.env_id} {bank.env_kwargs}: success from recorded step, "
          f"{len(trajectories)} trajectories")
    print("| start step | " + " | ".join(title for title, _ in columns) + " |")
    print("|---" * (len(columns) + 1) + "|")
    for step in (int(x) for x in starts.split(",")):
        cells = ["{}/{}".format(*start_success(env, trajectories, step, policy))
                 for _, policy in columns]
        print(f"| {step} | " + " | ".join(cells) + " |", flush=True)
    env.close()


def _parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="python -m agents.reference_states",
        description="Record the scripted lift reference's successful episodes as a bank of "
                    "states for a reset-state curriculum (docs/curriculum.md).")
    parser.add_argument("--env", help="lift env id, as in training (to record a bank)")
    parser.add_argument("--env-kwargs", default="{}",
                        help="gymnasium.make kwargs as JSON, exactly the training env's")
    parser.add_argument("--episodes", type=int, default=32,
                        help="successful trajectories to keep")
    parser.add_argument("--every", type=int, default=5, help="keep every this-th step")
    parser.add_argument("--seed", type=int, default=0, help="bank seed (seed block)")
    parser.add_argument("--out", help="bank file to write")
    parser.add_argument("--probe", metavar="BANK",
                        help="instead of recording: success of trivial policies started from "
                             "this bank's states (a markdown table)")
    parser.add_argument("--starts", default="120,110,100,90,80,70",
                        help="--probe: recorded steps to start from, comma-separated")
    parser.add_argument("--trajectories", type=int, default=16,
                        help="--probe: first this many trajectories of the bank")
    parser.add_argument("--policies", default=",".join(PROBE_POLICIES),
                        help="--probe: comma-separated, of " + ", ".join(PROBE_POLICIES)
                             + " ('' for none)")
    parser.add_argument("--checkpoint", action="append", default=[], metavar="PATH",
                        help="--probe: also a PPO checkpoint (run folder or model zip with its "
                             "VecNormalize file), deterministic; repeatable")
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    args = _parser().parse_args(argv)
    if args.probe is not None:
        _probe(args.probe, args.starts, args.trajectories, args.policies, args.checkpoint)
        return 0
    if args.env is None or args.out is None:
        raise UsageError("give --env and --out to record a bank (or --probe BANK)")
    try:
        kwargs = json.loads(args.env_kwargs)
    except json.JSONDecodeError as exc:
        raise UsageError(f"--env-kwargs is not JSON ({exc})") from None
    if not isinstance(kwargs, dict):
        raise UsageError("--env-kwargs must be a JSON object")
    bank = record_bank(args.env, kwargs, args.episodes, args.every, args.seed)
    path = save_bank(bank, args.out)
    size = path.stat().st_size / 1e6
    print(f"{path}: {len(bank.trajectories)} trajectories ({bank.tried} episodes tried), "
          f"{bank.header()['states']} states, {size:.1f} MB")
    return 0


if __name__ == "__main__":
    sys.exit(run_cli(main))
