"""``python -m train.bc`` and ``python -m train --init-policy / --freeze-actor-steps``: a
tiny scripted dataset is cloned (the loss falls, the cloned policy is closer to the
demonstrations than an untrained one), the clone is a PPO checkpoint that starts a training
run, the actor stays fixed while frozen, and bad input is a one-line usage error."""

from __future__ import annotations

import json

import numpy as np
import pytest
import torch

minari = pytest.importorskip("minari")

from eval.collect import cli as collect_cli  # noqa: E402
from train.bc import cli as bc_cli  # noqa: E402
from train.bc import load_demonstrations  # noqa: E402

DATASET = "grasp_env/LiftCylinder-bctest-v0"
ENV = "grasp_env/LiftCylinder-v0"
#: A small network keeps the test fast; the same override goes to the training run.
SMALL = ["--hp", "policy_kwargs={net_arch: {pi: [32, 32], vf: [32, 32]}, log_std_init: -2.0}",
         "--hp", "learning_rate=0.001"]


@pytest.fixture(scope="module")
def dataset(tmp_path_factory):
    root = tmp_path_factory.mktemp("datasets")
    mp = pytest.MonkeyPatch()
    mp.setenv("MINARI_DATASETS_PATH", str(root))
    assert collect_cli(["--env", ENV, "--agent", "scripted_lift", "--episodes", "3",
                        "--seed", "1000", "--dataset-id", DATASET, "--author", "tests"]) == 0
    yield root
    mp.undo()


@pytest.fixture(scope="module")
def bc_run(dataset, tmp_path_factory):
    run = tmp_path_factory.mktemp("bc") / "run"
    assert bc_cli(["--dataset", DATASET, "--datasets-path", str(dataset), "--run-dir",
                   str(run), "--epochs", "30", "--val-fraction", "0.34",
                   "--no-successes-only", *SMALL]) == 0
    return run


def test_demonstrations_hold_every_step_of_every_episode(dataset):
    demos = load_demonstrations(DATASET, str(dataset))
    assert demos.env_id == ENV
    assert len(demos.actions) == 3 and list(demos.seeds) == [1000, 1001, 1002]
    for o, a in zip(demos.observations, demos.actions, strict=True):
        assert o.shape == (len(a), 130) and a.shape == (len(a), 22)


def test_cloning_fits_the_demonstrations(bc_run, dataset):
    files = {p.name for p in bc_run.iterdir()}
    assert {"final_model.zip", "vecnormalize.pkl", "config.yaml", "command.txt",
            "versions.json", "bc_log.csv", "summary.json", "training_data.npz"} <= files
    summary = json.loads((bc_run / "summary.json").read_text())
    assert summary["train_episodes"] == 2 and summary["val_episodes"] == 1
    log = np.genfromtxt(bc_run / "bc_log.csv", delimiter=",", names=True)
    assert log["train_mse"][-1] < 0.5 * log["train_mse"][0]

    from stable_baselines3 import PPO

    from run_tools.checkpoints import load_vecnormalize

    model = PPO.load(bc_run / "final_model.zip", device="cpu")
    stats = load_vecnormalize(bc_run / "vecnormalize.pkl")
    demos = load_demonstrations(DATASET, str(dataset))
    x = np.concatenate(demos.observations)
    y = np.clip(np.concatenate(demos.actions), -1, 1)
    np.testing.assert_allclose(stats.obs_rms.mean.shape, (130,))
    cloned, _ = model.predict(stats.normalize_obs(x), deterministic=True)
    fresh = PPO("MlpPolicy", _env(), device="cpu", seed=0,
                policy_kwargs={"net_arch": {"pi": [32, 32], "vf": [32, 32]}})
    untrained, _ = fresh.predict(stats.normalize_obs(x), deterministic=True)
    assert np.mean((cloned - y) ** 2) < 0.5 * np.mean((untrained - y) ** 2)


def _env():
    import gymnasium as gym

    import grasp_env  # noqa: F401

    return gym.make(ENV)


def _train_from_clone(bc_run, run, timesteps: int, epochs: int, *extra: str) -> None:
    """A tiny PPO run (one env, 32-step rollouts) started from the clone; it must succeed."""
    from train.cli import cli as train_cli

    assert train_cli(["--env", ENV, "--init-policy", str(bc_run), "--run-dir", str(run),
                      "--timesteps", str(timesteps), "--n-envs", "1", "--hp", "n_steps=32",
                      "--hp", "batch_size=32", "--hp", f"n_epochs={epochs}", "--eval-freq",
                      "0", "--no-progress-bar", "--verbose", "0", *SMALL, *extra]) == 0


