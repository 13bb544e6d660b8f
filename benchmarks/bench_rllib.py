"""Ray RLlib's sampling and learner throughput beside the SB3 path, same env, same workers.

Rows (interleaved over ``--rounds`` rounds, medians reported, so machine load hits all alike):

* ``sb3 subproc K``: ``SubprocVecEnv`` with K worker processes (one env each) stepped by an
  SB3 PPO policy (the shipped [256, 256] tanh MlpPolicy, VecNormalize on the observations):
  ``policy.predict`` + ``venv.step``, the loop of SB3's ``collect_rollouts``;
* ``rllib runners K``: RLlib with K remote env runners (one env each, the shipped module and
  MeanStdFilter), ``sample(num_timesteps=N / K)`` on all runners at once and the episodes
  sent back to the driver - what ``algo.train()`` does before the update.

Both run at the same priority (Ray's workers at nice 0, as ``python -m train --backend
rllib`` starts them; Ray's default is 15). Both count env steps over wall-clock, after one
untimed warm-up of the same size (worker
start, kernel loading, first resets). ``per worker`` divides by K; ``rllib / sb3`` is the
slowdown of RLlib's per-worker throughput against SubprocVecEnv's.

Learner: the time of one PPO update on a 2048-step batch (minibatch 256, 10 epochs,
[256, 256] pi and vf nets, one torch thread): SB3's ``model.train()`` on a collected rollout
buffer, RLlib's ``learner_update_timer`` of ``algo.train()`` iterations; reported as batch env
steps per second of update.

    MUJOCO_GL=egl .venv-ray/bin/python -m benchmarks.bench_rllib --rounds 3
"""

from __future__ import annotations

import argparse
import os
import statistics
import sys
import time
from typing import Any

os.environ.setdefault("MUJOCO_GL", "egl")

from run_tools.runtime import set_torch_threads

ENV_ID = "grasp_env/GraspPyramid-v0"
BATCH = 2048


