"""The metric-validity benchmark's lift mix and moments: the wrist-height definition of the
moment the hand starts to lift, the slots of the learned policies, the record cache."""

import argparse
import json
from pathlib import Path

import numpy as np
import pytest

from benchmarks import metric_validity

DT = 0.04  # s per env step of every registered id


def _heights(*segments):
    """A wrist height trace (m) from (steps, change per step) segments, starting at 0."""
    return np.cumsum(np.concatenate([np.full(n, step) for n, step in segments]))


def test_lift_start_is_the_last_step_before_the_climb():
    """Down to the table, a still close (0.05 mm jitter), then a 3 mm/step climb: the lift
    starts at the last still step; wrist_up is the last step below 5 mm over the lowest."""
    still = np.tile([5e-5, -5e-5], 5)
    height = np.concatenate([_heights((10, -0.01)), -0.1 + np.cumsum(still),
                             -0.1 + np.cumsum(np.full(10, 0.003))])
    assert metric_validity.lift_start_step(height, DT) == 19
    # the climb from step 20 on: 3, 6 mm above the lowest (-0.1 - 5e-5) at steps 20 and 21
    assert metric_validity.wrist_rise_step(height) == 20


def test_a_wrist_that_never_rises_5_mm_has_no_lift_start():
    down = _heights((20, -0.005))
    bob = np.concatenate([down, down[-1] + np.array([0.001, 0.003, 0.004, 0.001, 0.0])])
    for height in (down, bob):
        assert metric_validity.lift_start_step(height, DT) is None
        assert metric_validity.wrist_rise_step(height) is None


def test_a_slow_climb_is_not_traced_back():
    """A climb slower than LIFT_START_SPEED (0.2 mm/step = 5 mm/s) is not part of "the
    lift": both moments are the step before the 5 mm mark."""
    height = np.concatenate([_heights((5, -0.02)), -0.1 + np.cumsum(np.full(40, 0.0002))])
    assert metric_validity.wrist_rise_step(height) == 4 + 24
    assert metric_validity.lift_start_step(height, DT) == 4 + 24
    # the same climb at 1 mm/step is the lift, traced back to its start
    fast = np.concatenate([_heights((5, -0.02)), -0.1 + np.cumsum(np.full(10, 0.001))])
    assert metric_validity.lift_start_step(fast, DT) == 4


def test_the_lift_mix_keeps_the_scripted_slots_and_adds_ten_per_learned_policy():
    mix = metric_validity.lift_policy_mix()
    assert mix[:10] == metric_validity.LIFT_POLICY_BY_SLOT
    assert mix[10:] == ("ppo",) * 4 + ("ppo_noise_0.05",) * 2 + ("ppo_noise_0.1",) * 2 \
        + ("ppo_noise_0.2",) * 2
    two = metric_validity.lift_policy_mix(2)
    assert len(two) == 40 and two[:20] == mix and two[-1] == "run1_noise_0.2"
    assert metric_validity.learned_of("ppo") == ("ppo", 0.0)
    assert metric_validity.learned_of("run1_noise_0.1") == ("run1", 0.1)
    for slot in metric_validity.LIFT_POLICY_BY_SLOT + ("runner", "grip_noise_0.1"):
        assert metric_validity.learned_of(slot) is None
    paths = metric_validity.learned_paths("grasp_env/LiftPyramid-v1", (Path("runs/x"),))
    assert paths == {"ppo": metric_validity.LIFT_BASELINES["LiftPyramid"], "run0": Path("runs/x")}


def test_the_shipped_baselines_are_reported_as_trained_on_v0():
    path = metric_validity.LIFT_BASELINES["LiftCylinder"]
    assert metric_validity.learned_mismatch("grasp_env/LiftCylinder-v0", {}, path) is None
    problem = metric_validity.learned_mismatch("grasp_env/LiftCylinder-v1", {}, path)
    assert "LiftCylinder-v0" in problem and "LiftCylinder-v1" in problem


