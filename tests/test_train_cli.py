"""Smoke and bad-input tests of ``python -m train`` (subprocess, tiny step counts).

The module also defines ``FakeGrasp-v0``: Pendulum-v1 with the infos the grasp envs report
(object parameters at reset, ``is_success``, ``reward_<term>``, grasp metrics), so the whole
pipeline is exercised without the MuJoCo hand. Subprocesses reach it as
``test_train_cli:FakeGrasp-v0`` with ``tests/`` on PYTHONPATH.
"""

from __future__ import annotations

import csv
import json
import os
import shutil
import subprocess
import sys
import tempfile
from collections.abc import Callable
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest
import yaml

REPO = Path(__file__).resolve().parents[1]
FAKE_ENV = "test_train_cli:FakeGrasp-v0"
MATERIALS = ("plastic", "metal", "rubber")


class FakeGraspPendulum(gym.Wrapper):
    """Pendulum-v1 (20-step episodes) dressed up with grasp-env-style infos."""

    def __init__(self, max_episode_steps: int = 20) -> None:
        super().__init__(gym.make("Pendulum-v1", max_episode_steps=max_episode_steps))
        self._obj: dict = {}

    def reset(self, *, seed=None, options=None):
        obs, info = self.env.reset(seed=seed, options=options)
        rng = self.env.unwrapped.np_random
        self._obj = {"kind": "cylinder", "radius": float(rng.uniform(0.02, 0.05)),
                     "height": 0.1, "mass": float(rng.uniform(0.1, 0.5)), "mu": 0.3,
                     "material": MATERIALS[int(rng.integers(3))]}
        self._obj["weight"] = self._obj["mass"] * 9.81  # no MuJoCo model to take g from
        info["object"] = dict(self._obj)
        return obs, info

    def step(self, action):
        obs, reward, terminated, truncated, info = self.env.step(action)
        cos_theta = float(obs[0])
        weight = self._obj["mass"] * 9.81
        info["reward_upright"] = float(reward) + 1.0  # terms sum to the reward
        info["reward_offset"] = -1.0
        info["is_success"] = cos_theta > 0.0
        info["epsilon"] = 0.1 * max(cos_theta, 0.0)
        info["wrench_residual"] = abs(float(obs[2]))
        info["tendon_tension"] = np.array([abs(float(action[0])), 1.0])  # summed by eval
        info["min_grip_force"] = 0.5 * weight
        info["tension_needed"] = 0.25 * weight + 0.5
        info["force_closure"] = cos_theta > 0.5
        return obs, reward, terminated, truncated, info


if "FakeGrasp-v0" not in gym.registry:
    gym.register("FakeGrasp-v0", entry_point=FakeGraspPendulum)


def run_module(module: str, *args: str, timeout: float = 120) -> subprocess.CompletedProcess:
    """Run ``python -m module args`` from the repo root with tests/ importable."""
    env = dict(os.environ, PYTHONPATH=str(REPO / "tests"), MUJOCO_GL="egl")
    return subprocess.run([sys.executable, "-m", module, *args], cwd=REPO, env=env,
                          capture_output=True, text=True, timeout=timeout)


