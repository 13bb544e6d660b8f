"""``python -m train.bc``: behaviour cloning of a Minari dataset into a PPO policy.

    python -m train.bc --dataset grasp_env/LiftCylinder-scripted-v0 --run-dir runs/bc_cyl
    python -m train --env grasp_env/LiftCylinder-v0 --init-policy runs/bc_cyl ...

Why: the lift tasks need a long chain of right moves (reach, close, lift) before the first
success reward, so PPO from scratch spends millions of steps exploring; a policy cloned from
the scripted reference's demonstrations starts where PPO only has to refine.

The policy is *the PPO policy* of the env's entry in the hyperparameter file (same network,
same VecNormalize observation statistics), so ``python -m train --init-policy`` can start
from it and ``python -m eval --agent ppo --checkpoint RUN_DIR`` can evaluate it as it is.
The loss is the mean squared error between the policy's mean action and the demonstrated
action (clipped to the action bounds); the state-independent log std stays at the
hyperparameters' ``log_std_init``, which sets PPO's exploration. Observation statistics
(mean, variance) come from the training demonstrations; the return statistics of reward
normalisation start fresh. Episodes are split into training and validation sets (by
episode, seeded); the epoch with the lowest validation loss is kept.

Run folder: ``final_model.zip`` + ``vecnormalize.pkl`` (a PPO checkpoint), ``config.yaml``,
``command.txt``, ``versions.json``, ``bc_log.csv`` (round, epoch, train / validation loss),
``dagger_log.csv`` (per round: driver, episodes, the driver's success), ``training_data.npz``
(every labelled transition of the last fit) and ``summary.json``. Model files are SB3 zips
holding pickles: load only files you trust.
"""

from __future__ import annotations

import csv
import dataclasses
import json
import math
import os
import shlex
import sys
import time
from dataclasses import field
from pathlib import Path
from typing import Any

import numpy as np
import yaml

from run_tools.argparse_bridge import field_help, parse_dataclass, parse_key_values
from run_tools.atomic import atomic_write_text, save_model_pair_atomic
from run_tools.envs import make_env
from run_tools.errors import UsageError, run_cli
from run_tools.provenance import collect_versions
from run_tools.run_lock import RunFolderLock, ensure_unlocked, holds_run_files
from run_tools.runtime import set_torch_threads
from run_tools.seeds import check_seed, set_global_seed
from train.hyperparams import DEFAULT_HYPERPARAMS, load_hyperparams, resolve_hyperparams
from train.policy_parts import actor_parameters, mean_action

__all__ = ["BCConfig", "Demonstrations", "behaviour_clone", "load_demonstrations", "main"]

SUMMARY_FILE = "summary.json"
LOG_FILE = "bc_log.csv"
DAGGER_LOG = "dagger_log.csv"
TRAINING_DATA = "training_data.npz"



