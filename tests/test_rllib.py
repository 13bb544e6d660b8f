"""The Ray RLlib backend: ``python -m train --backend rllib`` and its exported policies.

Tests marked ``rllib`` need ``ray[rllib]`` (the ``distributed`` extra, which pins gymnasium
1.2.2) and run in the second venv of ``make test`` (.venv-ray); the unmarked ones (YAML
section, address parsing, seeding wrapper, policy files, eval's loader) need no Ray and run
in both venvs, so they are checked under both gymnasium versions.
"""

from __future__ import annotations

import csv
import json
import os
import signal
import socket
import subprocess
import sys
import time
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest

from run_tools.errors import CheckpointError, UsageError

REPO = Path(__file__).resolve().parents[1]
ENV_ID = "grasp_env/GraspPyramid-v0"
HYPERPARAMS = REPO / "agents" / "hyperparams" / "ppo.yml"
#: A few hundred steps: batches of 200 env steps, one epoch of two minibatches.
TINY = ["--hp", "train_batch_size=200", "--hp", "minibatch_size=100", "--hp", "num_epochs=1"]


def _env() -> dict[str, str]:
    return dict(os.environ, PYTHONPATH=str(REPO), MUJOCO_GL="egl")


def _train(*args: str, timeout: float = 300) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "train", "--backend", "rllib", *args],
                          cwd=REPO, env=_env(), capture_output=True, text=True,
                          timeout=timeout)


def _ray_running_here() -> bool:
    """Whether a Ray GCS (of any session) runs on this node."""
    for proc in Path("/proc").glob("[0-9]*"):
        try:
            if b"gcs_server" in (proc / "cmdline").read_bytes().split(b"\0")[0]:
                return True
        except OSError:
            continue
    return False


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]  # closed again: nothing listens there


# --------------------------------------------------------------------------- no Ray needed
def test_shipped_rllib_section_resolves_and_bad_values_are_named() -> None:
    from train.rllib.hyperparams import load_rllib_hyperparams, resolve_rllib_hyperparams

    cyl = resolve_rllib_hyperparams(load_rllib_hyperparams(HYPERPARAMS,
                                                           "grasp_env/GraspCylinder-v0"))
    pyr = resolve_rllib_hyperparams(load_rllib_hyperparams(HYPERPARAMS, ENV_ID))
    assert pyr.log_std_init == -2.5 and cyl.log_std_init == -1.0  # the pyramid's override
    assert pyr.training["train_batch_size_per_learner"] == 2048
    assert pyr.training["lambda_"] == 0.95 and pyr.fcnet_hiddens == [256, 256]
    assert pyr.lr_schedule(1000) == [[0, 3e-4], [1000, 0.0]]
    raw = load_rllib_hyperparams(HYPERPARAMS, ENV_ID)
    for bad, words in [({"lr": -1}, ["lr", "-1"]), ({"gamma": 1.5}, ["gamma", "1.5"]),
                       ({"lamda": 0.9}, ["lamda"]), ({"fcnet_hiddens": [0]}, ["[0]"]),
                       ({"num_env_runners": -1}, ["num_env_runners", "-1"]),
                       ({"minibatch_size": 4096}, ["minibatch_size", "4096"]),
                       ({"fcnet_activation": "swish"}, ["swish"]),
                       ({"use_kl_loss": 1}, ["use_kl_loss"])]:
        with pytest.raises(UsageError) as err:
            resolve_rllib_hyperparams({**raw, **bad})
        assert all(w in str(err.value) for w in words), (bad, str(err.value))
    with pytest.raises(UsageError, match="no rllib.'Pendulum-v1' entry"):
        load_rllib_hyperparams(HYPERPARAMS, "Pendulum-v1")


