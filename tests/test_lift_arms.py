"""The lift ablation's reward arms (``benchmarks.lift_arms``) and the lift task's reward
gate and success term they are made of: each arm's env passes the checkers, its reward is
the sum of its terms, the gates open and close as defined on a scripted lift, the sparse arm
pays only a success, bad gate arguments raise naming themselves, configs pickled before
these arguments existed still fit, each arm's training command (the shipped reward's is
the staged config's own runs', the reference's the reference run's) and archive name."""

from __future__ import annotations

import pickle
import shlex
import warnings
from pathlib import Path

import gymnasium as gym
import mujoco
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env as gym_check_env

import grasp_env  # noqa: F401  (registers the ids)
from benchmarks import lift_arms, lift_learning
from grasp_env.envs.info import REWARD_PREFIX
from grasp_env.tasks import lift
from grasp_env.tasks.rewards import (
    RewardGate,
    contact_gate,
    finger_normal_forces,
    load_margin_gate,
)
from run_tools.argparse_bridge import parse_key_values

ENV = lift_arms.ENV_ID
ROOT = Path(__file__).resolve().parents[1]
#: A scripted cylinder lift that succeeds (the golden recording's first scripted seed).
LIFT_SEED = 8_005_000


def test_the_arms_are_the_ablation_and_compare_with_no_analytic():
    assert lift_arms.arm_names() == ("default", "gate_load_margin", "gate_contacts",
                                     "no_analytic", "sparse")
    assert (ENV, lift_arms.CONFIG) == ("grasp_env/LiftCylinder-v1",
                                       "agents/hyperparams/ppo_lift_staged.yml")
    # the v1 id carries the physics: the arm's kwargs are all a run passes to gym.make
    assert lift_arms.config_env_kwargs() == {}
    assert lift_arms.ARMS["default"].env_kwargs == {}
    weights = dict(lift_arms.ARMS["no_analytic"].env_kwargs)
    assert {k.removesuffix("_weight") for k in weights} == {
        "approach", "closure", "force_closure", "equilibrium", "effort"}
    assert set(weights.values()) == {0.0}
    sparse = lift_arms.ARMS["sparse"].env_kwargs
    assert sparse["success_weight"] == lift_arms.SPARSE_SUCCESS_WEIGHT > 0
    assert all(sparse.get(f"{t}_weight", lift.DEFAULT_WEIGHTS[t]) == 0.0
               for t in lift.REWARD_TERMS if t != "success")


def test_each_arm_has_its_archive_name_and_the_report_compares_those():
    assert [lift_arms.archive_arm(a) for a in lift_arms.arm_names()] == [
        "staged", "staged_gate_load_margin", "staged_gate_contacts", "staged_no_analytic",
        "staged_sparse"]
    assert lift_arms.ABLATION_ARMS == tuple(map(lift_arms.archive_arm, lift_arms.arm_names()))
    assert lift_learning.REFERENCE_ARM == lift_arms.REFERENCE_ARM == "staged_no_analytic"
    assert lift_learning.compared_arms()[0] == lift_arms.ABLATION_ARMS
    with pytest.raises(KeyError, match="unknown arm"):
        lift_arms.archive_arm("staged")


@pytest.mark.parametrize("arm", lift_arms.arm_names())
def test_each_arm_passes_the_env_checkers(arm):
    from stable_baselines3.common.env_checker import check_env

    env = gym.make(ENV, **lift_arms.ARMS[arm].env_kwargs)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        gym_check_env(env.unwrapped, skip_render_check=True)
        check_env(env, warn=True)
    assert [str(w.message) for w in caught] == []
    env.close()


def _mujoco_finger_forces(env) -> np.ndarray:
    """Per-finger summed normal force of the hand-object contacts, by mj_contactForce."""
    m, d, ids = env.model, env.data, env.ids
    out = np.zeros(ids.n_fingers)
    force = np.zeros(6)
    for i in range(d.ncon):
        c = d.contact[i]
        g1, g2 = int(c.geom[0]), int(c.geom[1])
        hand = g2 if ids.object_geom_mask[g1] else g1 if ids.object_geom_mask[g2] else -1
        if hand < 0 or c.efc_address < 0 or c.exclude != 0:
            continue
        finger = int(ids.geom_finger[hand])
        if 0 <= finger < ids.n_fingers:
            mujoco.mj_contactForce(m, d, i, force)
            out[finger] += force[0]
    return out