@dataclasses.dataclass
class BCConfig:
    """Arguments of one behaviour-cloning run."""

    dataset: str = field(metadata=field_help(
        "Minari dataset id (python -m eval.collect writes one), e.g. "
        "grasp_env/LiftCylinder-scripted-v0.", metavar="ID"))
    run_dir: str = field(metadata=field_help("Run folder to create (must not exist or be empty).",
                                        metavar="DIR"))
    datasets_path: str | None = field(default=None, metadata=field_help(
        "Folder of the Minari datasets (default: $MINARI_DATASETS_PATH, else "
        "~/.minari/datasets).", metavar="DIR"))
    hyperparams: str = field(default=DEFAULT_HYPERPARAMS, metadata=field_help(
        "YAML file of PPO hyperparameters keyed by env id: the policy network and "
        "normalisation of the dataset's env are taken from it.", metavar="FILE"))
    hp: list[str] = field(default_factory=list, metadata=field_help(
        "Override one hyperparameter, KEY=VALUE (repeatable), as in python -m train.",
        metavar="KEY=VALUE"))
    epochs: int = field(default=100, metadata=field_help(
        "Passes over the training demonstrations."))
    batch_size: int = field(default=256, metadata=field_help("Minibatch size (transitions)."))
    learning_rate: float = field(default=1e-3, metadata=field_help("Adam learning rate."))
    val_fraction: float = field(default=0.1, metadata=field_help(
        "Share of the episodes held out to pick the best epoch, in [0, 0.5)."))
    successes_only: bool = field(default=True, metadata=field_help(
        "Clone only the episodes that succeeded (info is_success on their last step)."))
    dagger_rounds: int = field(default=0, metadata=field_help(
        "DAgger rounds after the first fit: the cloned policy drives --dagger-episodes "
        "episodes, the expert labels every state it visits, the policy is refitted on all "
        "the labelled data (0: plain behaviour cloning)."))
    dagger_episodes: int = field(default=50, metadata=field_help("Episodes per DAgger round."))
    noise_episodes: int = field(default=0, metadata=field_help(
        "DART episodes before the DAgger rounds: the expert drives with Gaussian noise of "
        "std --noise-std on its actions and labels every state with its clean action, "
        "which widens the states the clone learns from (0: none)."))
    noise_std: float = field(default=0.1, metadata=field_help(
        "Std of the DART action noise (action units, the bounds are [-1, 1])."))
    dagger_epochs: int = field(default=30, metadata=field_help("Epochs of each DAgger refit."))
    dagger_beta: float = field(default=0.5, metadata=field_help(
        "DAgger mixing: in round r each step executes the expert's action with probability "
        "beta ** r, else the clone's (0: the clone alone drives), in [0, 1)."))
    expert: str | None = field(default=None, metadata=field_help(
        "Agent that labels the DAgger states (default: the dataset's algorithm name, e.g. "
        "scripted_lift).", metavar="NAME"))
    obs_std_floor: float = field(default=0.0, metadata=field_help(
        "Least standard deviation (observation units) of the normalisation statistics: an "
        "entry nearly constant in the demonstrations (a finger at rest) would otherwise be "
        "scaled up so far that the small deviations of the clone's own states saturate "
        "it."))
    input_noise: float = field(default=0.0, metadata=field_help(
        "Std of Gaussian noise added to the normalised observations of each training "
        "minibatch (in units of each entry's std): a cheap way to make the clone tolerate "
        "states a little off the demonstrations."))
    seed: int = field(default=0, metadata=field_help("Seed of the split, the network init, the "
                                                "minibatch order and the DAgger episodes."))
    torch_threads: int = field(default=1, metadata=field_help("Torch intra-op threads."))

    def validate(self) -> None:
        """Cheap checks; a UsageError names the flag and the bad value."""
        check_seed(self.seed)
        if isinstance(self.noise_episodes, bool) or not 0 <= self.noise_episodes < 50_000:
            raise UsageError(f"--noise-episodes must be in [0, 50000), "
                             f"got {self.noise_episodes!r}")
        if not (math.isfinite(self.dagger_beta) and 0.0 <= self.dagger_beta < 1.0):
            raise UsageError(f"--dagger-beta must be in [0, 1), got {self.dagger_beta!r}")
        if not (math.isfinite(self.input_noise) and self.input_noise >= 0):
            raise UsageError(f"--input-noise must be >= 0 and finite, got {self.input_noise!r}")
        if not (math.isfinite(self.obs_std_floor) and self.obs_std_floor >= 0):
            raise UsageError(f"--obs-std-floor must be >= 0 and finite, "
                             f"got {self.obs_std_floor!r}")
        if not (math.isfinite(self.noise_std) and self.noise_std >= 0):
            raise UsageError(f"--noise-std must be >= 0 and finite, got {self.noise_std!r}")
        for name in ("epochs", "batch_size", "torch_threads", "dagger_episodes",
                     "dagger_epochs"):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, int) or value <= 0:
                raise UsageError(f"--{name.replace('_', '-')} must be a positive integer, "
                                 f"got {value!r}")
        if isinstance(self.dagger_rounds, bool) or not 0 <= self.dagger_rounds < 100:
            raise UsageError(f"--dagger-rounds must be in [0, 100), got {self.dagger_rounds!r}")
        if not (math.isfinite(self.learning_rate) and self.learning_rate > 0):
            raise UsageError(f"--learning-rate must be positive and finite, "
                             f"got {self.learning_rate!r}")
        if not (math.isfinite(self.val_fraction) and 0.0 <= self.val_fraction < 0.5):
            raise UsageError(f"--val-fraction must be in [0, 0.5), got {self.val_fraction!r}")
        run_dir = Path(self.run_dir)
        if run_dir.is_dir():
            ensure_unlocked(run_dir, "--run-dir")  # another cloning (or training) writes it
        if run_dir.exists() and (not run_dir.is_dir() or holds_run_files(run_dir)):
            raise UsageError(f"--run-dir {self.run_dir} exists and is not an empty folder")


