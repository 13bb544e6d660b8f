"""Training throughput per env id, beside Gymnasium-Robotics' HandManipulateBlock-v1.

Rows, for every registered grasp env id and, when ``gymnasium_robotics`` is importable, for
``HandManipulateBlock-v1`` (the Shadow hand rotating a block, 20 substeps of 2 ms):

* ``env steps/s``: uniform random actions, one process, resets included (wall clock over
  ``--env-steps`` steps of ``gym.make(id)``);
* ``step/physics``: the mean ``env.step`` time over the mean time of the same physics,
  ``mj_step(nstep=substeps)`` of the same state and ctrl on a copy (the method of
  ``benchmarks/bench_env.py``, here under random actions, one pass);
* ``PPO fps``: Stable-Baselines3 PPO, one fixed config for every id - 4 SubprocVecEnv
  workers, n_steps 512 (2048-step rollouts), batch 256, 10 epochs, MlpPolicy [256, 256],
  no normalisation - timesteps over the wall time of ``learn(--ppo-steps)`` (worker start
  and a first reset + step in every worker excluded, rollouts and updates included; the
  count is PPO's ``num_timesteps``, whole rollouts); one torch thread (``--torch-threads``),
  the default of ``python -m train``: spare intra-op threads spin against the workers.

Rows are interleaved (A B A B ...) for ``--rounds`` rounds, so machine load hits every id
alike; the table gives medians and the ratio to HandManipulateBlock-v1 of the same run.

Gymnasium-Robotics is imported if it is importable, e.g. after ``pip install --no-deps --target
/tmp/gr gymnasium-robotics==1.4.2 pettingzoo`` with ``PYTHONPATH=/tmp/gr`` (its package imports
pettingzoo; the workers inherit the variable). On mujoco >= 3.12 its ``mujoco_utils`` compares
the numpy ``model.jnt_type[i]`` with ``mujoco.mjtJoint`` enums, which no longer compare equal;
``benchmarks/robotics_joint_fix.py`` (``load_gymnasium_robotics``) fixes that in this
benchmark's process and its workers only. Nothing in ``grasp_env`` is patched.

    MUJOCO_GL=egl .venv/bin/python -m benchmarks.bench_training --rounds 3
    MUJOCO_GL=egl .venv/bin/python -m benchmarks.bench_training --version v1   # the -v1 ids
"""

from __future__ import annotations

import argparse
import os
import sys
import time

import gymnasium as gym
import mujoco
import numpy as np

os.environ.setdefault("MUJOCO_GL", "egl")

from benchmarks.bench_setup import registered_env_ids
from benchmarks.robotics_joint_fix import load_gymnasium_robotics
from run_tools.runtime import set_torch_threads

GR_ID = "HandManipulateBlock-v1"
PPO_CONFIG = {"n_steps": 512, "batch_size": 256, "n_epochs": 10,
              "policy_kwargs": {"net_arch": [256, 256]}}
N_WORKERS = 4


def make_env(env_id: str) -> gym.Env:
    """``gym.make(env_id)`` in this process or a SubprocVecEnv worker (GR loaded on demand)."""
    import grasp_env  # noqa: F401  (registers our ids in a fresh worker process)

    if env_id == GR_ID and env_id not in gym.registry and not load_gymnasium_robotics():
        raise RuntimeError(f"{GR_ID} needs gymnasium_robotics (not importable)")
    return gym.make(env_id)


def substeps(env: gym.Env) -> int:
    """MuJoCo steps per env step: our ``frame_skip``, Gymnasium-Robotics' ``n_substeps``."""
    base = env.unwrapped
    n = getattr(base, "frame_skip", None) or getattr(base, "n_substeps", None)
    if not isinstance(n, int) or n < 1:
        raise ValueError(f"{type(base).__name__}: no frame_skip / n_substeps")
    return n


def raw_steps_per_s(env_id: str, steps: int, seed: int) -> float:
    """Random actions, resets included, wall clock."""
    env = make_env(env_id)
    env.action_space.seed(seed)
    env.reset(seed=seed)
    t0 = time.perf_counter()
    for _ in range(steps):
        _, _, term, trunc, _ = env.step(env.action_space.sample())
        if term or trunc:
            env.reset()
    dt = time.perf_counter() - t0
    env.close()
    return steps / dt


def step_over_physics(env_id: str, steps: int, seed: int) -> float:
    """Mean env.step time / mean time of the same mj_step on a copy (random actions)."""
    env = make_env(env_id)
    base = env.unwrapped
    m, d, n = base.model, base.data, substeps(env)
    shadow = mujoco.MjData(m)
    spec = mujoco.mjtState.mjSTATE_INTEGRATION
    state = np.empty(mujoco.mj_stateSize(m, spec))
    env.action_space.seed(seed)
    env.reset(seed=seed)
    t_env = t_phys = 0.0
    for _ in range(steps):
        action = env.action_space.sample()
        mujoco.mj_getState(m, d, state, spec)
        t0 = time.perf_counter()
        _, _, term, trunc, _ = env.step(action)
        t1 = time.perf_counter()
        mujoco.mj_setState(m, shadow, state, spec)
        shadow.ctrl[:] = d.ctrl
        shadow.mocap_pos[:] = d.mocap_pos
        shadow.mocap_quat[:] = d.mocap_quat
        t2 = time.perf_counter()
        mujoco.mj_step(m, shadow, nstep=n)
        t3 = time.perf_counter()
        t_env += t1 - t0
        t_phys += t3 - t2
        if term or trunc:
            env.reset()
    env.close()
    return t_env / t_phys


