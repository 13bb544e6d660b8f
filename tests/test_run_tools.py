"""Tests of the train/eval CLI toolbox (``run_tools``), hyperparameter parsing and the agent
registry."""

from __future__ import annotations

import dataclasses
import json
import os
import pickle
import signal
import subprocess
import sys
import textwrap
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest

from run_tools import argparse_bridge, checkpoints, envs, errors, provenance, seeds
from run_tools.argparse_bridge import parse_key_values
from run_tools.atomic import (
    atomic_write,
    atomic_write_all,
    atomic_write_text,
    save_model_atomic,
    save_model_pair_atomic,
    save_vecnormalize_atomic,
)
from run_tools.checkpoints import check_spaces
from run_tools.envs import ensure_env_registered
from run_tools.errors import CheckpointError
from run_tools.info_scalars import info_scalars
from run_tools.seeds import eval_episode_seeds, train_env_seed, validation_seed

REPO = Path(__file__).resolve().parents[1]


# --------------------------------------------------------------------------- atomic writes
def test_atomic_write_failure_mid_write_keeps_old_file(tmp_path: Path) -> None:
    target = tmp_path / "model.zip"
    target.write_bytes(b"old complete model")

    def half_then_crash(fh) -> None:
        fh.write(b"new but trunc")
        raise OSError("disk full")

    with pytest.raises(OSError, match="disk full"):
        atomic_write(target, half_then_crash)
    assert target.read_bytes() == b"old complete model"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["model.zip"]  # temp file removed
    atomic_write_text(target, "new")
    assert target.read_text() == "new"


def test_a_pair_whose_second_write_fails_keeps_both_old_files(tmp_path: Path) -> None:
    model, stats = tmp_path / "best_model.zip", tmp_path / "best_vecnormalize.pkl"
    model.write_bytes(b"old model")
    stats.write_bytes(b"old stats")

    def crash(fh) -> None:
        fh.write(b"new but trunc")
        raise OSError("disk full")

    with pytest.raises(OSError, match="disk full"):
        atomic_write_all([(model, lambda fh: fh.write(b"new model")), (stats, crash)])
    assert (model.read_bytes(), stats.read_bytes()) == (b"old model", b"old stats")
    assert sorted(p.name for p in tmp_path.iterdir()) == [model.name, stats.name]

    class Model:
        def save(self, fh) -> None:
            fh.write(b"new model")

    class Unpicklable:
        def __reduce__(self):
            raise RuntimeError("killed while pickling")

    with pytest.raises(RuntimeError, match="killed while pickling"):
        save_model_pair_atomic(Model(), model, Unpicklable(), stats)
    assert (model.read_bytes(), stats.read_bytes()) == (b"old model", b"old stats")
    assert sorted(p.name for p in tmp_path.iterdir()) == [model.name, stats.name]
    assert save_model_pair_atomic(Model(), model, {"count": 1}, stats) == stats
    assert model.read_bytes() == b"new model"
    assert pickle.loads(stats.read_bytes()) == {"count": 1}
    assert save_model_pair_atomic(Model(), tmp_path / "alone.zip", None, tmp_path / "x") is None
    assert not (tmp_path / "x").exists()


@pytest.mark.parametrize("umask, mode", [(0o022, 0o644), (0o077, 0o600), (0o002, 0o664)])
def test_atomic_write_respects_the_umask(tmp_path: Path, umask: int, mode: int) -> None:
    """Atomic writes get the mode ``open`` would give (mkstemp alone makes them 0600)."""
    old = os.umask(umask)
    try:
        path = atomic_write_text(tmp_path / "state.json", "{}")
    finally:
        os.umask(old)
    assert path.stat().st_mode & 0o777 == mode


def test_atomic_write_survives_a_kill_mid_write(tmp_path: Path) -> None:
    target = tmp_path / "ckpt.zip"
    target.write_bytes(b"previous checkpoint")
    script = textwrap.dedent(f"""
        import os, signal, sys
        sys.path.insert(0, {str(REPO)!r})
        from run_tools.atomic import atomic_write
        def write(fh):
            fh.write(b"partial")
            fh.flush()
            os.kill(os.getpid(), signal.SIGKILL)
        atomic_write({str(target)!r}, write)
    """)
    proc = subprocess.run([sys.executable, "-c", script], capture_output=True)
    assert proc.returncode == -signal.SIGKILL
    assert target.read_bytes() == b"previous checkpoint"
    leftovers = [p.name for p in tmp_path.iterdir() if p.name != "ckpt.zip"]
    assert all(n.startswith(".ckpt.zip.") and n.endswith(".tmp") for n in leftovers)