@dataclasses.dataclass(frozen=True)
class Demonstrations:
    """Transitions of a Minari dataset, grouped by episode (observation before each action)."""

    env_id: str
    env_kwargs: dict[str, Any]
    observations: list[np.ndarray]  # per episode, (T, obs_dim)
    actions: list[np.ndarray]  # per episode, (T, act_dim)
    successes: np.ndarray  # per episode, bool
    seeds: np.ndarray  # per episode reset seed (-1 if unknown)
    algorithm: str | None  # the agent that recorded it (Minari's algorithm_name)


def load_demonstrations(dataset_id: str, datasets_path: str | None = None) -> Demonstrations:
    """Read a Minari dataset: every episode's observations (without the last one, which has
    no action), actions, success flag and reset seed, and the env it was recorded on."""
    if datasets_path is not None:
        os.environ["MINARI_DATASETS_PATH"] = str(datasets_path)
    import minari

    try:
        dataset = minari.load_dataset(dataset_id)
    except (FileNotFoundError, ValueError) as exc:
        raise UsageError(f"--dataset {dataset_id!r}: cannot load it ({exc})") from None
    spec = dataset.spec.env_spec
    if spec is None:
        raise UsageError(f"--dataset {dataset_id!r} records no env spec, so the env to clone "
                         "for is unknown")
    obs, acts, succ = [], [], []
    meta = dataset.storage.get_episode_metadata(range(dataset.total_episodes))
    seeds = [int(m.get("seed", -1)) if m.get("seed") is not None else -1 for m in meta]
    for ep in dataset.iterate_episodes():
        o = np.asarray(ep.observations, dtype=np.float32)
        a = np.asarray(ep.actions, dtype=np.float32)
        if len(a) == 0 or len(o) != len(a) + 1:
            raise UsageError(f"--dataset {dataset_id!r}: episode {ep.id} has {len(o)} "
                             f"observations for {len(a)} actions")
        obs.append(o[:-1])
        acts.append(a)
        flags = ep.infos.get("is_success") if isinstance(ep.infos, dict) else None
        succ.append(bool(np.asarray(flags)[-1]) if flags is not None else False)
    if not obs:
        raise UsageError(f"--dataset {dataset_id!r} has no episodes")
    algorithm = dataset.storage.metadata.get("algorithm_name")
    return Demonstrations(spec.id, dict(spec.kwargs or {}), obs, acts, np.array(succ),
                          np.array(seeds), None if algorithm is None else str(algorithm))


def _split(n: int, val_fraction: float, rng: np.random.Generator) -> tuple[np.ndarray,
                                                                           np.ndarray]:
    order = rng.permutation(n)
    n_val = int(round(val_fraction * n)) if n > 1 else 0
    return order[n_val:], order[:n_val]