def test_a_scripted_and_a_learned_lift_episode_are_read_at_the_lift_start():
    """Episodes 9 (the reference as shipped) and 10 (the shipped PPO baseline, deterministic)
    of the v1 cylinder's mix: both read at the lift start, before the object has lifted off;
    the scripted one's lift start is the step after its close phase's last step (the step
    its lift is commanded on) and before wrist_up; the learned one has no phase moment."""
    records = metric_validity.run_lift_episodes("grasp_env/LiftCylinder-v1", 2, seed=0, start=9)
    scripted, learned = records
    assert (scripted["policy"], learned["policy"]) == ("scripted", "ppo")
    assert learned["params"] == {"tendon_noise": 0.0} and "grasped" not in learned
    assert scripted["lift_start_step"] == scripted["grasped_step"] + 1
    for r in records:
        assert r["lift_start_step"] <= r["wrist_up_step"]
        assert r["lift_start"]["object_rise"] < 0.02  # lift_off_height
        assert set(metric_validity.STEP_METRICS) <= set(r["lift_start"])
        assert ("lift_off" in r) == r["lifted"]
    assert metric_validity.moments_of("grasp_env/LiftCylinder-v1") == metric_validity.LIFT_MOMENTS
    rows = metric_validity.auc_table(records, boot=100, seed=0,
                                     moments=metric_validity.LIFT_MOMENTS)
    assert {row["moment"] for row in rows} <= set(metric_validity.LIFT_MOMENTS)
    assert "\n".join(metric_validity.lift_diagnostics(records)).count("ppo:") == 1


def test_records_of_an_older_mix_are_not_served_from_the_cache(tmp_path, monkeypatch):
    """A cached file of the previous record format (scripted-only mix) is rerun, and the
    configuration names the mix and the --policy-run paths."""
    args = argparse.Namespace(out=tmp_path, episodes=1, seed=0, kwargs={}, fresh=False,
                              policy_run=[])
    stale = {"config": {"version": metric_validity.VERSION - 1, "episodes": 1, "seed": 0},
             "records": [{"episode": 0, "policy": "stale"}]}
    (tmp_path / "LiftPyramid-v1.json").write_text(json.dumps(stale))
    records = metric_validity.cached_records("grasp_env/LiftPyramid-v1", args)
    assert [r["policy"] for r in records] == ["grip_perturbed"]
    config = json.loads((tmp_path / "LiftPyramid-v1.json").read_text())["config"]
    assert config["mix"] == list(metric_validity.lift_policy_mix()) and config["policy_runs"] == []
    # the same configuration is served from the cache, without running an episode
    def no_run(*args, **kwargs):
        raise AssertionError("the cache was not used")

    monkeypatch.setattr(metric_validity, "run_lift_episodes", no_run)
    again = metric_validity.cached_records("grasp_env/LiftPyramid-v1", args)
    assert [r["episode"] for r in again] == [0] and again[0]["success"] == records[0]["success"]
    args.policy_run = [Path("runs/other")]  # another mix: not served
    with pytest.raises(AssertionError, match="cache was not used"):
        metric_validity.cached_records("grasp_env/LiftPyramid-v1", args)


def test_an_appended_run_plays_after_the_mix_and_leaves_its_records_alone(tmp_path, monkeypatch):
    """--appended-run: the run's 10 slots in episodes after the mix's --episodes, as many per
    slot as the mix's slots get, named on from the --policy-run ones; cached per run and
    model hash, beside the mix's own cache, which it does not touch."""
    calls = []

    def fake_run(env_id, episodes, seed, kwargs, policy_runs, start=0, progress=False, mix=None):
        calls.append((episodes, start, policy_runs, mix))
        return [{"episode": i, "policy": mix[i % len(mix)]} for i in range(start, start + episodes)]

    monkeypatch.setattr(metric_validity, "run_lift_episodes", fake_run)
    run = metric_validity.LIFT_BASELINES["LiftCylinder"]  # any run folder eval's loader resolves
    args = argparse.Namespace(out=tmp_path, episodes=40, seed=0, kwargs={}, fresh=False,
                              policy_run=[Path("runs/x")], appended_run=[run, run])
    assert metric_validity.appended_names(args) == ["run1", "run2"]
    assert metric_validity.appended_episodes(args) == 40 * 10 // 30
    records = metric_validity.appended_records("grasp_env/LiftCylinder-v1", args)
    assert [c[:2] for c in calls] == [(13, 40), (13, 53)]
    assert calls[0][2] == (Path("runs/x"), run, run)
    assert calls[1][3] == metric_validity.learned_slots("run2")
    assert [r["episode"] for r in records] == list(range(40, 66))
    assert records[0]["policy"] == "run1" and records[-1]["policy"].startswith("run2")
    assert not (tmp_path / "LiftCylinder-v1.json").exists()
    again = metric_validity.appended_records("grasp_env/LiftCylinder-v1", args)
    assert again == records and len(calls) == 2  # served from the cache
    monkeypatch.setattr(metric_validity, "model_sha256", lambda path: "another model")
    metric_validity.appended_records("grasp_env/LiftCylinder-v1", args)
    assert len(calls) == 4  # a moved-on model is rerun