@pytest.fixture(scope="module")
def scripted_lift():
    """One scripted cylinder lift, stepped with the same actions in every arm's env:
    per arm, a list of (obs, reward, terminated, truncated, info, gate_open, finger forces
    by MuJoCo, the task's finger forces) per step."""
    from agents.scripted_lift import ScriptedLiftAgent

    envs = {arm: gym.make(ENV, **a.env_kwargs) for arm, a in lift_arms.ARMS.items()}
    first = envs["default"]
    out = {arm: [] for arm in envs}
    obs = {arm: env.reset(seed=LIFT_SEED) for arm, env in envs.items()}
    agent = ScriptedLiftAgent(first)
    agent.reset(*obs["default"])
    now, done = obs["default"][0], False
    while not done:
        action = agent.predict(now)
        for arm, env in envs.items():
            step = env.step(action)
            task = env.unwrapped.task
            out[arm].append((*step, task.gate_open, _mujoco_finger_forces(env.unwrapped),
                             task.finger_forces()))
        now = out["default"][-1][0]
        done = out["default"][-1][2] or out["default"][-1][3]
    for env in envs.values():
        env.close()
    return out


def test_a_reward_arm_changes_the_reward_only(scripted_lift):
    base = scripted_lift["default"]
    assert base[-1][4]["is_success"] and not base[-1][2]
    for steps in scripted_lift.values():
        assert len(steps) == len(base)
        for (obs, *_), (want, *_) in zip(steps, base, strict=True):
            np.testing.assert_array_equal(obs, want)


@pytest.mark.parametrize("arm", lift_arms.arm_names())
def test_reward_is_the_sum_of_the_arms_terms(arm, scripted_lift):
    env = gym.make(ENV, **lift_arms.ARMS[arm].env_kwargs)
    weights = env.unwrapped.weights
    env.reset(seed=3)
    rng = np.random.default_rng(3)
    random_steps = [env.step(rng.uniform(-1, 1, 22).astype(np.float32)) for _ in range(20)]
    env.close()
    want_keys = {*lift.STEP_INFO_KEYS, *(REWARD_PREFIX + t for t in lift.REWARD_TERMS)}
    for _, r, _, _, info, *_ in [*random_steps, *scripted_lift[arm]]:
        assert set(info) == want_keys
        assert r == sum(info[REWARD_PREFIX + t] for t in lift.REWARD_TERMS)
        for t in lift.REWARD_TERMS:
            if weights[t] == 0.0:
                assert info[REWARD_PREFIX + t] == 0.0


@pytest.mark.parametrize("arm", ["gate_load_margin", "gate_contacts"])
def test_a_gate_zeroes_lift_and_hold_exactly_where_it_is_closed(arm, scripted_lift):
    gate_kwargs = lift_arms.ARMS[arm].env_kwargs
    gated, base = scripted_lift[arm], scripted_lift["default"]
    opened = []
    for (_, _, _, _, info, is_open, forces, _), (_, _, _, _, want, *_) in zip(gated, base,
                                                                              strict=True):
        if arm == "gate_load_margin":
            assert is_open == (info["load_margin"] >= gate_kwargs["lift_gate_margin"])
        else:
            pressing = forces > gate_kwargs["lift_gate_force"]
            assert is_open == (bool(pressing[lift.THUMB]) and pressing.sum() >= 2)
        for t in lift.REWARD_TERMS:
            expect = want[REWARD_PREFIX + t] if (is_open or t not in lift.GATED_TERMS) else 0.0
            assert info[REWARD_PREFIX + t] == expect, t
        opened.append(is_open)
    touched = np.array([s[4]["contact_count"] > 0 for s in gated]).cumsum() > 0
    at_height = np.array([s[4]["reward_hold"] != 0.0 for s in base])
    assert at_height.any() and not any(np.array(opened)[~touched])  # shut before the grasp
    assert all(np.array(opened)[at_height])  # open while this grasp carries the cylinder
    assert max(s[4]["reward_lift"] for s in gated) == max(s[4]["reward_lift"] for s in base)


def test_the_contacts_gate_reads_the_contacts_the_mechanics_read(scripted_lift):
    steps = scripted_lift["default"]
    for *_, by_mujoco, by_task in steps:
        np.testing.assert_allclose(by_task, by_mujoco, rtol=1e-9, atol=1e-9)
    assert not steps[0][-1].any()  # the hand starts away from the object
    assert max(int((s[-1] > 1.0).sum()) for s in steps) >= 2