def test_a_run_starts_from_the_clone_and_the_frozen_actor_does_not_move(bc_run, tmp_path):
    from stable_baselines3 import PPO

    run = tmp_path / "ppo"
    _train_from_clone(bc_run, run, 64, 2, "--freeze-actor-steps", "64")
    before = PPO.load(bc_run / "final_model.zip", device="cpu").policy.state_dict()
    after = PPO.load(run / "final_model.zip", device="cpu").policy.state_dict()
    actor = [k for k in before if k.startswith(("mlp_extractor.policy_net", "action_net",
                                                "log_std"))]
    critic = [k for k in before if k.startswith(("mlp_extractor.value_net", "value_net"))]
    assert actor and critic
    for k in actor:
        if k == "log_std":  # the run's own log_std_init (-2.0 here, as the clone's)
            continue
        torch.testing.assert_close(after[k], before[k], rtol=0, atol=0)
    torch.testing.assert_close(after["log_std"], torch.full_like(after["log_std"], -2.0))
    assert any(not torch.equal(after[k], before[k]) for k in critic)
    from run_tools.checkpoints import load_vecnormalize

    started = load_vecnormalize(bc_run / "vecnormalize.pkl").obs_rms
    trained = load_vecnormalize(run / "vecnormalize.pkl").obs_rms
    # the clone's observation statistics stay as they were (run_tools.normalization)
    np.testing.assert_array_equal(trained.mean, started.mean)
    np.testing.assert_array_equal(trained.var, started.var)
    assert trained.count == started.count
    assert "--init-policy" in (run / "command.txt").read_text()


def test_an_unfrozen_run_moves_the_actor(bc_run, tmp_path):
    from stable_baselines3 import PPO

    run = tmp_path / "ppo"
    _train_from_clone(bc_run, run, 32, 1, "--hp", "policy_kwargs={net_arch: {pi: [32, 32], "
                      "vf: [32, 32]}, log_std_init: -3.0}")
    before = PPO.load(bc_run / "final_model.zip", device="cpu").policy.state_dict()
    after = PPO.load(run / "final_model.zip", device="cpu").policy.state_dict()
    assert not torch.equal(after["action_net.weight"], before["action_net.weight"])
    # the exploration noise is the run's log_std_init (-3), not the clone's (-2)
    assert torch.all(torch.abs(after["log_std"] + 3.0) < 0.05)


def test_bc_weight_adds_cloning_steps_between_updates(bc_run, tmp_path):
    import csv

    run = tmp_path / "ppo"
    _train_from_clone(bc_run, run, 96, 1, "--bc-weight", "2.0", "--bc-batches", "3")
    (log,) = run.glob("logs/session_000/progress.csv")
    rows = list(csv.DictReader(log.open()))
    weights = [float(r["train/bc_weight"]) for r in rows if r.get("train/bc_weight")]
    losses = [float(r["train/bc_loss"]) for r in rows if r.get("train/bc_loss")]
    # after the 1st and 2nd updates (t = 32, 64): the weight decays linearly to 0 at 96
    assert weights == pytest.approx([2.0 * (1 - 32 / 96), 2.0 * (1 - 64 / 96)])
    assert len(losses) == 2 and all(np.isfinite(losses)) and min(losses) > 0


def test_dagger_rounds_label_the_states_the_clone_visits(bc_run, dataset, tmp_path):
    run = tmp_path / "dagger"
    assert bc_cli(["--dataset", DATASET, "--datasets-path", str(dataset), "--run-dir",
                   str(run), "--epochs", "5", "--val-fraction", "0", "--no-successes-only",
                   "--dagger-rounds", "1", "--dagger-episodes", "1", "--dagger-epochs", "2",
                   *SMALL]) == 0
    summary = json.loads((run / "summary.json").read_text())
    (round_1,) = summary["dagger_rounds"]
    assert round_1["round"] == 1 and round_1["episodes"] == 1
    assert round_1["driver"].startswith("clone") and round_1["driver_success"] in (0.0, 1.0)
    data = np.load(run / "training_data.npz")
    demos = load_demonstrations(DATASET, str(dataset))
    n_demo = sum(len(a) for a in demos.actions)
    n = len(data["actions"])
    assert n_demo < n <= n_demo + 125 and data["observations"].shape == (n, 130)
    assert round_1["transitions"] == n
    log = np.genfromtxt(run / "bc_log.csv", delimiter=",", names=True)
    assert list(log["round"]) == [0] * 5 + [1] * 2
    assert np.all(np.abs(data["actions"][n_demo:]) <= 1.0)


