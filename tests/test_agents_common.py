"""Tests of the shared train/eval helpers, hyperparameter parsing and the agent registry."""

from __future__ import annotations

import dataclasses
import json
import os
import signal
import subprocess
import sys
import textwrap
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest

from agents import common
from agents.common import (
    CheckpointError,
    atomic_write,
    atomic_write_text,
    check_spaces,
    ensure_env_registered,
    eval_episode_seeds,
    info_scalars,
    parse_key_values,
    save_model_atomic,
    save_vecnormalize_atomic,
    train_env_seed,
    validation_seed,
)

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


def test_atomic_write_survives_a_kill_mid_write(tmp_path: Path) -> None:
    target = tmp_path / "ckpt.zip"
    target.write_bytes(b"previous checkpoint")
    script = textwrap.dedent(f"""
        import os, signal, sys
        sys.path.insert(0, {str(REPO)!r})
        from agents.common import atomic_write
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
        common.load_vecnormalize(tmp_path / "bad.pkl")
    with pytest.raises(CheckpointError, match=r"m\.zip expects observation space Box\(3,\)"):
        load_sb3_agent(good, gym.make("MountainCarContinuous-v0"), env_id="MountainCar")
    with pytest.raises(CheckpointError, match="action space"):
        check_spaces(model.observation_space, gym.spaces.Box(-1, 1, (2,)),
                     gym.make("Pendulum-v1"), "x.zip", "Pendulum-v1")
    venv.close()


# --------------------------------------------------------------------------- seeds and envs
def test_seed_blocks_are_disjoint() -> None:
    top = common.MAX_SEED - 1
    max_train = train_env_seed(top, common.MAX_SESSIONS - 1) + common.MAX_ENVS - 1
    assert max_train < validation_seed(0)
    assert validation_seed(top) + common.MAX_ENVS < eval_episode_seeds(0, 1)[0]
    # Distinct run seeds never share training or evaluation seeds.
    a, b = eval_episode_seeds(0, common.MAX_EVAL_EPISODES), eval_episode_seeds(1, 3)
    assert a[-1] < b[0]
    assert train_env_seed(0, 1) - train_env_seed(0, 0) >= common.MAX_ENVS
    assert train_env_seed(1, 0) > train_env_seed(0, common.MAX_SESSIONS - 1) + common.MAX_ENVS - 1
    for bad in (-1, common.MAX_SEED, 1.5, True):
        with pytest.raises(ValueError, match="--seed"):
            common.check_seed(bad)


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
        common.make_vec_env("Pendulum-v1", 0)
    with pytest.raises(ValueError, match=r"gym.make failed.*no_such_kwarg"):
        common.make_vec_env("Pendulum-v1", 1, {"no_such_kwarg": 1})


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
    ({"policy_kwargs": "dict(net_arch=[64])"}, "never evaluated"),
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
    monkeypatch.setattr(policies, "_DISCOVERED", False)
    monkeypatch.setattr(policies, "_REGISTRY", dict(policies._REGISTRY))
    monkeypatch.setattr(policies, "_PLUGIN_ERRORS", {})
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
    code = ("import sys, agents, agents.common; "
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
    cfg, given = common.parse_dataclass(
        _Cfg, ["--name", "x", "--no-flag", "--items", "a", "--items=b"], "p", "d")
    assert cfg == _Cfg(name="x", n=None, flag=False, items=["a", "b"])
    assert given == {"name", "flag", "items"}
    cfg, given = common.parse_dataclass(_Cfg, ["--name", "y", "--n", "3"], "p", "d")
    assert cfg.n == 3 and cfg.items == [] and cfg.flag is True and given == {"name", "n"}
    with pytest.raises(SystemExit):
        common.parse_dataclass(_Cfg, ["--n", "3"], "p", "d")  # --name is required
    with pytest.raises(SystemExit):
        common.parse_dataclass(_Cfg, ["--name", "x", "--na", "z"], "p", "d")  # no abbreviations


def test_run_cli_turns_usage_errors_into_one_line(capsys) -> None:
    def main(argv):
        raise common.UsageError("bad --thing\nsecond line")

    assert common.run_cli(main, []) == 2
    assert capsys.readouterr().err == "error: bad --thing second line\n"

    def buggy(argv):
        raise ValueError("an internal bug")

    with pytest.raises(ValueError, match="internal bug"):  # bugs keep their traceback
        common.run_cli(buggy, [])


def test_collect_versions_has_the_packages() -> None:
    v = common.collect_versions()
    json.dumps(v)
    for key in ("python", "numpy", "torch", "stable_baselines3", "gymnasium", "mujoco"):
        assert v[key], key