def ppo_fps(env_id: str, timesteps: int, seed: int) -> float:
    """SB3 PPO (PPO_CONFIG, N_WORKERS SubprocVecEnv workers): timesteps / learn() seconds."""
    from stable_baselines3 import PPO
    from stable_baselines3.common.vec_env import SubprocVecEnv

    vec = SubprocVecEnv([lambda: make_env(env_id) for _ in range(N_WORKERS)])
    vec.seed(seed)
    policy = "MultiInputPolicy" if isinstance(vec.observation_space, gym.spaces.Dict) \
        else "MlpPolicy"
    model = PPO(policy, vec, seed=seed, verbose=0, **PPO_CONFIG)
    vec.reset()  # warm the workers, not timed: squeeze so that contacts (and with them
    for _ in range(10):  # every mechanics kernel) occur in each worker before learn()
        vec.step(np.stack([vec.action_space.high] * N_WORKERS))
    t0 = time.perf_counter()
    model.learn(total_timesteps=timesteps)
    dt = time.perf_counter() - t0
    vec.close()
    return model.num_timesteps / dt


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--rounds", type=int, default=3, help="interleaved rounds (A B A B)")
    parser.add_argument("--env-steps", type=int, default=1000, help="per raw/ratio row")
    parser.add_argument("--ppo-steps", type=int, default=4096, help="per PPO row")
    parser.add_argument("--no-ppo", action="store_true")
    parser.add_argument("--torch-threads", type=int, default=1)
    parser.add_argument("--version", nargs="+", default=None,
                        help="only the grasp_env ids of these versions (e.g. v1; default all)")
    args = parser.parse_args(argv)
    set_torch_threads(args.torch_threads)
    for name in ("rounds", "env_steps", "ppo_steps"):
        if getattr(args, name) < 1:
            parser.error(f"--{name.replace('_', '-')} must be >= 1, got {getattr(args, name)}")
    ids = [i for i in registered_env_ids()  # every grasp_env/ id, or those of --version
           if args.version is None or i.rsplit("-", 1)[-1] in args.version]
    have_gr = load_gymnasium_robotics()
    if have_gr:
        ids.append(GR_ID)
    else:
        print(f"gymnasium_robotics not importable (see PYTHONPATH): no {GR_ID} row")
    for env_id in ids:  # warm-up (numba, model compile), not timed
        raw_steps_per_s(env_id, 50, 0)
    res: dict[str, dict[str, list[float]]] = {i: {"raw": [], "ratio": [], "ppo": []}
                                              for i in ids}
    for r in range(args.rounds):
        for env_id in ids:
            res[env_id]["raw"].append(raw_steps_per_s(env_id, args.env_steps, r))
            res[env_id]["ratio"].append(
                step_over_physics(env_id, args.env_steps, r))
        if not args.no_ppo:
            for env_id in ids:
                res[env_id]["ppo"].append(ppo_fps(env_id, args.ppo_steps, r))
        print(f"round {r + 1}/{args.rounds}: " + "; ".join(
            f"{i.split('/')[-1]} {res[i]['raw'][-1]:.0f} steps/s, {res[i]['ratio'][-1]:.2f}x"
            + (f", PPO {res[i]['ppo'][-1]:.0f} fps" if res[i]["ppo"] else "") for i in ids),
            flush=True)
    med = {i: {k: float(np.median(v)) if v else float("nan") for k, v in res[i].items()}
           for i in ids}
    ref = med.get(GR_ID)
    print(f"\nmedians over {args.rounds} interleaved rounds ({args.env_steps} env steps, "
          f"{args.ppo_steps} PPO timesteps per row, {args.torch_threads} torch thread(s); "
          f"ratios to {GR_ID} of this run)")
    print("| env | env steps/s | vs GR | env.step / physics | PPO fps | vs GR |")
    print("|---|---|---|---|---|---|")
    for i in ids:
        m = med[i]
        vs = f"{m['raw'] / ref['raw']:.2f}x" if ref else "-"
        vs_ppo = f"{m['ppo'] / ref['ppo']:.2f}x" if ref and not args.no_ppo else "-"
        ppo = "-" if args.no_ppo else f"{m['ppo']:.0f}"
        print(f"| {i.split('/')[-1]} | {m['raw']:.0f} | {vs} | {m['ratio']:.2f} | {ppo} | "
              f"{vs_ppo} |")
    return 0


if __name__ == "__main__":
    sys.exit(main())