class _Cloner:
    """The PPO policy's actor fitted to (observation, action) pairs by mean squared error;
    the observation statistics are refitted to all the data before each fit."""

    def __init__(self, model: Any, venv: Any, cfg: BCConfig) -> None:
        import torch

        self.torch = torch
        self.model, self.venv, self.cfg = model, venv, cfg
        self.optimiser = torch.optim.Adam(actor_parameters(model.policy), lr=cfg.learning_rate)
        self.gen = torch.Generator().manual_seed(cfg.seed)
        self.best: tuple[float, int, Any] = (math.inf, -1, None)

    def normalise(self, x: np.ndarray) -> np.ndarray:
        return self.venv.normalize_obs(x) if hasattr(self.venv, "obs_rms") else x

    def mean_action(self, x: Any) -> Any:
        return mean_action(self.model.policy, x)

    def act(self, obs: np.ndarray) -> np.ndarray:
        """The deterministic action for one raw observation."""
        torch = self.torch
        with torch.no_grad():
            x = torch.as_tensor(self.normalise(obs[None]), dtype=torch.float32)
            return self.mean_action(x).numpy()[0]

    def fit(self, x: np.ndarray, y: np.ndarray, x_val: np.ndarray, y_val: np.ndarray,
            epochs: int, round_: int) -> list[dict[str, Any]]:
        """``epochs`` passes over (x, y); keep the epoch with the lowest validation loss
        (training loss without validation data); return the per-epoch log rows."""
        torch = self.torch
        if hasattr(self.venv, "obs_rms"):
            self.venv.obs_rms.mean = x.mean(axis=0).astype(np.float64)
            floor = self.cfg.obs_std_floor ** 2
            self.venv.obs_rms.var = np.maximum(x.var(axis=0), floor).astype(np.float64)
            self.venv.obs_rms.count = float(len(x))
        xt = torch.as_tensor(self.normalise(x), dtype=torch.float32)
        yt = torch.as_tensor(y, dtype=torch.float32)
        xv = torch.as_tensor(self.normalise(x_val), dtype=torch.float32)
        yv = torch.as_tensor(y_val, dtype=torch.float32)
        policy = self.model.policy
        rows, best = [], (math.inf, -1, None)
        for epoch in range(1, epochs + 1):
            order = torch.randperm(len(xt), generator=self.gen)
            total = 0.0
            for start in range(0, len(xt), self.cfg.batch_size):
                idx = order[start:start + self.cfg.batch_size]
                inputs = xt[idx]
                if self.cfg.input_noise > 0:
                    inputs = inputs + self.cfg.input_noise * torch.randn(
                        inputs.shape, generator=self.gen)
                loss = torch.mean((self.mean_action(inputs) - yt[idx]) ** 2)
                self.optimiser.zero_grad()
                loss.backward()
                self.optimiser.step()
                total += loss.item() * len(idx)
            train_loss = total / len(xt)
            if len(xv):
                with torch.no_grad():
                    val_loss = float(torch.mean((self.mean_action(xv) - yv) ** 2))
            else:
                val_loss = float("nan")
            score = val_loss if len(xv) else train_loss
            if score < best[0]:
                best = (score, epoch, {k: v.clone() for k, v in policy.state_dict().items()})
            rows.append({"round": round_, "epoch": epoch, "train_mse": round(train_loss, 6),
                         "val_mse": round(val_loss, 6)})
        policy.load_state_dict(best[2])
        self.best = best
        return rows


def _labelled_rollouts(cloner: _Cloner, env_id: str, env_kwargs: dict[str, Any],
                       expert: str, cfg: BCConfig, round_: int, episodes: int,
                       noise_std: float = 0.0) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Episodes labelled by the expert: it is asked for its action on every state visited
    (its own phase logic advances on those states). Round 0 is DART (the expert drives,
    its actions perturbed by Gaussian noise of std ``noise_std``, clipped to the bounds), a
    round >= 1 is DAgger (the cloned policy drives). Return the observations, the expert's
    clean actions and each episode's success."""
    from agents.policies import make_agent
    from run_tools.seeds import dagger_episode_seed

    env = make_env(env_id, env_kwargs)
    rng = np.random.default_rng([cfg.seed, round_])
    low, high = env.action_space.low, env.action_space.high
    try:
        agent = make_agent(expert, env, seed=cfg.seed)
        xs, ys, success = [], [], []
        for i in range(episodes):
            obs, info = env.reset(seed=dagger_episode_seed(cfg.seed, round_, i))
            if hasattr(agent, "reset"):
                agent.reset(obs, info)
            done = False
            while not done:
                label = np.asarray(agent.predict(obs, deterministic=True), np.float32)
                xs.append(obs)
                ys.append(label)
                if round_ == 0:
                    action = np.clip(label + noise_std * rng.standard_normal(label.shape),
                                     low, high).astype(np.float32)
                elif rng.random() < cfg.dagger_beta ** round_:
                    action = label
                else:
                    action = cloner.act(obs)
                obs, _, terminated, truncated, info = env.step(action)
                done = terminated or truncated
            success.append(bool(info.get("is_success", False)))
    finally:
        env.close()
    return np.asarray(xs, np.float32), np.asarray(ys, np.float32), np.array(success)