def test_every_registered_id_trains_on_both_backends_with_the_shipped_file() -> None:
    """agents/hyperparams/ppo.yml has an SB3 entry and an rllib entry for every id that
    grasp_env registers, and both pass their backend's checks."""
    import grasp_env  # noqa: F401  (registers the ids)
    from train.hyperparams import load_hyperparams, resolve_hyperparams
    from train.rllib.hyperparams import load_rllib_hyperparams, resolve_rllib_hyperparams

    ids = sorted(i for i in gym.registry if i.startswith("grasp_env/"))
    assert {"grasp_env/LiftCylinder-v0", "grasp_env/LiftPyramid-v0"} < set(ids)
    for env_id in ids:
        sb3 = resolve_hyperparams(load_hyperparams(HYPERPARAMS, env_id))
        rllib = resolve_rllib_hyperparams(load_rllib_hyperparams(HYPERPARAMS, env_id))
        assert rllib.n_timesteps == sb3.n_timesteps, env_id
        assert rllib.log_std_init == sb3.ppo_kwargs["policy_kwargs"]["log_std_init"], env_id
        assert rllib.lr_schedule(1) == [[0, sb3.ppo_kwargs["learning_rate"].initial], [1, 0.0]]


def test_address_is_parsed_and_an_unreachable_head_fails_fast() -> None:
    from train.rllib.cluster import check_placeable, parse_address, probe

    assert parse_address("auto") is None
    assert parse_address("10.0.0.5:6380") == ("10.0.0.5", 6380)
    assert parse_address("ray://head:10001") == ("head", 10001)
    assert parse_address("head") == ("head", 6379)
    for bad in ("head:port", "ray://:1", "h:70000"):
        with pytest.raises(UsageError, match="is not auto"):
            parse_address(bad)
    port = _free_port()
    t0 = time.monotonic()
    with pytest.raises(UsageError, match=f"--address 127.0.0.1:{port}: cannot reach"):
        probe(f"127.0.0.1:{port}")
    assert time.monotonic() - t0 < 10
    check_placeable(2, 2.0)
    with pytest.raises(UsageError, match="--num-env-runners 3 needs 3 CPUs .* has 2"):
        check_placeable(3, 2.0)
    with pytest.raises(UsageError, match="--num-env-runners 2 needs 2 CPUs but only 1 of"):
        check_placeable(2, 4.0, free=1.0)  # a shared cluster, busy with other jobs


def test_backend_flag() -> None:
    from train.cli import split_backend

    assert split_backend(["--env", "x"]) == ("sb3", ["--env", "x"])
    assert split_backend(["--backend", "rllib", "--env", "x"]) == ("rllib", ["--env", "x"])
    assert split_backend(["--backend=sb3"]) == ("sb3", [])
    with pytest.raises(UsageError, match="one of sb3, rllib, got 'tf'"):
        split_backend(["--backend", "tf"])
    with pytest.raises(UsageError, match="must be the first argument"):
        split_backend(["--env", "x", "--backend", "rllib"])


class _SeedProbe(gym.Env):
    observation_space = gym.spaces.Box(-1, 1, (1,))
    action_space = gym.spaces.Box(-1, 1, (1,))

    def reset(self, *, seed=None, options=None):
        self.seen = seed
        return np.zeros(1, np.float32), {}


def test_rank_seed_gives_every_env_of_every_runner_its_own_seed_block() -> None:
    """RLlib seeds vector env i of runner w with base + w + i (runner 1's env 1 and runner
    2's env 0 would share a seed); the wrapper resets it with base + rank instead."""
    from train.rllib.envs import RankSeed

    base, k = 300, 3
    seen = {}
    for worker in (1, 2, 3):
        for i in range(k):
            env = RankSeed(_SeedProbe(), base, worker, k)
            env.reset(seed=base + worker + i)
            seen[(worker, i)] = env.unwrapped.seen
            env.reset()  # later resets continue the env's own stream
            assert env.unwrapped.seen is None
    assert sorted(seen.values()) == [base + r for r in range(9)]
    assert seen[(2, 0)] == base + 3
    local = RankSeed(_SeedProbe(), base, 0, 2)  # the driver's runner (num_env_runners=0)
    local.reset(seed=base + 1)
    assert local.unwrapped.seen == base + 1
    with pytest.raises(RuntimeError, match="seeding scheme changed"):
        RankSeed(_SeedProbe(), base, 1, k).reset(seed=base + 1 + k)