def _sb3(env_id: str, workers: int) -> tuple[Any, Any]:
    from stable_baselines3 import PPO
    from stable_baselines3.common.vec_env import VecNormalize

    from run_tools.envs import make_vec_env
    from train.hyperparams import load_hyperparams, resolve_hyperparams

    hp = resolve_hyperparams(load_hyperparams("agents/hyperparams/ppo.yml", env_id))
    venv = make_vec_env(env_id, workers, {}, "subproc")
    venv = VecNormalize(venv, **hp.normalize)
    kwargs = {**hp.ppo_kwargs, "n_steps": BATCH // workers}
    return PPO(env=venv, device="cpu", verbose=0, seed=0, **kwargs), venv


def sb3_sampling(model: Any, venv: Any, steps: int) -> float:
    """Env steps/s of policy.predict + venv.step over ``steps`` steps (all workers)."""
    obs = venv.reset()
    n = venv.num_envs
    t0 = time.perf_counter()
    for _ in range(steps // n):
        actions, _ = model.policy.predict(obs, deterministic=False)
        obs, _, _, _ = venv.step(actions)
    return (steps // n) * n / (time.perf_counter() - t0)


def sb3_learner(model: Any) -> float:
    """Batch env steps per second of one SB3 PPO update (a freshly collected rollout).

    ``learn`` for one rollout of BATCH steps (collect, then one ``train``), with ``train``
    timed by a wrapper on the instance (SB3's public API only; removed afterwards)."""
    seconds = []
    train = model.train

    def timed_train() -> None:
        t0 = time.perf_counter()
        train()
        seconds.append(time.perf_counter() - t0)

    model.train = timed_train
    try:
        model.learn(total_timesteps=BATCH, reset_num_timesteps=True)
    finally:
        del model.train
    return BATCH / seconds[0]


def _rllib(env_id: str, runners: int, batch: int) -> Any:
    from train.rllib.backend import build_ppo_config, init_module
    from train.rllib.config import RllibTrainConfig
    from train.rllib.hyperparams import load_rllib_hyperparams, resolve_rllib_hyperparams

    raw = load_rllib_hyperparams("agents/hyperparams/ppo.yml", env_id,
                                 {"train_batch_size": batch})
    hp = resolve_rllib_hyperparams(raw)
    config = build_ppo_config(RllibTrainConfig(env=env_id), hp, {}, 0, runners, 1, 10**7,
                              None)
    algo = config.build_algo()
    init_module(algo, hp.log_std_init, hp.ortho_init)
    return algo


def rllib_sampling(algo: Any, steps: int) -> float:
    """Env steps/s of sample() on every remote runner at once, episodes sent back."""
    group = algo.env_runner_group
    per_runner = steps // group.num_remote_env_runners()
    t0 = time.perf_counter()
    episodes = group.foreach_env_runner(
        lambda er: er.sample(num_timesteps=per_runner, random_actions=False),
        local_env_runner=False)
    elapsed = time.perf_counter() - t0
    total = sum(len(e) for eps in episodes for e in eps)
    return total / elapsed


def rllib_learner(algo: Any, iterations: int = 2) -> float:
    """Batch env steps per second of RLlib's PPO update (learner_update_timer)."""
    rates = []
    for _ in range(iterations):
        result = algo.train()
        rates.append(result["env_runners"]["num_env_steps_sampled"]
                     / result["timers"]["learner_update_timer"])
    return statistics.median(rates)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--env", default=ENV_ID)
    parser.add_argument("--steps", type=int, default=2000, help="env steps per measurement")
    parser.add_argument("--rounds", type=int, default=3)
    parser.add_argument("--workers", type=int, nargs="+", default=[1, 2])
    args = parser.parse_args(argv)
    set_torch_threads(1)
    import ray

    # Every setup stays alive for the interleaved rounds but only one samples at a time, so
    # Ray gets one logical CPU per runner of all setups (not the machine's count: a runner
    # that Ray cannot place would wait forever).
    from train.rllib.cluster import LOCAL_WORKER_NICENESS

    os.environ.setdefault("RAY_worker_niceness", LOCAL_WORKER_NICENESS)  # as the CLI does
    ray.init(address="local", num_cpus=sum(args.workers), include_dashboard=False,
             logging_level="ERROR")
    rows: dict[str, list[float]] = {}
    learner: dict[str, list[float]] = {"sb3": [], "rllib": []}
    try:
        setups = {}
        for k in args.workers:
            setups[("sb3", k)] = _sb3(args.env, k)
            setups[("rllib", k)] = _rllib(args.env, k, BATCH)
        for (kind, _k), setup in setups.items():  # warm-up, untimed
            if kind == "sb3":
                sb3_sampling(*setup, args.steps)
            else:
                rllib_sampling(setup, args.steps)
        for r in range(args.rounds):
            for (kind, k), setup in setups.items():
                rate = sb3_sampling(*setup, args.steps) if kind == "sb3" \
                    else rllib_sampling(setup, args.steps)
                rows.setdefault(f"{kind} {k}", []).append(rate)
                print(f"round {r}: {kind} workers {k}: {rate:.0f} env steps/s", flush=True)
        k = max(args.workers)
        for _ in range(args.rounds):
            learner["sb3"].append(sb3_learner(setups[("sb3", k)][0]))
        learner["rllib"].append(rllib_learner(setups[("rllib", k)], args.rounds))
        for (kind, _k), setup in setups.items():
            if kind == "sb3":
                setup[1].close()
            else:
                setup.stop()
    finally:
        ray.shutdown()
    cpus = os.cpu_count()
    print(f"\n{args.env}, {args.steps} env steps per measurement, medians of {args.rounds} "
          f"rounds, {cpus} CPUs")
    print(f"{'backend':<8} {'workers':>7} {'env steps/s':>12} {'per worker':>11} "
          f"{'rllib / sb3 per worker':>23}")
    for k in args.workers:
        sb3, rl = (statistics.median(rows[f"{b} {k}"]) for b in ("sb3", "rllib"))
        print(f"{'sb3':<8} {k:>7} {sb3:>12.0f} {sb3 / k:>11.0f}")
        print(f"{'rllib':<8} {k:>7} {rl:>12.0f} {rl / k:>11.0f} {sb3 / rl:>22.2f}x slower")
    print(f"learner, one PPO update of a {BATCH}-step batch (10 epochs, minibatch 256): "
          f"sb3 {statistics.median(learner['sb3']):.0f}, rllib "
          f"{statistics.median(learner['rllib']):.0f} batch env steps/s")
    return 0


if __name__ == "__main__":
    sys.exit(main())