def _reading(margin, fingers):
    return {k: 0.0 for k in metric_validity.METRICS} | {"load_margin": margin,
                                                         "fingers_in_contact": fingers}


def test_the_families_and_the_combined_quality_of_the_lift_report():
    """Scripted, each learned policy and the runs together; the exploratory combined quality
    is load_margin with two fingers on the object, else -1, so a one-finger push with a high
    margin ranks as no grip."""
    rows = [("scripted", 0.5, 3, True), ("grip_weak", -0.2, 1, False),
            ("ppo", 0.4, 2, True), ("ppo_noise_0.1", 0.9, 1, False),
            ("run0", 0.2, 3, True), ("run1_noise_0.2", -1.0, 0, False)]
    records = [{"policy": p, "success": y, "lift_start": _reading(m, f),
                "wrist_up": _reading(m, f)} for p, m, f, y in rows]
    families = metric_validity.slot_families(records)
    assert list(families) == ["all", "scripted", "ppo", "run0", "run1", "run0+run1"]
    assert [r["policy"] for r in families["ppo"]] == ["ppo", "ppo_noise_0.1"]
    score, label = metric_validity.combined_column(records, "lift_start")
    assert score.tolist() == [0.5, -1.0, 0.4, -1.0, 0.2, -1.0]
    assert metric_validity.auc(score, label) == 1.0
    assert metric_validity.auc(*metric_validity.column(records, "lift_start", "load_margin"),
                               ) < 1.0  # the one-finger push outranks the successes
    table = metric_validity.family_table(records, boot=100, seed=0)
    assert len(table[0].split("|")) - 2 == 1 + 2 * len(families)
    assert table[-1].startswith(f"| *{metric_validity.COMBINED}* (exploratory")


def test_the_lift_start_table_reads_what_the_hand_does_at_its_lift_start():
    """Per family and per learned deterministic slot: medians of the step, of the steps on to
    wrist_up, of the squeeze and of the rise; finger shares; the share with load_margin <= 0
    and the success rate either side. Episodes without a lift start are counted, not read."""
    def reading(margin, fingers, tension, rise):
        return _reading(margin, fingers) | {"tendon_tension": tension, "object_rise": rise}

    def rec(policy, success, step, lag, start, up):
        return {"policy": policy, "success": success, "lift_start_step": step,
                "wrist_up_step": step + lag, "lift_start": reading(*start),
                "wrist_up": reading(*up)}

    records = [rec("scripted", True, 40, 2, (1.0, 3, 200.0, 0.009), (1.0, 3, 200.0, 0.010)),
               rec("grip_weak", False, 44, 0, (-1.0, 1, 20.0, 0.0), (-1.0, 1, 20.0, 0.0)),
               rec("run0", True, 8, 1, (-1.0, 1, 100.0, 0.004), (2.0, 2, 160.0, 0.006)),
               rec("run0_noise_0.1", False, 6, 3, (0.5, 0, 120.0, 0.002),
                   (0.5, 0, 140.0, 0.002)),
               {"policy": "run0", "success": False}]  # never lifts: no lift start
    table = metric_validity.lift_start_table(records)
    rows = {line.split(" | ")[0].lstrip("| "): line for line in table[2:]}
    assert list(rows) == ["scripted", "run0", "run0, deterministic"]
    assert rows["scripted"] == ("| scripted | 2 / 2 | 42 | 1 (0 .. 2) | 110 / 110 N | 100% "
                                "| 50% / 50% | 4.5 mm | 50%, 0% / 100% |")
    assert rows["run0"] == ("| run0 | 2 / 3 | 7 | 2 (1 .. 3) | 110 / 150 N | 50% | 0% / 50% "
                            "| 3.0 mm | 50%, 100% / 0% |")
    assert rows["run0, deterministic"].startswith("| run0, deterministic | 1 / 2 | 8 | 1 (1 .. 1)")