def test_a_thumb_alone_or_fingers_without_the_thumb_do_not_open_the_contacts_gate():
    thumb = lift.THUMB
    assert thumb == 0
    alone = np.array([8.0, 0.0, 0.0, 0.0])
    assert not contact_gate(alone, thumb, 1.0)
    assert not contact_gate(np.array([0.0, 5.0, 5.0, 5.0]), thumb, 1.0)
    assert not contact_gate(np.array([1.0, 3.0, 0.0, 0.0]), thumb, 1.0)  # > 1 N, not >=
    assert contact_gate(np.array([1.5, 0.0, 0.0, 1.01]), thumb, 1.0)
    # a palm contact (index n_fingers) is no finger: a thumb and the palm stay shut
    forces = finger_normal_forces(np.array([0, 4, 0]), np.array([3.0, 50.0, 0.5]), 4)
    np.testing.assert_array_equal(forces, [3.5, 0.0, 0.0, 0.0])
    gate = RewardGate("contacts", force=1.0)
    assert not gate.is_open(5.0, forces) and gate.reads_contacts
    with pytest.raises(ValueError, match="per-finger"):
        gate.is_open(5.0, None)


def test_the_load_margin_gate_opens_at_its_threshold_and_never_on_nan():
    assert load_margin_gate(0.0, 0.0) and not load_margin_gate(-1e-12, 0.0)
    assert not load_margin_gate(float("nan"), -0.5) and not load_margin_gate(-1.0, -0.99)
    assert RewardGate("load_margin", margin=0.5).is_open(0.5, None)
    assert RewardGate().is_open(float("nan"), None)  # "none" is always open


def test_the_sparse_arm_pays_one_success_on_the_last_step(scripted_lift):
    steps = scripted_lift["sparse"]
    rewards = [r for _, r, *_ in steps]
    assert rewards[-1] == lift_arms.SPARSE_SUCCESS_WEIGHT
    assert rewards[:-1] == [0.0] * (len(steps) - 1)
    assert all(s[4]["reward_success"] == 0.0 for s in scripted_lift["default"])


@pytest.mark.parametrize(("kwargs", "match"), [
    ({"lift_gate": "margin"}, "lift_gate must be one of 'none', 'load_margin', 'contacts'"),
    ({"lift_gate": None}, "lift_gate must be one of"),
    ({"lift_gate_margin": 0.5}, "lift_gate_margin applies only with lift_gate='load_margin'"),
    ({"lift_gate": "load_margin", "lift_gate_force": 2.0}, "lift_gate_force applies only"),
    ({"lift_gate": "load_margin", "lift_gate_margin": -1.0}, "lift_gate_margin must be > -1"),
    ({"lift_gate": "load_margin", "lift_gate_margin": 1e3}, "lift_gate_margin must be <="),
    ({"lift_gate": "load_margin", "lift_gate_margin": "0"}, "lift_gate_margin must be a real"),
    ({"lift_gate": "contacts", "lift_gate_force": -0.1}, "lift_gate_force must be >= 0"),
    ({"lift_gate": "contacts", "lift_gate_force": float("nan")}, "lift_gate_force must be "
                                                                 "finite"),
    ({"lift_gate": "contacts", "lift_gate_force": True}, "lift_gate_force must be a real"),
])
def test_bad_gate_arguments_raise_naming_themselves(kwargs, match):
    with pytest.raises(ValueError, match=match):
        gym.make(ENV, **kwargs)


def test_a_config_pickled_before_the_gate_and_success_existed_fits_the_env():
    env = gym.make(ENV)
    config = env.unwrapped.config
    env.close()
    old = dict(config.__dict__)
    del old["reward_gate"]
    old["weights"] = {k: v for k, v in config.weights.items() if k != "success"}
    before = object.__new__(lift.LiftConfig)
    before.__dict__.update(old)
    restored = pickle.loads(pickle.dumps(before))
    assert restored == config and restored.reward_gate == RewardGate()
    gated = gym.make(ENV, lift_gate="load_margin")
    assert pickle.loads(pickle.dumps(gated.unwrapped.config)) == gated.unwrapped.config
    gated.close()