def _payload(n_obs: int = 5, n_act: int = 3, normalize: bool = True) -> dict:
    import torch

    from run_tools.exported_policy import FORMAT

    g = torch.Generator().manual_seed(0)
    layers = [{"weight": torch.randn(8, n_obs, generator=g), "bias": torch.randn(8, generator=g)},
              {"weight": torch.randn(n_act, 8, generator=g),
               "bias": torch.randn(n_act, generator=g)}]
    return {"format": FORMAT, "layers": layers, "activation": "tanh",
            "log_std": torch.full((n_act,), -1.0),
            "obs_mean": torch.arange(n_obs, dtype=torch.float64) if normalize else None,
            "obs_std": torch.full((n_obs,), 2.0, dtype=torch.float32) if normalize else None,
            "obs_eps": 1e-8 if normalize else None, "obs_clip": 10.0 if normalize else None,
            "action_low": torch.full((n_act,), -1.0), "action_high": torch.full((n_act,), 1.0),
            "meta": {"env_id": "x", "timesteps": 7}}


def test_policy_file_round_trip_and_refusals(tmp_path: Path) -> None:
    import torch

    from run_tools.exported_policy import load_exported_policy, load_policy_file, save_policy

    path = save_policy(tmp_path / "p_policy.pt", _payload())
    policy = load_exported_policy(path)
    obs = np.array([0.5, 40.0, -3.0, 2.0, 1.0], np.float32)
    x = ((obs - np.arange(5.0)) / (np.float32(2.0) + 1e-8))
    x = np.clip(x, -10, 10).astype(np.float32)
    net = torch.nn.Sequential(torch.nn.Linear(5, 8), torch.nn.Tanh(), torch.nn.Linear(8, 3))
    p = _payload()
    with torch.no_grad():
        for lin, layer in zip((net[0], net[2]), p["layers"], strict=True):
            lin.weight.copy_(layer["weight"])
            lin.bias.copy_(layer["bias"])
        mean = net(torch.as_tensor(x)[None]).numpy()[0]
    assert np.array_equal(policy.predict(obs), np.clip(mean, -1, 1))
    assert policy.normalize_obs(obs)[1] == 10.0  # clipped
    a, b = policy.predict(obs, deterministic=False), policy.predict(obs, deterministic=False)
    assert not np.array_equal(a, b) and np.all(np.abs(a) <= 1)
    plain = load_exported_policy(save_policy(tmp_path / "n_policy.pt",
                                             _payload(normalize=False)))
    assert np.array_equal(plain.normalize_obs(obs), obs)

    env = gym.make("Pendulum-v1")  # obs (3,), action (1,) in [-2, 2]
    with pytest.raises(CheckpointError, match=r"expects observation \(5,\)"):
        load_exported_policy(path, env)
    (tmp_path / "junk.pt").write_bytes(b"not a torch file")
    with pytest.raises(CheckpointError, match="cannot load policy file .*junk.pt"):
        load_policy_file(tmp_path / "junk.pt")
    torch.save({"format": "other/9"}, tmp_path / "other.pt")
    with pytest.raises(CheckpointError, match="not an exported policy .*'other/9'"):
        load_policy_file(tmp_path / "other.pt")
    bad = _payload()
    bad["log_std"] = torch.zeros(4)
    torch.save(bad, tmp_path / "shape.pt")
    with pytest.raises(CheckpointError, match=r"log_std has shape \(4,\)"):
        load_policy_file(tmp_path / "shape.pt")
    with pytest.raises(ValueError, match="lacks"):
        save_policy(tmp_path / "x.pt", {"format": "grasp_env.exported_policy/1"})