def sigkill_training_once(ready: Callable[[], bool], seconds: float, what: str,
                          *args: str) -> None:
    """Run ``python -m train args`` (tests/ importable) and SIGKILL it, so that no signal
    handler runs, as soon as ``ready()`` holds; fail naming ``what`` after ``seconds``."""
    import signal
    import time

    env = dict(os.environ, PYTHONPATH=str(REPO / "tests"))
    proc = subprocess.Popen([sys.executable, "-m", "train", *args], cwd=REPO, env=env,
                            stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    try:
        deadline = time.monotonic() + seconds
        while time.monotonic() < deadline:
            if ready():
                break
            assert proc.poll() is None, proc.stderr.read().decode()
            time.sleep(0.02)
        else:
            pytest.fail(f"{what} within {seconds} s")
    finally:
        proc.send_signal(signal.SIGKILL)
        proc.wait()


TINY = ["--hp", "n_steps=32", "--hp", "batch_size=32", "--hp", "n_epochs=2",
        "--no-progress-bar", "--verbose", "0"]
FAKE_HYPERPARAMS = """
FakeGrasp-v0:
  n_envs: 2
  n_steps: 64
  batch_size: 64
  learning_rate: lin_1e-3
  normalize: {norm_obs: true, norm_reward: true, clip_obs: 10.0}
  policy_kwargs: {net_arch: {pi: [16], vf: [16]}, activation_fn: tanh, log_std_init: -0.5}
"""


def fake_hyperparams(folder: Path) -> Path:
    path = folder / "ppo_fake.yml"
    path.write_text(FAKE_HYPERPARAMS)
    return path


def assert_clean_error(proc: subprocess.CompletedProcess, *needles: str) -> None:
    """Non-zero exit, one ``error:`` line naming the culprit, no traceback."""
    assert proc.returncode != 0, proc.stdout + proc.stderr
    assert "Traceback" not in proc.stderr, proc.stderr
    lines = [ln for ln in proc.stderr.strip().splitlines() if ln.strip()]
    assert len(lines) == 1 and lines[0].startswith("error: "), proc.stderr
    for needle in needles:
        assert needle in lines[0], (needle, lines[0])


def progress_rows(run_dir: Path, session: int) -> list[dict]:
    with open(run_dir / "logs" / f"session_{session:03d}" / "progress.csv") as fh:
        return list(csv.DictReader(fh))


@pytest.fixture(scope="module")
def run_dir(tmp_path_factory) -> Path:
    folder = tmp_path_factory.mktemp("train")
    out = folder / "run"
    proc = run_module("train", "--env", FAKE_ENV, "--timesteps", "128", "--seed", "3",
                      "--hyperparams", str(fake_hyperparams(folder)),
                      "--n-envs", "2", "--vec-env", "subproc", "--eval-freq", "64",
                      "--eval-episodes", "2", "--checkpoint-freq", "64", "--run-dir", str(out),
                      *TINY)
    assert proc.returncode == 0, proc.stderr
    return out


def test_train_writes_complete_run_folder(run_dir: Path) -> None:
    for name in ("config.yaml", "command.txt", "versions.json", "seed.txt", "state.json",
                 "final_model.zip", "best_model.zip", "vecnormalize.pkl",
                 "best_vecnormalize.pkl"):
        assert (run_dir / name).is_file(), name
    config = yaml.safe_load((run_dir / "config.yaml").read_text())
    assert config["train_config"]["seed"] == 3 and config["resolved"]["n_envs"] == 2
    assert config["hyperparameters"]["n_steps"] == 32  # the override, recorded
    assert config["hyperparameters"]["policy_kwargs"]["activation_fn"] == "tanh"
    assert (run_dir / "seed.txt").read_text().strip() == "3"
    cmd = (run_dir / "command.txt").read_text()
    assert f"--env {FAKE_ENV}" in cmd and "--seed 3" in cmd
    versions = json.loads((run_dir / "versions.json").read_text())
    for key in ("python", "numpy", "torch", "stable_baselines3", "gymnasium", "mujoco",
                "grasp_env", "git_commit"):
        assert key in versions
    assert versions["stable_baselines3"] is not None
    ckpts = sorted((run_dir / "checkpoints").glob("model_*_steps.zip"))
    assert [p.name for p in ckpts] == ["model_128_steps.zip", "model_64_steps.zip"]
    assert (run_dir / "checkpoints" / "vecnormalize_64_steps.pkl").is_file()
    assert not list(run_dir.rglob("*.tmp")), "atomic writes left temporary files"
    state = json.loads((run_dir / "state.json").read_text())
    assert state["num_timesteps"] == 128 and state["finished"] is True
    from run_tools.atomic import current_umask

    mode = 0o666 & ~current_umask()  # what open() gives; the subprocess inherits the umask
    for name in ("state.json", "config.yaml", "final_model.zip", "vecnormalize.pkl"):
        assert (run_dir / name).stat().st_mode & 0o777 == mode, name
    assert state["checkpoint"] == "checkpoints/model_128_steps.zip"


def test_train_logs_success_reward_terms_and_metrics(run_dir: Path) -> None:
    rows = progress_rows(run_dir, 0)
    keys = set().union(*rows)
    for key in ("eval/success_rate", "eval/mean_reward", "reward/upright", "reward/offset",
                "metrics/epsilon", "metrics/wrench_residual", "metrics/tendon_tension",
                "metrics/min_grip_force", "metrics/tension_needed", "metrics/force_closure",
                "time/total_timesteps"):
        assert key in keys, key
    offsets = [float(r["reward/offset"]) for r in rows if r.get("reward/offset")]
    assert offsets and np.allclose(offsets, -1.0)
    assert list((run_dir / "logs" / "session_000").glob("events.out.tfevents.*"))
    assert len(list((run_dir / "monitor").glob("session_000_*.monitor.csv"))) == 2


def test_checkpoints_load_and_fit_the_env(run_dir: Path) -> None:
    from agents.policies import load_sb3_agent
    from run_tools.envs import make_env

    env = make_env(FAKE_ENV)
    for path in (run_dir, run_dir / "final_model.zip",
                 run_dir / "checkpoints" / "model_64_steps.zip"):
        agent = load_sb3_agent(path, env, env_id=FAKE_ENV)
        assert agent.vecnormalize is not None
        obs, _ = env.reset(seed=0)
        action = agent.predict(obs)
        assert action.shape == env.action_space.shape and np.all(np.isfinite(action))
    assert load_sb3_agent(run_dir / "checkpoints" / "model_64_steps.zip",
                          env).model.num_timesteps == 64
    latest = load_sb3_agent(run_dir, env, which="latest")
    assert latest.model.num_timesteps == 128
    assert latest.files.vecnormalize.name == "vecnormalize_128_steps.pkl"


class _SeedRecorder(gym.Wrapper):
    seeds: list = []

    def reset(self, *, seed=None, options=None):
        if seed is not None:
            _SeedRecorder.seeds.append(seed)
        return self.env.reset(seed=seed, options=options)


def test_validation_env_is_reseeded_before_every_evaluation() -> None:
    from stable_baselines3 import PPO
    from stable_baselines3.common.monitor import Monitor
    from stable_baselines3.common.vec_env import DummyVecEnv

    from train.sb3.callbacks import SeededEvalCallback

    _SeedRecorder.seeds = []
    eval_env = DummyVecEnv([lambda: Monitor(_SeedRecorder(FakeGraspPendulum(5)))])
    train_env = DummyVecEnv([lambda: Monitor(FakeGraspPendulum(5))])
    cb = SeededEvalCallback(eval_env, validation_seed=777, n_eval_episodes=3, eval_every=32,
                            verbose=0)
    model = PPO("MlpPolicy", train_env, n_steps=32, batch_size=32, n_epochs=1, device="cpu",
                policy_kwargs={"net_arch": [8]})
    model.learn(128, callback=cb)
    assert _SeedRecorder.seeds == [777] * 4  # one seeded reset per evaluation, same seed


def test_resume_continues_the_same_run(run_dir: Path, tmp_path: Path) -> None:
    import shutil

    run = tmp_path / "run"
    shutil.copytree(run_dir, run)
    # 2 envs x n_steps 32: three 64-step rollouts from 128 to 320. Validation every 96 global
    # timesteps must land on 192 and 288 (not 128 + 96 = 224 and 320, counted from the resume).
    proc = run_module("train", "--resume", str(run), "--timesteps", "320", "--vec-env", "dummy",
                      "--eval-freq", "96", *TINY[-3:])
    assert proc.returncode == 0, proc.stderr
    state = json.loads((run / "state.json").read_text())
    assert state["num_timesteps"] == 320
    assert [(s["start_timesteps"], s["end_timesteps"]) for s in state["sessions"]] == [
        (0, 128), (128, 320)]
    steps = [float(r["time/total_timesteps"]) for r in progress_rows(run, 1)]
    assert min(steps) > 128  # the timestep count continued rather than restarting
    evaluations = np.load(run / "logs" / "session_001" / "evaluations.npz")
    assert evaluations["timesteps"].tolist() == [192, 288]
    assert len((run / "command.txt").read_text().splitlines()) == 2
    from agents.policies import load_sb3_agent

    agent = load_sb3_agent(run / "final_model.zip")
    assert agent.model.num_timesteps == 320
    # VecNormalize statistics were restored and kept updating, not restarted from scratch.
    import pickle

    old = pickle.loads((run_dir / "vecnormalize.pkl").read_bytes())
    new = pickle.loads((run / "vecnormalize.pkl").read_bytes())
    assert new.obs_rms.count >= old.obs_rms.count + 192  # 192 more steps on top of the old
    # Resuming to a target that is already reached is refused with a clear message.
    again = run_module("train", "--resume", str(run), "--timesteps", "200", *TINY[-3:])
    assert_clean_error(again, "--timesteps 200", "320")


def test_resume_refuses_conflicting_identity_and_corrupt_checkpoint(
    run_dir: Path, tmp_path: Path
) -> None:
    import shutil

    run = tmp_path / "run"
    shutil.copytree(run_dir, run)
    proc = run_module("train", "--resume", str(run), "--seed", "4", "--timesteps", "512")
    assert_clean_error(proc, "--seed", "conflicts")
    ckpt = run / "checkpoints" / "model_128_steps.zip"
    ckpt.write_bytes(ckpt.read_bytes()[:200])  # a truncated file, as a kill would leave
    before = (run / "command.txt").read_text()
    proc = run_module("train", "--resume", str(run), "--timesteps", "512", *TINY[-3:])
    assert_clean_error(proc, str(ckpt))
    assert (run / "command.txt").read_text() == before  # a refused resume changes nothing


def test_resume_from_an_explicit_file_needs_a_model_checkpoint_name(
    run_dir: Path, tmp_path: Path
) -> None:
    import shutil

    run = tmp_path / "run"
    shutil.copytree(run_dir, run)
    model = run / "checkpoints" / "model_128_steps.zip"
    for name in ("algo_128_steps.zip", "model_128_steps", "model_x_steps.zip"):
        other = model.with_name(name)
        shutil.copyfile(model, other)
        proc = run_module("train", "--resume", str(other), "--timesteps", "512", *TINY[-3:])
        assert_clean_error(proc, "--resume", name, "model_<N>_steps.zip")


def test_bad_input_gives_one_line_errors(tmp_path: Path) -> None:
    proc = run_module("train", "--env", "NoSuchEnv-v9", "--timesteps", "10")
    assert_clean_error(proc, "NoSuchEnv-v9", "--env")
    proc = run_module("train", "--env", "Pendulum-v2", "--timesteps", "10")
    assert_clean_error(proc, "Pendulum-v1")  # did-you-mean hint
    proc = run_module("train", "--resume", str(tmp_path))
    assert_clean_error(proc, "--resume", "config.yaml")


def test_bad_hyperparameters_in_process(tmp_path: Path, capsys) -> None:
    from train.cli import cli

    cases = [
        (["--hp", "n_stepz=64"], "n_stepz"),
        (["--hp", "policy_kwargs=__import__('os').system('true')"], "not allowed"),
        (["--hp", "policy_kwargs={activation_fn: sigmoid}"], "sigmoid"),
        (["--hp", "learning_rate=fast"], "learning_rate"),
        (["--hp", "learning_rate=-1"], "learning_rate must be in (0, inf)"),
        (["--hp", "n_envs=100000"], "n_envs"),
        (["--n-envs", "100000"], "--n-envs"),
        (["--device", "bogus"], "--device"),
        (["--hp", "batch_size=1"], "PPO rejected"),  # fails after the folder was created
        (["--hyperparams", str(tmp_path / "none.yml")], "none.yml"),
        (["--seed", "-1"], "--seed"),
        (["--env-kwargs", "no_such_kwarg=1"], "no_such_kwarg"),
    ]
    for extra, needle in cases:
        rc = cli(["--env", "Pendulum-v1", "--timesteps", "64", "--run-dir",
                  str(tmp_path / "r"), "--no-progress-bar", "--verbose", "0", *extra])
        err = capsys.readouterr().err
        assert rc == 2 and err.startswith("error: ") and needle in err, (extra, err)
        assert "\n" not in err.strip(), err
        assert not (tmp_path / "r").exists(), extra  # nothing half-made blocks a retry
    (tmp_path / "busy").mkdir()
    (tmp_path / "busy" / "x").write_text("")
    rc = cli(["--env", "Pendulum-v1", "--timesteps", "64", "--run-dir", str(tmp_path / "busy")])
    assert rc == 2 and "--resume" in capsys.readouterr().err


def test_help_documents_every_field() -> None:
    import dataclasses

    from run_tools.argparse_bridge import dataclass_parser
    from train.sb3.config import TrainConfig

    text = dataclass_parser(TrainConfig, "python -m train", "").format_help()
    for field in dataclasses.fields(TrainConfig):
        assert "--" + field.name.replace("_", "-") in text
        assert field.metadata["help"].split()[0] in text


def test_killed_run_leaves_only_complete_files_and_resumes(tmp_path: Path) -> None:
    """SIGKILL a run mid-training: every model file left is complete, and resume works."""
    import zipfile

    run = tmp_path / "run"
    sigkill_training_once(
        lambda: len(list((run / "checkpoints").glob("model_*_steps.zip"))) >= 3,
        60, "no checkpoints", "--env", FAKE_ENV, "--timesteps", "1000000",
        "--hyperparams", str(fake_hyperparams(tmp_path)), "--n-envs", "1",
        "--checkpoint-freq", "64", "--eval-freq", "0", "--run-dir", str(run), *TINY)
    for path in run.rglob("*.zip"):
        assert zipfile.is_zipfile(path) and zipfile.ZipFile(path).testzip() is None, path
    state = json.loads((run / "state.json").read_text())
    assert (run / state["checkpoint"]).is_file() and (run / state["vecnormalize"]).is_file()
    start = state["num_timesteps"]
    resumed = run_module("train", "--resume", str(run), "--timesteps", str(start + 64),
                         *TINY[-3:])
    assert resumed.returncode == 0, resumed.stderr
    assert json.loads((run / "state.json").read_text())["num_timesteps"] == start + 64


def test_export_makes_a_self_contained_baseline(run_dir: Path, tmp_path: Path) -> None:
    from agents.policies import load_sb3_agent
    from run_tools.envs import make_env
    from train.export import export_run

    out = export_run(run_dir, tmp_path / "baseline", "best")
    names = sorted(p.name for p in out.iterdir())
    assert names == ["best_model.zip", "best_vecnormalize.pkl", "command.txt", "config.yaml",
                     "export.json", "logs", "seed.txt", "state.json", "versions.json"]
    assert list((out / "logs").glob("session_*/progress.csv"))
    agent = load_sb3_agent(out, make_env(FAKE_ENV), env_id=FAKE_ENV)
    assert agent.files.vecnormalize == out / "best_vecnormalize.pkl"
    assert agent.files.run_dir == out
    meta = json.loads((out / "export.json").read_text())
    assert meta["model_timesteps"] == agent.model.num_timesteps
    with pytest.raises(ValueError, match="not empty"):
        export_run(run_dir, out, "best")


@pytest.mark.parametrize("signum, to_group", [
    pytest.param(2, True, id="ctrl-c-to-the-process-group"),  # SIGINT, as a terminal sends it
    pytest.param(15, False, id="sigterm-to-the-main-process"),
])
def test_interrupt_saves_a_checkpoint_and_exits_cleanly(
    tmp_path: Path, request: pytest.FixtureRequest, signum: int, to_group: bool
) -> None:
    """Ctrl-C / SIGTERM mid-training: a checkpoint (model + VecNormalize + state.json) of the
    moment is saved, no process prints a traceback and multiprocessing leaves no temp
    folder."""
    import signal
    import time

    run = tmp_path / "run"
    # a short TMPDIR of its own: the forkserver's socket path (TMPDIR/pymp-*/listener-*) must
    # stay under AF_UNIX's 108 bytes, which pytest's numbered tmp_path can exceed
    tmp = Path(tempfile.mkdtemp(prefix="ge-"))
    request.addfinalizer(lambda: shutil.rmtree(tmp, ignore_errors=True))
    env = dict(os.environ, PYTHONPATH=str(REPO / "tests"), TMPDIR=str(tmp))
    proc = subprocess.Popen(
        [sys.executable, "-m", "train", "--env", FAKE_ENV, "--timesteps", "1000000",
         "--hyperparams", str(fake_hyperparams(tmp_path)), "--n-envs", "2",
         "--vec-env", "subproc", "--checkpoint-freq", "0", "--eval-freq", "0",
         "--run-dir", str(run), *TINY],
        cwd=REPO, env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
        start_new_session=True)  # its own process group, like a terminal's foreground job
    try:
        deadline = time.monotonic() + 90
        monitors = run / "monitor"
        while time.monotonic() < deadline:  # wait until both workers finished episodes
            rows = [len(p.read_text().splitlines()) for p in monitors.glob("*.monitor.csv")]
            if len(rows) == 2 and min(rows) >= 5:
                break
            assert proc.poll() is None, proc.communicate()
            time.sleep(0.1)
        else:
            pytest.fail("training did not start within 90 s")
        if to_group:
            os.killpg(proc.pid, signum)
        else:
            proc.send_signal(signum)
        out, err = proc.communicate(timeout=60)
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
            proc.wait()
    assert proc.returncode == 128 + signum, err
    assert "Traceback" not in err and "KeyboardInterrupt" not in err, err
    name = signal.Signals(signum).name
    assert err.strip().splitlines()[-1].startswith(f"interrupted: {name}: checkpoint"), err
    assert not list(tmp.glob("pymp-*")), "multiprocessing temp folders left behind"
    state = json.loads((run / "state.json").read_text())
    steps = state["num_timesteps"]
    assert steps > 0 and state["checkpoint"] == f"checkpoints/model_{steps}_steps.zip"
    assert (run / state["vecnormalize"]).is_file()
    assert state["sessions"][-1]["interrupted"] == {"signal": name, "timesteps": steps}
    from agents.policies import load_sb3_agent

    # state.json names a complete pair of the moment, which is what --resume continues from
    # (resuming from a checkpoint is tested above, after SIGKILL).
    assert load_sb3_agent(run / state["checkpoint"]).model.num_timesteps == steps


# --------------------------------------------------------------------------- one writer
def test_a_second_training_on_a_run_folder_fails_naming_the_first(tmp_path: Path,
                                                                   request) -> None:
    """Two ``python -m train --run-dir R`` at once: the second one exits 2 at once with one
    line naming the first's pid and host; the first trains on."""
    import signal
    import socket
    import time

    run = tmp_path / "run"
    args = ["--env", FAKE_ENV, "--timesteps", "1000000", "--n-envs", "1", "--vec-env",
            "dummy", "--hyperparams", str(fake_hyperparams(tmp_path)), "--checkpoint-freq",
            "0", "--eval-freq", "0", "--run-dir", str(run), *TINY]
    env = dict(os.environ, PYTHONPATH=str(REPO / "tests"), MUJOCO_GL="egl")
    first = subprocess.Popen([sys.executable, "-m", "train", *args], cwd=REPO, env=env,
                             stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    request.addfinalizer(lambda: first.poll() is None and first.kill())
    deadline = time.monotonic() + 120
    while not (run / "state.json").is_file():  # training has started
        assert first.poll() is None, first.communicate()
        assert time.monotonic() < deadline, "training did not start within 120 s"
        time.sleep(0.2)
    second = run_module("train", *args)
    assert_clean_error(second, f"--run-dir {run} is in use by another training: pid "
                       f"{first.pid} on host {socket.gethostname()}")
    assert first.poll() is None  # still training, undisturbed
    first.send_signal(signal.SIGINT)
    _, err = first.communicate(timeout=120)
    assert first.returncode == 130, err
    state = json.loads((run / "state.json").read_text())
    assert len(state["sessions"]) == 1 and not (run / ".lock").exists()


def test_a_held_run_folder_refuses_a_new_run_and_a_resume(run_dir: Path, tmp_path: Path,
                                                          capsys) -> None:
    """Also when the folder is still empty (both started at the same moment), and for
    ``--resume``; the refused command changes nothing."""
    import socket

    from run_tools.run_lock import RunFolderLock
    from train.cli import cli

    holder = f"is in use by another training: pid {os.getpid()} on host {socket.gethostname()}"
    empty = tmp_path / "empty"
    empty.mkdir()
    resumed = tmp_path / "resumed"
    shutil.copytree(run_dir, resumed)
    files = {p: p.read_bytes() for p in resumed.rglob("*") if p.is_file()}
    for folder, args in (
            (empty, ["--env", FAKE_ENV, "--timesteps", "64", "--run-dir", str(empty),
                     "--hyperparams", str(fake_hyperparams(tmp_path)), *TINY]),
            (resumed, ["--resume", str(resumed), "--timesteps", "256", "--no-progress-bar"])):
        with RunFolderLock(folder):
            assert cli(args) == 2
        err = capsys.readouterr().err
        assert err.startswith("error: ") and "\n" not in err.strip(), err
        assert holder in err, err
    assert list(empty.iterdir()) == []
    assert {p: p.read_bytes() for p in resumed.rglob("*") if p.is_file()} == files


def test_a_stale_lock_is_taken_over_with_a_warning(tmp_path: Path, capsys) -> None:
    """A lock file whose process is gone (its flock went with it) does not block the run
    folder; the warning names the previous owner, and the run removes the file at its end."""
    from train.cli import cli

    run = tmp_path / "run"
    run.mkdir()
    (run / ".lock").write_text(json.dumps({"pid": 999999, "host": "gone-host"}))
    assert cli(["--env", FAKE_ENV, "--timesteps", "64", "--run-dir", str(run), "--n-envs",
                "1", "--vec-env", "dummy", "--eval-freq", "0",
                "--hyperparams", str(fake_hyperparams(tmp_path)), *TINY]) == 0
    err = capsys.readouterr().err
    assert f"warning: {run}: taking over the stale lock of pid 999999 on host gone-host" in err
    assert (run / "final_model.zip").is_file() and not (run / ".lock").exists()


def test_a_resume_that_cannot_write_its_checkpoints_fails_before_training(
        run_dir: Path, tmp_path: Path, capsys, monkeypatch) -> None:
    """Tests run as root, where a read-only mode stops no write: ``os.access`` is
    monkeypatched to report checkpoints/ unwritable. The resume fails naming the folder,
    before any step, and leaves no training session, log folder or lock behind."""
    from train.cli import cli

    resumed = tmp_path / "resumed"
    shutil.copytree(run_dir, resumed)
    files = {p: p.read_bytes() for p in resumed.rglob("*") if p.is_file()}
    refused = str(resumed / "checkpoints")
    real_access = os.access
    monkeypatch.setattr(os, "access", lambda path, mode, *args, **kwargs: str(path) != refused
                        and real_access(path, mode, *args, **kwargs))
    assert cli(["--resume", str(resumed), "--timesteps", "256", "--no-progress-bar",
                "--verbose", "0"]) == 2
    err = capsys.readouterr().err
    assert err.startswith(f"error: {refused} is not writable"), err
    assert {p: p.read_bytes() for p in resumed.rglob("*") if p.is_file()} == files
    assert sorted(p.name for p in (resumed / "logs").iterdir()) == sorted(
        p.name for p in (run_dir / "logs").iterdir())