def test_bad_input_is_a_usage_error(bc_run, dataset, tmp_path, capsys):
    from train.cli import cli as train_cli

    base = ["--dataset", DATASET, "--datasets-path", str(dataset)]
    assert bc_cli([*base, "--run-dir", str(tmp_path / "a"), "--val-fraction", "0.7"]) == 2
    assert "--val-fraction must be in [0, 0.5), got 0.7" in capsys.readouterr().err
    assert bc_cli([*base, "--run-dir", str(tmp_path / "a"), "--epochs", "0"]) == 2
    assert "--epochs must be a positive integer, got 0" in capsys.readouterr().err
    assert bc_cli([*base, "--run-dir", str(tmp_path / "a"), "--dagger-rounds", "-1"]) == 2
    assert "--dagger-rounds must be in [0, 100), got -1" in capsys.readouterr().err
    assert bc_cli([*base, "--run-dir", str(tmp_path / "e"), "--dagger-rounds", "1",
                   "--expert", "no_such_agent"]) == 2
    assert "--expert: unknown agent 'no_such_agent'" in capsys.readouterr().err
    assert not (tmp_path / "e").exists()  # refused before any work
    assert bc_cli([*base, "--run-dir", str(bc_run)]) == 2
    assert "exists and is not an empty folder" in capsys.readouterr().err
    assert bc_cli(["--dataset", "grasp_env/Nothing-v0", "--datasets-path", str(dataset),
                   "--run-dir", str(tmp_path / "b")]) == 2
    assert "--dataset 'grasp_env/Nothing-v0': cannot load it" in capsys.readouterr().err
    # the default (large) network does not match the small clone
    assert train_cli(["--env", ENV, "--init-policy", str(bc_run), "--run-dir",
                      str(tmp_path / "c"), "--timesteps", "32", "--n-envs", "1",
                      "--no-progress-bar"]) == 2
    err = capsys.readouterr().err
    assert "--init-policy" in err and "does not match" in err
    assert not (tmp_path / "c").exists()
    assert train_cli(["--env", ENV, "--init-policy", str(tmp_path / "missing"),
                      "--timesteps", "32"]) == 2
    assert "--init-policy" in capsys.readouterr().err
    assert train_cli(["--resume", str(bc_run), "--init-policy", str(bc_run)]) == 2
    assert "--init-policy cannot be combined with --resume" in capsys.readouterr().err
    assert train_cli(["--env", ENV, "--bc-weight", "1.0", "--timesteps", "32"]) == 2
    assert "--bc-weight needs --init-policy" in capsys.readouterr().err
    assert train_cli(["--env", ENV, "--bc-weight", "nan", "--init-policy", str(bc_run)]) == 2
    assert "--bc-weight must be >= 0 and finite, got nan" in capsys.readouterr().err
    import shutil

    bare = tmp_path / "bare"
    bare.mkdir()
    for name in ("final_model.zip", "vecnormalize.pkl"):
        shutil.copy(bc_run / name, bare / name)
    assert train_cli(["--env", ENV, "--bc-weight", "1.0", "--init-policy", str(bare),
                      "--run-dir", str(tmp_path / "d"), "--timesteps", "32", *SMALL]) == 2
    assert "training_data.npz not found" in capsys.readouterr().err
    assert train_cli(["--env", ENV, "--freeze-actor-steps", "-1"]) == 2
    assert "--freeze-actor-steps must be >= 0" in capsys.readouterr().err


def test_a_held_run_folder_refuses_a_second_cloning(dataset, tmp_path, capsys):
    """Two writers never share a folder: a cloning into a folder another process holds
    fails at once naming the holder, as python -m train does."""
    import os

    from run_tools.run_lock import LOCK_FILE, RunFolderLock

    run = tmp_path / "run"
    run.mkdir()
    base = ["--dataset", DATASET, "--datasets-path", str(dataset), "--run-dir", str(run),
            "--epochs", "1", *SMALL]
    with RunFolderLock(run):
        assert bc_cli(base) == 2
        err = capsys.readouterr().err
        assert f"--run-dir {run} is in use by another training: pid {os.getpid()}" in err
        assert [p.name for p in run.iterdir()] == [LOCK_FILE]  # nothing written


def test_a_cloning_holds_its_run_folder_while_it_writes(dataset, tmp_path, monkeypatch):
    import os

    import train.bc
    from run_tools.run_lock import LOCK_FILE, lock_holder

    holders = []
    save = train.bc.save_model_pair_atomic

    def save_and_look(model, model_path, vec_normalize, vecnorm_path):
        holders.append(lock_holder(model_path.parent))
        return save(model, model_path, vec_normalize, vecnorm_path)

    monkeypatch.setattr(train.bc, "save_model_pair_atomic", save_and_look)
    run = tmp_path / "run"
    assert bc_cli(["--dataset", DATASET, "--datasets-path", str(dataset), "--run-dir",
                   str(run), "--epochs", "1", *SMALL]) == 0
    assert len(holders) == 1 and f"pid {os.getpid()} on host" in holders[0]
    assert not (run / LOCK_FILE).exists()  # released at the end