def test_eval_runs_an_rllib_run_folder_without_ray(tmp_path: Path) -> None:
    """python -m eval on a run folder with backend: rllib picks final/latest policies, refuses
    best, records the training info - in a process without Ray (this venv may have none)."""
    import torch
    import yaml

    from eval.cli import evaluate
    from eval.config import EvalConfig
    from eval.exported_agent import rllib_policy_file
    from run_tools.exported_policy import save_policy

    run = tmp_path / "run"
    payload = _payload(n_obs=3, n_act=1)  # Pendulum-v1: obs (3,), action (1,) in [-2, 2]
    payload["action_low"], payload["action_high"] = torch.tensor([-2.0]), torch.tensor([2.0])
    payload["meta"] = {"env_id": "Pendulum-v1", "timesteps": 1234}
    save_policy(run / "final_policy.pt", payload)
    save_policy(run / "checkpoints/policy_1000_steps.pt", {**payload, "meta": {
        "env_id": "Pendulum-v1", "timesteps": 1000}})
    (run / "config.yaml").write_text(yaml.safe_dump({
        "backend": "rllib", "train_config": {"env": "Pendulum-v1"},
        "resolved": {"env_id": "Pendulum-v1", "env_kwargs": {}}}))
    (run / "state.json").write_text(json.dumps({
        "num_timesteps": 1234, "wall_clock_s": 5.0, "policy": "checkpoints/policy_1000_steps.pt",
        "sessions": [{"command": "python -m train --backend rllib ..."}]}))
    assert rllib_policy_file(run) == run / "final_policy.pt"
    assert rllib_policy_file(run, "latest") == run / "checkpoints/policy_1000_steps.pt"
    with pytest.raises(CheckpointError, match="keeps no best model"):
        rllib_policy_file(run, "best")
    assert rllib_policy_file(tmp_path / "missing") is None  # not an RLlib run: SB3 path
    results = evaluate(EvalConfig(env="Pendulum-v1", out=str(tmp_path / "ev"),
                                  checkpoint=str(run), episodes=2))
    assert results["summary"]["episodes"] == 2
    training = results["training"]
    assert training["model_timesteps"] == 1234 and training["run_timesteps"] == 1234
    assert training["model_file"] == str(run / "final_policy.pt")
    assert training["commands"] == ["python -m train --backend rllib ..."]
    latest = evaluate(EvalConfig(env="Pendulum-v1", out=str(tmp_path / "ev2"),
                                 checkpoint=str(run), episodes=1, model="latest"))
    assert latest["training"]["model_timesteps"] == 1000
    with pytest.raises(UsageError, match="differing: g"):  # the run's env is checked
        evaluate(EvalConfig(env="Pendulum-v1", out=str(tmp_path / "ev3"),
                            checkpoint=str(run), episodes=1, env_kwargs=["g=9.0"]))
    with pytest.raises(CheckpointError, match=r"expects observation \(3,\)"):
        evaluate(EvalConfig(env="MountainCarContinuous-v0", out=str(tmp_path / "ev4"),
                            checkpoint=str(run / "final_policy.pt"), episodes=1,
                            allow_env_mismatch=True))


def test_without_ray_the_backend_names_the_extra() -> None:
    import importlib.util

    if importlib.util.find_spec("ray") is not None:
        pytest.skip("ray is installed in this venv (the .venv-ray run)")
    proc = _train("--env", ENV_ID, "--timesteps", "100", timeout=60)
    assert proc.returncode == 2 and "Traceback" not in proc.stderr, proc.stderr
    assert "needs the distributed extra" in proc.stderr.strip().splitlines()[-1]


def test_help_documents_every_rllib_flag() -> None:
    import dataclasses

    from train.rllib.config import RllibTrainConfig

    proc = _train("--help", timeout=60)
    assert proc.returncode == 0, proc.stderr
    for f in dataclasses.fields(RllibTrainConfig):
        assert "--" + f.name.replace("_", "-") in proc.stdout, f.name


# --------------------------------------------------------------------------- with Ray
@pytest.mark.rllib
def test_filter_and_action_mapping_match_rllib() -> None:
    """ExportedPolicy's observation filter and action bounds are RLlib's, bit for bit."""
    pytest.importorskip("ray.rllib")
    from ray.rllib.utils.filter import SMALL_NUMBER, MeanStdFilter
    from ray.rllib.utils.spaces.space_utils import unsquash_action

    from run_tools.exported_policy import ExportedPolicy

    rng = np.random.default_rng(1)
    flt = MeanStdFilter((5,), clip=10.0)
    for _ in range(50):
        flt(rng.normal(3.0, 4.0, 5).astype(np.float32))
    payload = _payload()
    import torch

    payload["obs_mean"] = torch.from_numpy(np.array(flt.running_stats.mean))
    payload["obs_std"] = torch.from_numpy(np.array(flt.running_stats.std))
    payload["obs_eps"] = SMALL_NUMBER
    space = gym.spaces.Box(np.array([-1, 0, -2], np.float32), np.array([1, 5, 2], np.float32))
    payload["action_low"] = torch.from_numpy(space.low)
    payload["action_high"] = torch.from_numpy(space.high)
    policy = ExportedPolicy(payload)
    for _ in range(20):
        obs = rng.normal(3.0, 30.0, 5).astype(np.float32)
        ours = policy.normalize_obs(obs)
        assert np.array_equal(ours, flt(obs, update=False)) and ours.dtype == np.float32
        mean = policy.action_mean(obs[None])[0]
        assert np.array_equal(policy.predict(obs), unsquash_action(mean, space))