def _tiny_ppo(tmp_path: Path):
    from stable_baselines3 import PPO
    from stable_baselines3.common.vec_env import DummyVecEnv, VecNormalize

    venv = VecNormalize(DummyVecEnv([lambda: gym.make("Pendulum-v1")]))
    venv.seed(0)
    model = PPO("MlpPolicy", venv, n_steps=64, batch_size=64, n_epochs=1, seed=0,
                policy_kwargs={"net_arch": [16]}, device="cpu")
    model.learn(128)
    return model, venv


def test_save_load_round_trip_gives_same_deterministic_actions(tmp_path: Path) -> None:
    from agents.policies import load_sb3_agent

    model, venv = _tiny_ppo(tmp_path)
    save_model_atomic(model, tmp_path / "final_model.zip")
    save_vecnormalize_atomic(venv, tmp_path / "vecnormalize.pkl")
    env = gym.make("Pendulum-v1")
    agent = load_sb3_agent(tmp_path, env, env_id="Pendulum-v1", which="final")
    assert agent.files.vecnormalize == tmp_path / "vecnormalize.pkl"
    rng = np.random.default_rng(1)
    obs = rng.uniform(env.observation_space.low, env.observation_space.high,
                      size=(20, 3)).astype(np.float32)
    for o in obs:
        expected, _ = model.predict(venv.normalize_obs(o), deterministic=True)
        np.testing.assert_array_equal(agent.predict(o, deterministic=True), expected)
    # A failing save (e.g. killed or disk full) leaves the previous checkpoint loadable.
    class Broken:
        def save(self, fh):
            fh.write(b"PK\x03\x04 half a zip")
            raise RuntimeError("killed")

    with pytest.raises(RuntimeError):
        save_model_atomic(Broken(), tmp_path / "final_model.zip")
    assert load_sb3_agent(tmp_path / "final_model.zip").model.num_timesteps == 128
    venv.close()