def behaviour_clone(cfg: BCConfig, argv: list[str]) -> Path:
    """Run behaviour cloning as configured; return the run folder."""
    cfg.validate()
    demos = load_demonstrations(cfg.dataset, cfg.datasets_path)
    keep = np.flatnonzero(demos.successes) if cfg.successes_only else np.arange(
        len(demos.actions))
    if len(keep) < 2:
        raise UsageError(f"--dataset {cfg.dataset!r}: {len(keep)} usable episodes "
                         f"({int(demos.successes.sum())} of {len(demos.actions)} succeeded); "
                         "need at least 2 (or --no-successes-only)")
    expert_name = None
    if cfg.dagger_rounds or cfg.noise_episodes:  # the labelling agent, checked before any work
        from agents.policies import available_agents

        expert_name = cfg.expert or demos.algorithm
        if not expert_name:
            raise UsageError(f"--dataset {cfg.dataset!r} names no agent; pass --expert")
        if expert_name not in available_agents():
            raise UsageError(f"--expert: unknown agent {expert_name!r}; available: "
                             f"{', '.join(sorted(available_agents()))}")
    raw = load_hyperparams(cfg.hyperparams, demos.env_id,
                           parse_key_values(cfg.hp, "--hp") or None)
    hp = resolve_hyperparams(raw)
    set_torch_threads(cfg.torch_threads)
    set_global_seed(cfg.seed)
    rng = np.random.default_rng(cfg.seed)
    train_ep, val_ep = _split(len(keep), cfg.val_fraction, rng)
    train_ep, val_ep = keep[train_ep], keep[val_ep]

    from stable_baselines3 import PPO
    from stable_baselines3.common.vec_env import DummyVecEnv, VecNormalize

    env_kwargs = {**demos.env_kwargs, **hp.env_kwargs}
    probe = make_env(demos.env_id, env_kwargs)
    obs_dim = probe.observation_space.shape
    act_space = probe.action_space
    probe.close()
    got_obs, got_act = demos.observations[0].shape[1:], demos.actions[0].shape[1:]
    if got_obs != obs_dim or got_act != act_space.shape:
        raise UsageError(f"--dataset {cfg.dataset!r}: observations {got_obs} / actions "
                         f"{got_act} do not match {demos.env_id}'s spaces {obs_dim} / "
                         f"{act_space.shape}")
    venv: Any = DummyVecEnv([lambda: make_env(demos.env_id, env_kwargs)])
    x_train = np.concatenate([demos.observations[i] for i in train_ep])
    def in_bounds(actions: np.ndarray) -> np.ndarray:
        return np.clip(actions, act_space.low, act_space.high)

    y_train = in_bounds(np.concatenate([demos.actions[i] for i in train_ep]))
    x_val = (np.concatenate([demos.observations[i] for i in val_ep]) if len(val_ep)
             else x_train[:0])
    y_val = (in_bounds(np.concatenate([demos.actions[i] for i in val_ep])) if len(val_ep)
             else y_train[:0])
    if hp.normalize is not None:
        venv = VecNormalize(venv, **hp.normalize)
    run_dir = Path(cfg.run_dir)
    run_dir.mkdir(parents=True, exist_ok=True)
    with RunFolderLock(run_dir, "--run-dir"):  # one writer, as python -m train
        try:
            model = PPO(env=venv, seed=cfg.seed, device="cpu", verbose=0, **hp.ppo_kwargs)
        except (ValueError, TypeError, RuntimeError, AssertionError) as exc:
            raise UsageError(f"PPO rejected the hyperparameters of {demos.env_id!r} ({exc})") \
                from None
        cloner = _Cloner(model, venv, cfg)
        t0 = time.monotonic()
        log_rows = cloner.fit(x_train, y_train, x_val, y_val, cfg.epochs, round_=0)
        rounds: list[dict[str, Any]] = []
        if expert_name is not None:
            first = 0 if cfg.noise_episodes else 1
            for r in range(first, cfg.dagger_rounds + 1):
                n_ep = cfg.noise_episodes if r == 0 else cfg.dagger_episodes
                x_new, y_new, success = _labelled_rollouts(cloner, demos.env_id, env_kwargs,
                                                           expert_name, cfg, r, n_ep,
                                                           cfg.noise_std)
                x_train = np.concatenate([x_train, x_new])
                y_train = np.concatenate([y_train, in_bounds(y_new)])
                rounds.append({"round": r,
                               "driver": "noisy expert" if r == 0 else
                               f"clone, expert share {cfg.dagger_beta ** r:.3f}",
                               "episodes": n_ep,
                               "driver_success": round(float(success.mean()), 4),
                               "transitions": len(x_train),
                               "wall_clock_s": round(time.monotonic() - t0, 1)})
                who = f"the expert with noise {cfg.noise_std}" if r == 0 else "the cloned policy"
                print(f"round {r}: {who} succeeded in "
                      f"{100 * success.mean():.1f} % of {len(success)} episodes; "
                      f"{len(x_train)} labelled transitions", flush=True)
                log_rows += cloner.fit(x_train, y_train, x_val, y_val,
                                       cfg.epochs if r == 0 else cfg.dagger_epochs, round_=r)
        wall = time.monotonic() - t0
        # every labelled transition the final fit used (raw observations, clipped actions):
        # what --bc-weight in python -m train regularises toward
        np.savez_compressed(run_dir / TRAINING_DATA, observations=x_train, actions=y_train)
        save_model_pair_atomic(model, run_dir / "final_model.zip",
                               venv if isinstance(venv, VecNormalize) else None,
                               run_dir / "vecnormalize.pkl")
        venv.close()
        with open(run_dir / LOG_FILE, "w", newline="") as fh:
            writer = csv.DictWriter(fh, fieldnames=["round", "epoch", "train_mse", "val_mse"])
            writer.writeheader()
            writer.writerows(log_rows)
        if rounds:
            with open(run_dir / DAGGER_LOG, "w", newline="") as fh:
                writer = csv.DictWriter(fh, fieldnames=list(rounds[0]))
                writer.writeheader()
                writer.writerows(rounds)
        best = cloner.best
        summary = {
            "dataset": cfg.dataset, "env_id": demos.env_id, "env_kwargs": env_kwargs,
            "episodes": len(demos.actions), "successful_episodes": int(demos.successes.sum()),
            "train_episodes": len(train_ep), "val_episodes": len(val_ep),
            "train_transitions": len(x_train), "val_transitions": len(x_val),
            "best_epoch": best[1], "best_val_mse": best[0], "wall_clock_s": round(wall, 2),
            "dagger_rounds": rounds,
        }
        atomic_write_text(run_dir / SUMMARY_FILE, json.dumps(summary, indent=2) + "\n")
        atomic_write_text(run_dir / "config.yaml", yaml.safe_dump(
            {"bc_config": dataclasses.asdict(cfg),
             "resolved": {"env_id": demos.env_id, "env_kwargs": env_kwargs, "seed": cfg.seed,
                          "normalize": hp.normalize},
             "hyperparameters": raw}, sort_keys=False))
        atomic_write_text(run_dir / "command.txt", "python -m train.bc " + shlex.join(argv) + "\n")
        atomic_write_text(run_dir / "versions.json",
                          json.dumps(collect_versions(), indent=2) + "\n")
        print(f"behaviour cloning: {len(train_ep)} training / {len(val_ep)} validation episodes "
              f"of {cfg.dataset}, {len(rounds)} DAgger rounds, {len(x_train)} labelled "
              f"transitions; last fit's best epoch {best[1]}, validation MSE {best[0]:.5f}, "
              f"{wall:.1f} s")
        print(f"run folder: {run_dir}")
    return run_dir


def main(argv: list[str]) -> int:
    cfg, _ = parse_dataclass(BCConfig, argv, prog="python -m train.bc",
                             description=__doc__.split("\n\n")[0])
    behaviour_clone(cfg, argv)
    return 0


def cli(argv: list[str] | None = None) -> int:
    return run_cli(main, sys.argv[1:] if argv is None else argv)


if __name__ == "__main__":
    sys.exit(cli())