@pytest.mark.rllib
def test_runner_envs_get_rank_seeds_and_metrics_are_per_iteration(tmp_path: Path) -> None:
    """In RLlib itself: 2 runners x 2 envs are seeded base + 0..3, the logged info sums
    cover exactly the steps sampled in their iteration (not the run so far), and the local
    instance's runners run at nice 0 (Ray's default is 15)."""
    pytest.importorskip("ray.rllib")
    import ray

    from train.rllib.backend import build_ppo_config, init_module
    from train.rllib.cluster import start_ray
    from train.rllib.config import RllibTrainConfig
    from train.rllib.hyperparams import load_rllib_hyperparams, resolve_rllib_hyperparams
    from train.rllib.scalars import iteration_scalars

    raw = load_rllib_hyperparams(HYPERPARAMS, ENV_ID, {"train_batch_size": 80,
                                                       "minibatch_size": 40, "num_epochs": 1})
    hp = resolve_rllib_hyperparams(raw)
    cfg = RllibTrainConfig(env=ENV_ID)
    if (os.cpu_count() or 1) < 2:
        pytest.skip("two env runners need two CPUs on the local Ray instance")
    os.environ.pop("RAY_worker_niceness", None)
    start_ray(None)
    try:
        algo = build_ppo_config(cfg, hp, {}, 500, 2, 2, 1000, None).build_algo()
        nice = algo.env_runner_group.foreach_env_runner(lambda er: os.nice(0),
                                                        local_env_runner=False)
        assert nice == [os.nice(0)] * 2
        init_module(algo, -2.5, ortho_init=True)  # SB3's start, on every copy of the module
        weights = algo.env_runner_group.foreach_env_runner(
            lambda er: er.module.pi.net.mlp[0].weight.detach().numpy(), local_env_runner=True)
        assert len(weights) == 3 and all(np.array_equal(w, weights[0]) for w in weights)
        assert np.allclose(np.linalg.norm(weights[0], axis=1), 0.01)  # orthogonal, gain 0.01
        assert float(algo.get_module().pi.log_std.detach().max()) == -2.5
        for _ in range(2):
            result = algo.train()
            sampled = result["env_runners"]["num_env_steps_sampled"]
            counts = result["env_runners"]["info_counts"]
            assert counts["reward/hold"] == sampled and counts["metrics/epsilon"] == sampled
            scalars = iteration_scalars(result, algo, 1.0)
            assert "reward/hold" in scalars and "train/std" in scalars
            sums = result["env_runners"]["info_sums"]
            if sums["episodes"]:  # raw returns are the sums of the raw reward terms
                assert scalars["rollout/ep_len_mean"] * sums["episodes"] == sums["raw_length"]
                assert abs(scalars["rollout/ep_rew_mean"]) > 0
        ranks = algo.env_runner_group.foreach_env_runner(
            lambda er: [e.get_wrapper_attr("rank") for e in er.env.unwrapped.envs],
            local_env_runner=False)
        assert sorted(r for rs in ranks for r in rs) == [0, 1, 2, 3]
        # The exported filter is the one every runner normalises with (merged, broadcast).
        from train.rllib.export import policy_payload

        payload = policy_payload(algo, "tanh", {})
        remote = algo.env_runner_group.foreach_env_runner(
            lambda er: [np.array(next(iter(c._filters.values())).running_stats.mean)
                        for c in er._env_to_module.connectors if hasattr(c, "_filters")],
            local_env_runner=False)
        for (mean,) in remote:
            assert np.array_equal(mean, payload["obs_mean"].numpy())
        # normalize_reward: each env scales its rewards by its own return statistics
        scaled = algo.env_runner_group.foreach_env_runner(
            lambda er: [e.get_wrapper_attr("return_rms").count > 1
                        for e in er.env.unwrapped.envs], local_env_runner=False)
        assert all(all(s) for s in scaled)
        algo.stop()
    finally:
        ray.shutdown()


