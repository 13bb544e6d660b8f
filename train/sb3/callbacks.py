"""SB3 callbacks of ``python -m train``: checkpoints, info logging, seeded validation."""

from __future__ import annotations

from collections import defaultdict
from pathlib import Path
from typing import Any

import torch
from stable_baselines3.common.callbacks import BaseCallback, EvalCallback

from run_tools.info_scalars import info_scalars
from train.policy_parts import actor_parameters, mean_action
from train.sb3.recorder import RunRecorder


class AtomicCheckpointCallback(BaseCallback):
    """Checkpoint every ``save_freq`` timesteps (counted over all envs), atomically."""

    def __init__(self, recorder: RunRecorder, save_freq: int, verbose: int = 0) -> None:
        super().__init__(verbose)
        self.recorder = recorder
        self.save_freq = int(save_freq)
        self._next = 0

    def _on_training_start(self) -> None:
        if self.save_freq > 0:
            self._next = (self.num_timesteps // self.save_freq + 1) * self.save_freq

    def _on_step(self) -> bool:
        if self.save_freq > 0 and self.num_timesteps >= self._next:
            path = self.recorder.save_checkpoint(self.model)
            self._next = (self.num_timesteps // self.save_freq + 1) * self.save_freq
            if self.verbose:
                print(f"checkpoint: {path}")
        return True


class InfoMetricsCallback(BaseCallback):
    """Log the rollout mean of every ``info["reward_<term>"]`` as ``reward/<term>`` and of the
    grasp metrics (``epsilon``, ``wrench_residual``, ...) as ``metrics/<key>``.

    Means are over all env steps of the rollout; keys an env does not report are skipped.
    """

    def __init__(self) -> None:
        super().__init__(0)
        self._sum: dict[str, float] = defaultdict(float)
        self._count: dict[str, int] = defaultdict(int)

    def _on_step(self) -> bool:
        for info in self.locals.get("infos", ()):
            for key, value in info_scalars(info).items():
                self._sum[key] += value
                self._count[key] += 1
        return True

    def _on_rollout_end(self) -> None:
        for key in sorted(self._sum):
            name = (f"reward/{key[len('reward_'):]}" if key.startswith("reward_")
                    else f"metrics/{key}")
            self.logger.record(name, self._sum[key] / self._count[key])
        self._sum.clear()
        self._count.clear()


class SaveBestCallback(BaseCallback):
    """Called by the EvalCallback on a new best: save model + matching VecNormalize atomically.

    (SB3's own ``best_model_save_path`` writes the model non-atomically and without the
    VecNormalize statistics of that moment, which the final statistics do not match.)
    """

    def __init__(self, recorder: RunRecorder) -> None:
        super().__init__(0)
        self.recorder = recorder

    def _on_step(self) -> bool:
        assert self.parent is not None
        self.recorder.save_best(self.model, self.parent.best_mean_reward)
        return True


class StopOnInterrupt(BaseCallback):
    """Stop ``learn`` at the next env step once SIGINT/SIGTERM set the flag (the caller then
    saves a checkpoint); the gradient update under way, if any, finishes first."""

    def __init__(self, flag: Any) -> None:
        super().__init__(0)
        self.flag = flag

    def _on_step(self) -> bool:
        return self.flag.signum is None


class SeededEvalCallback(EvalCallback):
    """EvalCallback on a fixed validation set, on the run's global timestep schedule.

    The eval env is re-seeded before every evaluation, so successive "best model" comparisons
    are on the same episodes. Evaluations happen when the run's total timestep count reaches
    a multiple of ``eval_every`` (counted over all envs), so a resumed run evaluates at the
    same points as an uninterrupted one (SB3's own ``eval_freq`` counts calls).
    """

    def __init__(self, *args: Any, validation_seed: int, eval_every: int,
                 **kwargs: Any) -> None:
        if isinstance(eval_every, bool) or not isinstance(eval_every, int) or eval_every < 1:
            raise ValueError(f"eval_every must be a positive integer, got {eval_every!r}")
        super().__init__(*args, eval_freq=1, **kwargs)  # the parent evaluates when called
        self.validation_seed = int(validation_seed)
        self.eval_every = eval_every
        self._next = eval_every

    def _on_training_start(self) -> None:
        super()._on_training_start()
        self._next = (self.num_timesteps // self.eval_every + 1) * self.eval_every

    def _on_step(self) -> bool:
        if self.num_timesteps < self._next:
            return True
        self._next = (self.num_timesteps // self.eval_every + 1) * self.eval_every
        self.eval_env.seed(self.validation_seed)
        return super()._on_step()


class FreezeActorCallback(BaseCallback):
    """Keep the actor's parameters (policy network, action head, log std) out of the
    gradient steps of every rollout that ends within the run's first ``until`` timesteps:
    PPO's updates then train only the value function, which learns the returns of a started
    policy (behaviour cloning) before the policy moves. Checked before each rollout's
    update, so it also holds across ``--resume`` (it reads the model's timestep count)."""

    def __init__(self, until: int, verbose: int = 0) -> None:
        super().__init__(verbose)
        self.until = int(until)
        self.frozen: bool | None = None

    def _actor_parameters(self) -> list[Any]:
        return actor_parameters(self.model.policy, with_log_std=True)

    def _apply(self) -> None:
        frozen = self.model.num_timesteps <= self.until
        if frozen != self.frozen:
            for p in self._actor_parameters():
                p.requires_grad_(not frozen)
            self.frozen = frozen
            self.logger.record("train/actor_frozen", float(frozen))

    def _on_training_start(self) -> None:
        self._apply()

    def _on_rollout_end(self) -> None:
        self._apply()

    def _on_step(self) -> bool:
        return True

    def _on_training_end(self) -> None:
        for p in self._actor_parameters():
            p.requires_grad_(True)


class BCRegularizer(BaseCallback):
    """Behaviour-cloning steps between PPO updates (a DAPG-style demonstration term, as
    Rajeswaran et al. used on Adroit): after each update, ``batches`` minibatches of
    ``weight x (1 - t / target)`` times the mean squared error between the policy's mean
    action and the demonstrated action, on the demonstrations' observations normalised as
    the run normalises them, stepped by PPO's own optimiser (its learning rate, its gradient
    clipping), so the weight sets the term's size against PPO's loss. Why: a cloned policy
    fine-tuned by PPO alone can lose what it copied before its stochastic rollouts succeed
    (docs/lift_baseline.md)."""

    def __init__(self, data: Path, weight: float, batches: int, target: int,
                 not_before: int = 0, verbose: int = 0) -> None:
        super().__init__(verbose)
        self.data, self.weight, self.batches = Path(data), float(weight), int(batches)
        self.target, self.not_before = int(target), int(not_before)
        self._updates_seen = False

    def _on_training_start(self) -> None:
        import numpy as np

        arrays = np.load(self.data)
        obs, actions = arrays["observations"], arrays["actions"]
        vecnorm = self.model.get_vec_normalize_env()
        if vecnorm is not None:
            obs = vecnorm.normalize_obs(obs)
        self.obs = torch.as_tensor(obs, dtype=torch.float32)
        self.actions = torch.as_tensor(actions, dtype=torch.float32)
        self.gen = torch.Generator().manual_seed(int(self.model.seed or 0))

    def _on_rollout_start(self) -> None:
        # the first rollout of a session comes before any PPO update of it
        if not self._updates_seen:
            self._updates_seen = True
            return
        t = self.model.num_timesteps
        weight = self.weight * max(0.0, 1.0 - t / self.target)
        if weight <= 0 or t <= self.not_before:
            return
        policy = self.model.policy
        size = self.model.batch_size
        total = 0.0
        for _ in range(self.batches):
            idx = torch.randint(len(self.obs), (size,), generator=self.gen)
            loss = weight * torch.mean((mean_action(policy, self.obs[idx])
                                        - self.actions[idx]) ** 2)
            policy.optimizer.zero_grad()
            loss.backward()
            torch.nn.utils.clip_grad_norm_(policy.parameters(), self.model.max_grad_norm)
            policy.optimizer.step()
            total += loss.item()
        self.logger.record("train/bc_loss", total / self.batches)
        self.logger.record("train/bc_weight", weight)

    def _on_step(self) -> bool:
        return True