@pytest.mark.parametrize("arm", lift_arms.arm_names())
def test_the_train_command_of_an_arm(arm, tmp_path):
    cmd = lift_arms.train_command(arm, 2, tmp_path)
    assert cmd[:3] == ["python", "-m", "train"]

    def value(flag):
        return cmd[cmd.index(flag) + 1]

    run = "staged_s2" if arm == "default" else f"{arm}_s2"
    assert value("--env") == ENV and value("--hyperparams") == lift_arms.CONFIG
    assert value("--seed") == "2" and value("--run-dir") == str(tmp_path / run)
    assert value("--timesteps") == str(lift_arms.BUDGET) == "1500000"
    assert value("--eval-freq") == value("--checkpoint-freq") == "100000"
    assert value("--eval-episodes") == "50" and value("--vec-env") == "subproc"
    given = [cmd[i + 1] for i, c in enumerate(cmd) if c == "--env-kwargs"]
    assert parse_key_values(given, "--env-kwargs") == dict(lift_arms.ARMS[arm].env_kwargs)
    with pytest.raises(KeyError, match="unknown arm"):
        lift_arms.train_command("hold_only", 0)
    with pytest.raises(KeyError, match="unknown arm 'hold_only'"):
        lift_arms.run_folder("hold_only", 0)


def test_the_probe_counts_where_the_gates_open():
    successes, counts = lift_arms.gate_probe(1, seed=LIFT_SEED, env_kwargs={})
    assert successes == 1 and set(counts) == {"gate_load_margin", "gate_contacts"}
    for c in counts.values():
        assert c.before_contact > 0 and c.open_before_contact == 0
        assert c.at_height > 0 and c.open_at_height == c.at_height
        assert c.never_open_at_height == 0


@pytest.mark.parametrize("seed", [1, 2])
def test_the_shipped_reward_arm_is_the_staged_arm_already_archived(seed):
    """Arm (a)'s command is, flag for flag, the one the staged arm's archived runs trained
    with (their command.txt's first line; later lines are resumes), with no env kwargs."""
    folder = lift_learning.archive_folder(ROOT / lift_learning.ARCHIVE, ENV, "staged", seed)
    first = (folder / "command.txt").read_text().splitlines()[0]
    assert first == shlex.join(lift_arms.train_command("default", seed))
    assert lift_learning.summarise_run(folder).env_kwargs == {}


def test_the_reference_arm_command_is_the_reference_run():
    want = ("python -m train --env grasp_env/LiftCylinder-v1 --hyperparams "
            "agents/hyperparams/ppo_lift_staged.yml --seed 1 --timesteps 1500000 --eval-freq "
            "100000 --eval-episodes 50 --checkpoint-freq 100000 --run-dir "
            "runs/lift_scratch/no_analytic_s1 --vec-env subproc --no-progress-bar "
            "--env-kwargs approach_weight=0.0 --env-kwargs closure_weight=0.0 --env-kwargs "
            "force_closure_weight=0.0 --env-kwargs equilibrium_weight=0.0 --env-kwargs "
            "effort_weight=0.0")
    assert shlex.join(lift_arms.train_command("no_analytic", 1)) == want


def test_the_listing_trains_every_arm_but_the_staged_arms_runs(capsys):
    assert lift_arms.main(["--seeds", "0", "1"]) == 0
    lines = capsys.readouterr().out.splitlines()
    runs = [ln for ln in lines if not ln.startswith("#")]
    assert len(runs) == 2 * (len(lift_arms.ARMS) - 1)
    assert all(ln.endswith(" 2>&1 &") and "--vec-env subproc" in ln for ln in runs)
    assert not any("staged_s" in ln for ln in runs)
    for seed in (0, 1):
        i = lines.index(f"#   {shlex.join(lift_arms.train_command('default', seed))}")
        assert "is the staged arm's run" in lines[i - 1] and "not trained again" in lines[i - 1]
    assert ("#   then: python -m benchmarks.lift_learning held-out "
            "runs/lift_scratch/sparse_s1 --arm staged_sparse --episodes 200") in lines
    assert lift_arms.main(["--arm", "gate_contacts", "--seeds", "3", "--vec-env", "dummy"]) == 0
    only = capsys.readouterr().out.splitlines()
    assert [ln for ln in only if not ln.startswith("#")] == [
        shlex.join(lift_arms.train_command("gate_contacts", 3, vec_env="dummy"))
        + " > runs/lift_scratch/gate_contacts_s3.log 2>&1 &"]