@pytest.mark.rllib
def test_bad_input_fails_before_training_naming_the_value(tmp_path: Path) -> None:
    pytest.importorskip("ray.rllib")
    run = tmp_path / "run"
    port = _free_port()
    cases = [
        (["--env", "grasp_env/GraspPyramid-v9"], "unknown env id 'grasp_env/GraspPyramid-v9'"),
        (["--env", ENV_ID, "--num-env-runners", str((os.cpu_count() or 1) + 1)],
         f"--num-env-runners {(os.cpu_count() or 1) + 1} needs"),
        (["--env", ENV_ID, "--address", f"127.0.0.1:{port}"],
         f"--address 127.0.0.1:{port}: cannot reach a Ray head node"),
        (["--env", ENV_ID, "--hp", "gamma=2"], "rllib hyperparameter gamma"),
    ]
    if not _ray_running_here():  # otherwise "auto" joins it (Ray scans the processes)
        cases.append((["--env", ENV_ID, "--address", "auto"], "--address auto: cannot join"))
    for args, message in cases:
        t0 = time.monotonic()
        proc = _train(*args, "--run-dir", str(run), timeout=60)
        assert proc.returncode == 2, (args, proc.stderr[-2000:])
        last = proc.stderr.strip().splitlines()[-1]
        assert last.startswith("error: ") and message in last, (args, last)
        assert time.monotonic() - t0 < 30, args
        assert not run.exists(), args  # nothing was trained or written