def test_corrupt_and_mismatched_checkpoints_raise_named_errors(tmp_path: Path) -> None:
    from agents.policies import load_sb3_agent

    model, venv = _tiny_ppo(tmp_path)
    good = save_model_atomic(model, tmp_path / "m.zip")
    trunc = tmp_path / "trunc.zip"
    trunc.write_bytes(good.read_bytes()[: good.stat().st_size // 2])
    for bad in (trunc, tmp_path / "absent.zip"):
        with pytest.raises(CheckpointError, match=bad.name):
            load_sb3_agent(bad)
    (tmp_path / "bad.pkl").write_bytes(b"\x80\x04garbage")
    with pytest.raises(CheckpointError, match="bad.pkl"):
        checkpoints.load_vecnormalize(tmp_path / "bad.pkl")
    with pytest.raises(CheckpointError, match=r"m\.zip expects observation space Box\(3,\)"):
        load_sb3_agent(good, gym.make("MountainCarContinuous-v0"), env_id="MountainCar")
    with pytest.raises(CheckpointError, match="action space"):
        check_spaces(model.observation_space, gym.spaces.Box(-1, 1, (2,)),
                     gym.make("Pendulum-v1"), "x.zip", "Pendulum-v1")
    venv.close()


# --------------------------------------------------------------------------- seeds and envs
def test_seed_blocks_are_disjoint() -> None:
    top = seeds.MAX_SEED - 1
    max_train = train_env_seed(top, seeds.MAX_SESSIONS - 1) + seeds.MAX_ENVS - 1
    assert max_train < validation_seed(0)
    assert validation_seed(top) + seeds.MAX_ENVS < eval_episode_seeds(0, 1)[0]
    # Distinct run seeds never share training or evaluation seeds.
    a, b = eval_episode_seeds(0, seeds.MAX_EVAL_EPISODES), eval_episode_seeds(1, 3)
    assert a[-1] < b[0]
    assert train_env_seed(0, 1) - train_env_seed(0, 0) >= seeds.MAX_ENVS
    assert train_env_seed(1, 0) > train_env_seed(0, seeds.MAX_SESSIONS - 1) + seeds.MAX_ENVS - 1
    for bad in (-1, seeds.MAX_SEED, 1.5, True):
        with pytest.raises(ValueError, match="--seed"):
            seeds.check_seed(bad)


def test_ensure_env_registered_messages() -> None:
    assert ensure_env_registered("Pendulum-v1") == "Pendulum-v1"
    with pytest.raises(ValueError, match=r"unknown env id 'Pendulum-v7'.*Pendulum-v1"):
        ensure_env_registered("Pendulum-v7")
    with pytest.raises(ValueError, match="cannot import module 'no_such_module_xyz'"):
        ensure_env_registered("no_such_module_xyz:Foo-v0")
    with pytest.raises(ValueError, match="unknown env id 'nonamespace_pkg/Foo-v0'"):
        ensure_env_registered("nonamespace_pkg/Foo-v0")
    with pytest.raises(ValueError, match="--env"):
        ensure_env_registered("")


def test_parse_key_values_and_info_scalars() -> None:
    kv = parse_key_values(["a=1", "b=0.5", "c=[1, 2]", "d=rubber", "e=true"], "--env-kwargs")
    assert kv == {"a": 1, "b": 0.5, "c": [1, 2], "d": "rubber", "e": True}
    with pytest.raises(ValueError, match="--hp expects KEY=VALUE"):
        parse_key_values(["novalue"], "--hp")
    info = {"reward_hold": np.float32(1.5), "epsilon": 0.1, "force_closure": True,
            "tendon_tension": np.array([1.0, 2.0]), "wrench_residual": float("nan"),
            "object": {"mass": 1.0}, "other": 3.0}
    assert info_scalars(info) == {"reward_hold": 1.5, "epsilon": 0.1, "force_closure": 1.0,
                                  "tendon_tension": 3.0}


def test_make_vec_env_reports_constructor_errors() -> None:
    with pytest.raises(ValueError, match="--n-envs"):
        envs.make_vec_env("Pendulum-v1", 0)
    with pytest.raises(ValueError, match=r"gym.make failed.*no_such_kwarg"):
        envs.make_vec_env("Pendulum-v1", 1, {"no_such_kwarg": 1})


def test_make_vec_env_wraps_each_worker_inside_its_monitor() -> None:
    from stable_baselines3.common.monitor import Monitor

    venv = envs.make_vec_env("Pendulum-v1", 2, vec_env="dummy", wrap=gym.wrappers.ClipAction)
    try:
        for worker in venv.envs:
            assert isinstance(worker, Monitor)
            assert isinstance(worker.env, gym.wrappers.ClipAction)
    finally:
        venv.close()

    class FailingWrap:
        closed = False

        def __call__(self, env: gym.Env) -> gym.Env:
            env.close = lambda: setattr(self, "closed", True)
            raise RuntimeError("bad wrapper")

    failing = FailingWrap()
    with pytest.raises(RuntimeError, match="bad wrapper"):
        envs.make_vec_env("Pendulum-v1", 1, vec_env="dummy", wrap=failing)
    assert failing.closed  # the env built before the failing wrapper is closed again


# --------------------------------------------------------------------------- hyperparameters
def test_shipped_hyperparameters_resolve() -> None:
    import torch.nn as nn

    from train.hyperparams import DEFAULT_HYPERPARAMS, LinearSchedule, load_hyperparams
    from train.hyperparams import resolve_hyperparams as resolve

    for env_id in ("Pendulum-v1", "grasp_env/GraspCylinder-v0", "grasp_env/GraspPyramid-v0"):
        hp = resolve(load_hyperparams(DEFAULT_HYPERPARAMS, env_id))
        assert hp.n_envs and hp.n_timesteps and hp.ppo_kwargs["policy"] == "MlpPolicy"
        assert hp.ppo_kwargs["policy_kwargs"]["activation_fn"] is nn.Tanh
        assert hp.ppo_kwargs["n_steps"] * hp.n_envs % hp.ppo_kwargs["batch_size"] == 0
    grasp = resolve(load_hyperparams(DEFAULT_HYPERPARAMS, "module:grasp_env/GraspPyramid-v0"))
    assert grasp.normalize["norm_obs"] and grasp.normalize["norm_reward"]
    assert grasp.ppo_kwargs["policy_kwargs"]["net_arch"] == {"pi": [256, 256], "vf": [256, 256]}
    lr = grasp.ppo_kwargs["learning_rate"]
    assert isinstance(lr, LinearSchedule) and lr(1.0) == 3e-4 and lr(0.5) == 1.5e-4
    assert grasp.n_timesteps <= 2_000_000


@pytest.mark.parametrize("override, needle", [
    ({"gama": 0.9}, "gama"),
    ({"policy_kwargs": "__import__('os').system('true')"}, "never evaluated"),
    ({"policy_kwargs": "dict(activation_fn=nn.Sigmoid)"}, "nn.Sigmoid"),
    ({"policy_kwargs": "dict(net_arch=[64], optimizer_class=th.optim.SGD)"}, "th.optim.SGD"),
    ({"policy_kwargs": "dict(**x)"}, "not allowed"),
    ({"policy_kwargs": "dict(net_arch=[64]"}, "not a Python literal"),
    ({"policy_kwargs": "[64]"}, "must be a dict"),
    ({"learning_rate": -1}, r"learning_rate must be in \(0, inf\)"),
    ({"learning_rate": "lin_0"}, "learning_rate"),
    ({"gamma": 1.5}, r"gamma must be in \(0, 1\]"),
    ({"gae_lambda": float("nan")}, "gae_lambda"),
    ({"clip_range": 0}, "clip_range"),
    ({"n_envs": 100_000}, "n_envs"),
    ({"policy_kwargs": {"net_arch": [64, "x"]}}, "net_arch"),
    ({"policy_kwargs": {"net_arch": {"pi": [8]}}}, "pi and vf"),
    ({"policy_kwargs": {"optimizer_class": "SGD"}}, "optimizer_class"),
    ({"learning_rate": "exp_1e-3"}, "learning_rate"),
    ({"n_steps": 0}, "n_steps"),
    ({"n_steps": True}, "n_steps"),
    ({"policy": "CnnPolicy"}, "CnnPolicy"),
    ({"normalize": {"norm_obz": True}}, "norm_obz"),
    ({"n_envs": -2}, "n_envs"),
])
def test_bad_hyperparameters_are_rejected(override: dict, needle: str) -> None:
    from train.hyperparams import DEFAULT_HYPERPARAMS, load_hyperparams, resolve_hyperparams

    raw = load_hyperparams(DEFAULT_HYPERPARAMS, "Pendulum-v1", override)
    with pytest.raises(ValueError, match=needle):
        resolve_hyperparams(raw)


def test_zoo_policy_kwargs_string_is_parsed_like_the_mapping() -> None:
    """rl-zoo3's ``policy_kwargs`` string (which the zoo evals) gives the same SB3 arguments
    as the YAML mapping form, without being evaluated."""
    import torch.nn as nn

    from train.hyperparams import parse_zoo_policy_kwargs, resolve_hyperparams

    text = ("dict(net_arch=dict(pi=[256, 256], vf=[256, 256]), activation_fn=nn.ReLU, "
            "log_std_init=-2.5, ortho_init=True)")
    assert parse_zoo_policy_kwargs(text) == {
        "net_arch": {"pi": [256, 256], "vf": [256, 256]}, "activation_fn": "relu",
        "log_std_init": -2.5, "ortho_init": True}
    mapping = {"net_arch": {"pi": [256, 256], "vf": [256, 256]}, "activation_fn": "relu",
               "log_std_init": -2.5, "ortho_init": True}
    a = resolve_hyperparams({"policy_kwargs": text}).ppo_kwargs["policy_kwargs"]
    b = resolve_hyperparams({"policy_kwargs": mapping}).ppo_kwargs["policy_kwargs"]
    assert a == b and a["activation_fn"] is nn.ReLU
    assert parse_zoo_policy_kwargs("{'net_arch': [8], 'activation_fn': torch.nn.Tanh}") == {
        "net_arch": [8], "activation_fn": "tanh"}


def test_hyperparameter_file_errors(tmp_path: Path) -> None:
    from train.hyperparams import load_hyperparams

    (tmp_path / "h.yml").write_text("Pendulum-v1: [1, 2]\n")
    with pytest.raises(ValueError, match="no entry for env 'Foo-v0'"):
        load_hyperparams(tmp_path / "h.yml", "Foo-v0")
    with pytest.raises(ValueError, match="must be a mapping"):
        load_hyperparams(tmp_path / "h.yml", "Pendulum-v1")
    (tmp_path / "bad.yml").write_text("a: [1,\n")
    with pytest.raises(ValueError, match="bad.yml is not valid YAML"):
        load_hyperparams(tmp_path / "bad.yml", "a")


# --------------------------------------------------------------------------- registry
def test_agent_registry_and_plugin_discovery(tmp_path: Path, monkeypatch) -> None:
    import agents
    from agents import policies

    plugin_dir = tmp_path / "plugins"
    plugin_dir.mkdir()
    (plugin_dir / "zz_test_good.py").write_text(textwrap.dedent("""
        import numpy as np
        from agents.policies import register_agent

        class Zero:
            def __init__(self, env):
                self.shape = env.action_space.shape
            def predict(self, obs, deterministic=True):
                return np.zeros(self.shape)

        register_agent("zz_zero", lambda env, checkpoint=None, seed=0: Zero(env))
    """))
    (plugin_dir / "zz_test_broken.py").write_text("import grasp_env_that_does_not_exist\n")
    # Discover the real plugins first: discovery imports modules once (sys.modules), so a
    # registry restored after this test must already hold them, or later tests lose them.
    policies.available_agents()
    monkeypatch.setattr(agents, "__path__", [*agents.__path__, str(plugin_dir)])
    monkeypatch.setattr(policies, "REGISTRY", policies.REGISTRY.copy())
    env = gym.make("Pendulum-v1")
    names = policies.available_agents()
    assert {"random", "ppo", "zz_zero"} <= set(names)
    assert np.all(policies.make_agent("zz_zero", env).predict(np.zeros(3)) == 0)
    with pytest.raises(ValueError, match=r"unknown agent 'nope'.*random.*zz_test_broken"):
        policies.make_agent("nope", env)
    with pytest.raises(ValueError, match="already registered"):
        policies.register_agent("random", lambda env, **kw: None)
    with pytest.raises(ValueError, match="agent name"):
        policies.register_agent("two words", lambda env, **kw: None)
    rnd = policies.make_agent("random", env, seed=3)
    again = policies.make_agent("random", env, seed=3)
    a = [rnd.predict(None) for _ in range(5)]
    b = [again.predict(None) for _ in range(5)]
    np.testing.assert_array_equal(a, b)
    assert all(env.action_space.contains(x) for x in a)


def test_importing_agents_is_light() -> None:
    code = ("import sys, agents, agents.policies; "
            "print(any(m.startswith(('stable_baselines3', 'torch', 'mujoco', 'numba')) "
            "for m in sys.modules))")
    out = subprocess.run([sys.executable, "-c", code], cwd=REPO, capture_output=True,
                         text=True, env=dict(os.environ))
    assert out.returncode == 0, out.stderr
    assert out.stdout.strip() == "False"


# --------------------------------------------------------------------------- CLI plumbing
@dataclasses.dataclass
class _Cfg:
    name: str = dataclasses.field(metadata={"help": "the name"})
    n: int | None = dataclasses.field(default=None, metadata={"help": "a count"})
    flag: bool = dataclasses.field(default=True, metadata={"help": "a switch"})
    items: list[str] = dataclasses.field(default_factory=list, metadata={"help": "repeat"})


def test_dataclass_parser_types_and_given_fields() -> None:
    cfg, given = argparse_bridge.parse_dataclass(
        _Cfg, ["--name", "x", "--no-flag", "--items", "a", "--items=b"], "p", "d")
    assert cfg == _Cfg(name="x", n=None, flag=False, items=["a", "b"])
    assert given == {"name", "flag", "items"}
    cfg, given = argparse_bridge.parse_dataclass(_Cfg, ["--name", "y", "--n", "3"], "p", "d")
    assert cfg.n == 3 and cfg.items == [] and cfg.flag is True and given == {"name", "n"}
    with pytest.raises(SystemExit):
        argparse_bridge.parse_dataclass(_Cfg, ["--n", "3"], "p", "d")  # --name is required
    with pytest.raises(SystemExit):
        # no abbreviations
        argparse_bridge.parse_dataclass(_Cfg, ["--name", "x", "--na", "z"], "p", "d")


def test_run_cli_turns_usage_errors_into_one_line(capsys) -> None:
    def main(argv):
        raise errors.UsageError("bad --thing\nsecond line")

    assert errors.run_cli(main, []) == 2
    assert capsys.readouterr().err == "error: bad --thing second line\n"

    def buggy(argv):
        raise ValueError("an internal bug")

    with pytest.raises(ValueError, match="internal bug"):  # bugs keep their traceback
        errors.run_cli(buggy, [])


def test_collect_versions_has_the_packages() -> None:
    v = provenance.collect_versions()
    json.dumps(v)
    for key in ("python", "numpy", "torch", "stable_baselines3", "gymnasium", "mujoco"):
        assert v[key], key


# --------------------------------------------------------------------------- process setup
_MUJOCO_WARNING_SCRIPT = """
import logging, sys
import mujoco
sys.path.insert(0, {repo!r})
from run_tools.runtime import route_mujoco_warnings
records = []
handler = logging.Handler()
handler.emit = records.append
logging.getLogger("grasp_env.mujoco").addHandler(handler)
route_mujoco_warnings({log!r})
model = mujoco.MjModel.from_xml_string(
    '<mujoco><worldbody><body><joint type="slide"/><geom size=".1"/></body></worldbody>'
    '</mujoco>')
data = mujoco.MjData(model)
data.qvel[:] = 1e300  # MuJoCo warns: huge value in QVEL, the simulation is unstable
mujoco.mj_step(model, data)
print(records[0].getMessage())
"""


def test_mujoco_warnings_go_to_logging_not_the_working_directory(tmp_path: Path) -> None:
    log = tmp_path / "run" / "mujoco_warnings.log"
    script = _MUJOCO_WARNING_SCRIPT.format(repo=str(REPO), log=str(log))
    proc = subprocess.run([sys.executable, "-c", script], cwd=tmp_path, capture_output=True,
                          text=True, timeout=60)
    assert proc.returncode == 0, proc.stderr
    assert "QVEL" in proc.stdout and "unstable" in proc.stdout
    assert not (tmp_path / "MUJOCO_LOG.TXT").exists()
    assert "WARNING" not in proc.stdout.replace(proc.stdout.splitlines()[-1], "")
    assert "QVEL" in log.read_text()


def test_env_factory_in_a_worker_ignores_interrupts_and_routes_mujoco_warnings(
    tmp_path: Path,
) -> None:
    """SB3 workers run EnvFactory; there Ctrl-C is left to the main process (no worker
    tracebacks) and MuJoCo's warnings go to the logger."""
    code = textwrap.dedent("""
        import multiprocessing as mp, signal, sys
        sys.path.insert(0, %r)

        def worker(q):
            from run_tools.envs import EnvFactory
            import mujoco
            EnvFactory("Pendulum-v1")().close()
            q.put((signal.getsignal(signal.SIGINT) is signal.SIG_IGN,
                   signal.getsignal(signal.SIGTERM) is signal.SIG_IGN,
                   mujoco.get_mju_user_warning() is not None))

        if __name__ == "__main__":
            from run_tools.envs import EnvFactory
            before = signal.getsignal(signal.SIGINT)  # SIG_IGN when started in the background
            EnvFactory("Pendulum-v1")().close()  # in the main process: handlers untouched
            main_ok = signal.getsignal(signal.SIGINT) is before
            ctx = mp.get_context("fork")  # any child counts as a worker; fork is quick
            q = ctx.Queue()
            p = ctx.Process(target=worker, args=(q,))
            p.start()
            print(main_ok, *q.get(timeout=60))
            p.join()
    """) % str(REPO)
    script = tmp_path / "factory_probe.py"  # a file: forkserver workers import __main__
    script.write_text(code)
    proc = subprocess.run([sys.executable, str(script)], capture_output=True, text=True,
                          timeout=120, cwd=tmp_path)
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout.split() == ["True", "True", "True", "True"], proc.stdout


def test_check_device_names_the_flag() -> None:
    from run_tools.runtime import check_device

    assert check_device("cpu") == "cpu" and check_device("auto") == "auto"
    with pytest.raises(errors.UsageError, match="--device: 'bogus' is not a torch device"):
        check_device("bogus")
    import torch

    if not torch.cuda.is_available():
        with pytest.raises(errors.UsageError, match="CUDA is not available"):
            check_device("cuda:0")


def test_statistics_pickled_under_the_old_package_name_still_load():
    """The shipped lift baselines' statistics were pickled when the package was named
    cli_toolbox; they load with the class under its current module."""
    from run_tools.checkpoints import load_vecnormalize
    from run_tools.normalization import FrozenRunningMeanStd

    path = Path(__file__).resolve().parents[1] / "agents/baselines/LiftCylinder-v0"
    raw = (path / "best_vecnormalize.pkl").read_bytes()
    assert b"cli_toolbox.normalization" in raw
    stats = load_vecnormalize(path / "best_vecnormalize.pkl")
    assert isinstance(stats.obs_rms, FrozenRunningMeanStd)


def test_a_render_mode_that_is_not_a_name_is_a_usage_error():
    """gymnasium's make would fail inside itself with an AttributeError."""
    from run_tools.envs import make_env

    with pytest.raises(errors.UsageError, match="render_mode=0: a render mode is a name"):
        make_env("Pendulum-v1", {"render_mode": 0})
    make_env("Pendulum-v1", {"render_mode": None}).close()