@pytest.mark.rllib
def test_tiny_run_checkpoints_resumes_exports_and_evaluates(tmp_path: Path) -> None:
    """A few hundred steps with one runner, checkpoint, resume with two runners, then
    python -m eval on the run folder in a process where ``import ray`` fails."""
    pytest.importorskip("ray.rllib")
    run = tmp_path / "run"
    proc = _train("--env", ENV_ID, "--timesteps", "400", "--num-env-runners", "1",
                  "--envs-per-runner", "2", "--checkpoint-freq", "200", "--seed", "3",
                  "--run-dir", str(run), *TINY)
    assert proc.returncode == 0, proc.stderr[-3000:]
    for name in ("config.yaml", "command.txt", "versions.json", "seed.txt", "state.json",
                 "final_policy.pt", "logs/session_000/progress.csv"):
        assert (run / name).exists(), name
    assert list((run / "logs/session_000").glob("events.out.tfevents.*"))
    assert (run / "seed.txt").read_text() == "3\n"
    assert json.loads((run / "versions.json").read_text())["ray"].startswith("2.")
    state = json.loads((run / "state.json").read_text())
    first = state["num_timesteps"]  # RLlib rounds batches up to whole env steps per env
    assert 400 <= first < 420 and state["finished"]
    ckpts = sorted(int(p.name.split("_")[1]) for p in (run / "checkpoints").glob("algo_*"))
    assert len(ckpts) == 2 and 200 <= ckpts[0] < 400 and ckpts[1] == first  # freq 200, end
    for n in ckpts:
        assert (run / f"checkpoints/algo_{n}_steps/rllib_checkpoint.json").is_file()
        assert (run / f"checkpoints/policy_{n}_steps.pt").is_file()
    assert state["checkpoint"] == f"checkpoints/algo_{first}_steps"

    from run_tools.run_lock import RunFolderLock

    with RunFolderLock(run):  # another writer holds the folder: the resume is refused
        proc = _train("--resume", str(run), "--timesteps", "600")
    assert proc.returncode == 2 and f"is in use by another training: pid {os.getpid()}" \
        in proc.stderr, proc.stderr[-3000:]
    proc = _train("--resume", str(run), "--timesteps", "600", "--num-env-runners", "2",
                  "--envs-per-runner", "1")
    assert proc.returncode == 0, proc.stderr[-3000:]
    state = json.loads((run / "state.json").read_text())
    assert 600 <= state["num_timesteps"] < 620 and len(state["sessions"]) == 2
    assert state["sessions"][1]["start_timesteps"] == first
    assert state["sessions"][1]["num_env_runners"] == 2
    assert len((run / "command.txt").read_text().splitlines()) == 2
    rows = list(csv.DictReader(open(run / "logs/session_001/progress.csv")))
    assert [float(r["time/total_timesteps"]) for r in rows] == [state["num_timesteps"]]
    for key in ("rollout/success_rate", "reward/hold", "reward/drop", "metrics/epsilon",
                "train/policy_loss", "train/std"):
        assert rows[0][key] != "", key
    # The free log std was started at the pyramid's log_std_init -2.5 and trained little.
    assert abs(np.log(float(rows[0]["train/std"])) + 2.5) < 0.1
    proc = _train("--resume", str(run), "--timesteps", "600")
    assert proc.returncode == 2 and "not above the run's" in proc.stderr

    out = tmp_path / "eval"
    code = ("import sys; sys.modules['ray'] = None; from eval.cli import cli; "
            f"sys.exit(cli(['--env', {ENV_ID!r}, '--checkpoint', {str(run)!r}, "
            f"'--episodes', '3', '--out', {str(out)!r}]))")
    proc = subprocess.run([sys.executable, "-c", code], cwd=REPO, env=_env(),
                          capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, proc.stderr[-3000:]
    results = json.loads((out / "results.json").read_text())
    assert results["summary"]["episodes"] == 3
    assert results["training"]["model_timesteps"] == state["num_timesteps"]
    assert results["training"]["run_dir"] == str(run)
    assert results["training"]["model_file"] == str(run / "final_policy.pt")
    assert results["training_env"]["env"] == ENV_ID
    assert len(results["training"]["commands"]) == 2  # the refused resume left no trace


@pytest.mark.rllib
def test_ctrl_c_saves_a_checkpoint_and_shuts_ray_down(tmp_path: Path) -> None:
    pytest.importorskip("ray.rllib")
    run = tmp_path / "run"
    proc = subprocess.Popen(
        [sys.executable, "-m", "train", "--backend", "rllib", "--env", ENV_ID,
         "--timesteps", "1000000", "--num-env-runners", "1", "--envs-per-runner", "1",
         "--checkpoint-freq", "0", "--verbose", "0", "--run-dir", str(run), *TINY],
        cwd=REPO, env=_env(), stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
        start_new_session=True)  # its own process group, like a terminal's foreground job
    try:
        deadline = time.monotonic() + 180
        while time.monotonic() < deadline:  # two iterations done
            try:
                progress = json.loads((run / "state.json").read_text())["sessions"][-1]
                if progress["end_timesteps"] >= 400:  # no checkpoint: the session's record
                    break
            except (OSError, ValueError):
                pass
            assert proc.poll() is None, proc.communicate()
            time.sleep(0.2)
        else:
            pytest.fail("training did not reach 400 steps within 180 s")
        os.killpg(proc.pid, signal.SIGINT)
        out, err = proc.communicate(timeout=90)
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
            proc.wait()
    assert proc.returncode == 130, err[-3000:]
    assert "Traceback" not in err and "KeyboardInterrupt" not in err, err[-3000:]
    assert err.strip().splitlines()[-1].startswith("interrupted: SIGINT: checkpoint"), err
    state = json.loads((run / "state.json").read_text())
    steps = state["num_timesteps"]
    assert state["checkpoint"] == f"checkpoints/algo_{steps}_steps"
    assert (run / state["checkpoint"] / "rllib_checkpoint.json").is_file()
    assert (run / state["policy"]).is_file()
    assert state["sessions"][-1]["interrupted"]["signal"] == "SIGINT"
    try:  # no process of the run's group (Ray's included) is left
        os.killpg(proc.pid, 0)
        time.sleep(5)
        os.killpg(proc.pid, 0)
        pytest.fail("processes of the interrupted run are still alive")
    except ProcessLookupError:
        pass
