"""Tests of ``python -m eval``, its statistics, plots, videos and the results table."""

from __future__ import annotations

import json
import sys
from pathlib import Path
from types import SimpleNamespace

import gymnasium as gym
import numpy as np
import pytest

from eval.stats import assign_bin, quantile_bins, wilson_interval

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO / "tests"))
from test_train_cli import (  # noqa: E402  (shared fake env + helpers)
    FAKE_ENV,
    assert_clean_error,
    fake_hyperparams,
    run_module,
)


@pytest.fixture(scope="module")
def run_dir(tmp_path_factory) -> Path:
    folder = tmp_path_factory.mktemp("evalrun")
    out = folder / "run"
    proc = run_module("train", "--env", FAKE_ENV, "--timesteps", "128", "--n-envs", "1",
                      "--hyperparams", str(fake_hyperparams(folder)), "--eval-freq", "64",
                      "--eval-episodes", "2", "--checkpoint-freq", "64", "--run-dir", str(out),
                      "--no-progress-bar", "--verbose", "0")
    assert proc.returncode == 0, proc.stderr
    return out


def test_wilson_matches_scipy_and_edge_cases() -> None:
    from scipy.stats import binomtest

    for k, n in [(0, 1), (1, 1), (0, 20), (3, 20), (10, 20), (20, 20), (181, 200), (1, 1000)]:
        ref = binomtest(k, n).proportion_ci(confidence_level=0.95, method="wilson")
        assert np.allclose(wilson_interval(k, n), (ref.low, ref.high), atol=1e-12), (k, n)
    lo, hi = wilson_interval(200, 200)
    assert hi == 1.0 and 0.98 < lo < 0.99  # Wald would claim [1, 1]
    for bad in [(1, 0), (-1, 5), (6, 5)]:
        with pytest.raises(ValueError):
            wilson_interval(*bad)


def test_quantile_bins_cover_all_values() -> None:
    rng = np.random.default_rng(0)
    x = rng.uniform(0.02, 0.05, size=101)
    bins = quantile_bins(x, 3)
    assert len(bins) == 3 and bins[0][0] == x.min() and bins[-1][1] == x.max()
    counts = np.bincount([assign_bin(v, bins) for v in x])
    assert counts.sum() == 101 and counts.min() >= 33
    assert quantile_bins([1.0, 1.0, 2.0], 3) == [(1.0, 1.0), (2.0, 2.0)]


def test_eval_ppo_writes_results_breakdowns_and_plots(run_dir: Path, tmp_path: Path) -> None:
    out = tmp_path / "ppo"
    proc = run_module("eval", "--env", FAKE_ENV, "--agent", "ppo", "--checkpoint", str(run_dir),
                      "--episodes", "12", "--seed", "1", "--out", str(out), "--plots")
    assert proc.returncode == 0, proc.stderr
    res = json.loads((out / "results.json").read_text())
    s = res["summary"]
    assert s["episodes"] == 12 and len(res["episodes"]) == 12
    succ = s["success"]
    assert succ["n"] == 12 and succ["rate"] == succ["successes"] / 12
    assert succ["ci95"][0] <= succ["rate"] <= succ["ci95"][1]
    # Held-out seeds: episode i of eval seed 1 is 2e10 + 1e6 + i.
    assert [e["seed"] for e in res["episodes"]][:2] == [20_001_000_000, 20_001_000_001]
    for key in ("epsilon", "wrench_residual", "tendon_tension", "min_grip_force",
                "tension_needed", "force_closure", "tension_over_min"):
        assert key in s["metrics"], key
    assert s["metrics"]["tension_over_min"]["basis"] == "tension_needed"
    ep = res["episodes"][0]
    weight = ep["object"]["mass"] * 9.81
    assert ep["object"]["weight"] == pytest.approx(weight)
    assert ep["metrics"]["min_grip_force"] == pytest.approx(0.5 * weight)
    assert set(s["reward_terms"]) == {"upright", "offset"}
    assert s["reward_terms"]["offset"] == pytest.approx(-20.0)  # 20 steps x -1
    for name, key in (("size", "radius"), ("weight", "weight"), ("material", "material")):
        block = res["breakdown"][name]
        assert block["key"] == key
        assert sum(b["n"] for b in block["bins"]) == 12
    assert res["training"]["model_timesteps"] in (64, 128)
    assert res["training"]["vecnormalize_file"].endswith("vecnormalize.pkl")
    md = (out / "results.md").read_text()
    assert "| agent | env | success [95% CI]" in md and "## By material" in md
    for png in ("learning_curves", "success_by_size", "success_by_weight", "tension_vs_weight"):
        path = out / "plots" / f"{png}.png"
        assert path.is_file() and path.read_bytes()[:4] == b"\x89PNG", png


class _ScriptedInfoEnv(gym.Env):
    """Three steps with known infos, to check the episode arithmetic exactly."""

    observation_space = gym.spaces.Box(-1.0, 1.0, (1,))
    action_space = gym.spaces.Box(-1.0, 1.0, (1,))
    # Where a MuJoCo env keeps g: the weight must come from here, not from a constant.
    model = SimpleNamespace(opt=SimpleNamespace(gravity=np.array([0.0, 0.0, -3.71])))
    STEPS = [
        {"tendon_tension": 2.0, "tension_needed": 1.0, "min_grip_force": 4.0, "epsilon": 0.2,
         "reward_a": 1.0, "reward_b": -0.5, "is_success": False},
        {"tendon_tension": np.array([1.0, 2.0]), "tension_needed": 0.0,  # ratio skipped
         "min_grip_force": float("inf"), "epsilon": 0.4, "reward_a": 1.0, "reward_b": 0.0},
        {"tendon_tension": 3.0, "tension_needed": 0.5, "min_grip_force": 2.0, "epsilon": 0.0,
         "reward_a": 0.0, "reward_b": 0.0, "is_success": True, "sim_unstable": False},
    ]

    def reset(self, *, seed=None, options=None):
        super().reset(seed=seed)
        self.t = 0
        return np.zeros(1, np.float32), {"object": {"kind": "cylinder", "radius": 0.03,
                                                    "mass": 0.2, "material": "rubber",
                                                    "extra": [1, 2]}}

    def step(self, action):
        info = dict(self.STEPS[self.t])
        self.t += 1
        reward = info["reward_a"] + info["reward_b"]
        return np.zeros(1, np.float32), reward, False, self.t == 3, info


def test_episode_record_arithmetic() -> None:
    from agents.policies import RandomAgent
    from eval.episodes import run_episode

    env = _ScriptedInfoEnv()
    rec = run_episode(env, RandomAgent(env.action_space), seed=7)
    assert rec.length == 3 and rec.truncated and not rec.terminated
    assert rec.success is True and rec.episode_return == pytest.approx(1.5)
    assert rec.object == {"kind": "cylinder", "radius": 0.03, "mass": 0.2,
                          "material": "rubber", "weight": pytest.approx(0.2 * 3.71)}
    assert rec.metrics["tendon_tension"] == pytest.approx((2 + 3 + 3) / 3)  # arrays summed
    assert rec.metrics["min_grip_force"] == pytest.approx(3.0)  # the inf step is skipped
    assert rec.metrics["epsilon"] == pytest.approx(0.2)
    assert rec.metrics["tension_over_min"] == pytest.approx((2 / 1 + 3 / 0.5) / 2)
    assert rec.reward_terms == {"a": pytest.approx(2.0), "b": pytest.approx(-0.5)}


def test_weight_uses_the_gravity_of_the_env_model() -> None:
    from eval.episodes import gravity_of, object_params

    env = gym.make("InvertedPendulum-v5")
    assert gravity_of(env) == pytest.approx(9.81)
    env.unwrapped.model.opt.gravity[:] = [0.0, 0.0, -1.62]
    assert gravity_of(env) == pytest.approx(1.62)
    assert object_params({"object": {"mass": 2.0}}, gravity_of(env))["weight"] == \
        pytest.approx(3.24)
    assert gravity_of(gym.make("Pendulum-v1")) is None  # no MuJoCo model: no weight invented
    assert "weight" not in object_params({"object": {"mass": 2.0}}, None)


def test_eval_is_reproducible_and_skips_missing_keys(tmp_path: Path) -> None:
    from eval.cli import evaluate
    from eval.config import EvalConfig

    a = evaluate(EvalConfig(env="Pendulum-v1", out=str(tmp_path / "a"), agent="random",
                            episodes=3, seed=5))
    b = evaluate(EvalConfig(env="Pendulum-v1", out=str(tmp_path / "b"), agent="random",
                            episodes=3, seed=5))
    assert [e["episode_return"] for e in a["episodes"]] == [
        e["episode_return"] for e in b["episodes"]]
    # Pendulum reports no success, metrics or object: those parts are absent, not faked.
    assert a["summary"]["success"] is None and a["summary"]["metrics"] == {}
    assert a["breakdown"] == {} and a["training"] is None
    assert "–" in (tmp_path / "a" / "results.md").read_text()


def test_results_table_combines_runs(run_dir: Path, tmp_path: Path) -> None:
    from eval.cli import evaluate
    from eval.config import EvalConfig
    from eval.table import main as table_main

    evaluate(EvalConfig(env=FAKE_ENV, out=str(tmp_path / "ppo"), checkpoint=str(run_dir),
                        episodes=4, label="PPO (tiny)"))
    evaluate(EvalConfig(env=FAKE_ENV, out=str(tmp_path / "rnd"), agent="random", episodes=4))
    assert table_main([str(tmp_path / "ppo"), str(tmp_path / "rnd" / "results.json"),
                       "--out", str(tmp_path / "table.md")]) == 0
    lines = (tmp_path / "table.md").read_text().splitlines()
    assert lines[0].startswith("| agent | env | success [95% CI] | episodes | timesteps |")
    assert "mean tension/min" in lines[0]
    assert lines[2].startswith("| PPO (tiny) | test_train_cli:FakeGrasp-v0 |")
    assert lines[3].startswith("| random |") and len(lines) == 4


def test_eval_bad_input(run_dir: Path, tmp_path: Path) -> None:
    # Observation space mismatch: FakeGrasp (obs 3) checkpoint on MountainCarContinuous (obs 2).
    proc = run_module("eval", "--env", "MountainCarContinuous-v0", "--checkpoint", str(run_dir),
                      "--episodes", "1", "--out", str(tmp_path / "o"))
    assert_clean_error(proc, "observation space", "MountainCarContinuous-v0", "best_model.zip")

    from eval.cli import cli

    corrupt = tmp_path / "corrupt.zip"
    corrupt.write_bytes((run_dir / "final_model.zip").read_bytes()[:300])
    junk = tmp_path / "junk.zip"
    junk.write_text("not a zip")
    cases = [
        (["--env", "NoSuchEnv-v0", "--agent", "random"], "NoSuchEnv-v0"),
        (["--env", FAKE_ENV, "--checkpoint", str(tmp_path / "missing")], "missing"),
        (["--env", FAKE_ENV, "--checkpoint", str(corrupt)], "corrupt.zip"),
        (["--env", FAKE_ENV, "--checkpoint", str(junk)], "junk.zip"),
        (["--env", FAKE_ENV, "--checkpoint", str(tmp_path)], "best_model.zip"),
        (["--env", FAKE_ENV, "--agent", "wizard"], "random"),  # lists the available agents
        (["--env", FAKE_ENV, "--agent", "ppo"], "--checkpoint"),
        (["--env", FAKE_ENV, "--agent", "random", "--checkpoint", str(run_dir)], "--checkpoint"),
        (["--env", FAKE_ENV, "--agent", "random", "--episodes", "0"], "--episodes"),
    ]
    for args, needle in cases:
        import io
        from contextlib import redirect_stderr

        buf = io.StringIO()
        with redirect_stderr(buf):
            rc = cli([*args, "--out", str(tmp_path / "o")])
        err = buf.getvalue().strip()
        assert rc == 2 and err.startswith("error: ") and needle in err, (args, err)
        assert "\n" not in err


def test_a_normalised_run_without_its_statistics_is_refused(run_dir: Path, tmp_path: Path,
                                                            capsys) -> None:
    """config.yaml says the run normalised its observations: a model whose VecNormalize
    file is missing is an error naming that file (it used to be evaluated on raw
    observations), for python -m eval and for python -m train.export alike."""
    import shutil

    from eval.cli import cli
    from run_tools.errors import CheckpointError
    from train.export import export_run

    run = tmp_path / "run"
    shutil.copytree(run_dir, run)
    (run / "vecnormalize.pkl").unlink()
    out = tmp_path / "out"
    assert cli(["--env", FAKE_ENV, "--checkpoint", str(run), "--model", "final",
                "--episodes", "1", "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert err.startswith(f"error: --checkpoint: {run / 'vecnormalize.pkl'} not found"), err
    assert "normalised" in err and "\n" not in err.strip()
    assert not (out / "results.json").exists()
    with pytest.raises(CheckpointError, match="vecnormalize.pkl not found"):
        export_run(run, tmp_path / "shipped", "final")
    # the best model keeps its own statistics and is evaluated as before
    assert cli(["--env", FAKE_ENV, "--checkpoint", str(run), "--model", "best",
                "--episodes", "1", "--out", str(out)]) == 0
    assert json.loads((out / "results.json").read_text())["warnings"] == []


def test_eval_out_that_is_a_file_is_a_one_line_error(tmp_path: Path) -> None:
    existing = tmp_path / "results.txt"
    existing.write_text("keep me")
    proc = run_module("eval", "--env", "Pendulum-v1", "--agent", "random", "--episodes", "1",
                      "--out", str(existing))
    assert_clean_error(proc, "--out", "results.txt", "not a folder")
    assert existing.read_text() == "keep me"


def test_checkpoint_on_another_env_is_refused_unless_allowed(run_dir: Path,
                                                             tmp_path: Path) -> None:
    """FakeGrasp wraps Pendulum-v1: same spaces, so only the run's config can tell."""
    from eval.cli import evaluate
    from eval.config import EvalConfig

    with pytest.raises(ValueError, match=r"trained on 'test_train_cli:FakeGrasp-v0', "
                                         r"evaluated on 'Pendulum-v1'.*--allow-env-mismatch"):
        evaluate(EvalConfig(env="Pendulum-v1", out=str(tmp_path / "a"), checkpoint=str(run_dir),
                            episodes=1))
    assert not (tmp_path / "a").exists()
    with pytest.raises(ValueError, match=r"env kwargs \{\}.*max_episode_steps"):
        evaluate(EvalConfig(env=FAKE_ENV, out=str(tmp_path / "a"), checkpoint=str(run_dir),
                            episodes=1, env_kwargs=["max_episode_steps=5"]))
    res = evaluate(EvalConfig(env="Pendulum-v1", out=str(tmp_path / "b"),
                              checkpoint=str(run_dir), episodes=1, allow_env_mismatch=True))
    assert len(res["warnings"]) == 1 and "Pendulum-v1" in res["warnings"][0]
    assert res["training_env"] == {"env": FAKE_ENV, "env_kwargs": {}}
    assert "**warning**" in (tmp_path / "b" / "results.md").read_text()
    same = evaluate(EvalConfig(env=FAKE_ENV, out=str(tmp_path / "c"), checkpoint=str(run_dir),
                               episodes=1))
    assert same["warnings"] == []


def _capture_figures(monkeypatch) -> list:
    """Collect every matplotlib figure the plot functions save (their titles are checked)."""
    import matplotlib.figure

    saved: list = []
    original = matplotlib.figure.Figure.savefig

    def keep(fig, *args, **kwargs):
        saved.append(fig)
        return original(fig, *args, **kwargs)

    monkeypatch.setattr(matplotlib.figure.Figure, "savefig", keep)
    return saved


def test_plot_titles_use_the_label_and_every_run_gets_reward_terms(
    run_dir: Path, tmp_path: Path, monkeypatch
) -> None:
    import shutil

    from eval.cli import evaluate
    from eval.config import EvalConfig
    from eval.plots import plot_learning_curves

    figures = _capture_figures(monkeypatch)
    evaluate(EvalConfig(env=FAKE_ENV, out=str(tmp_path / "e"), checkpoint=str(run_dir),
                        episodes=6, label="PPO tiny", plots=True))
    titles = [ax.get_title() for fig in figures for ax in fig.axes]
    by_env = [t for t in titles if " on " in t]
    assert by_env and all(t.startswith("PPO tiny on ") for t in by_env), titles
    figures.clear()
    other = tmp_path / "other_run"
    shutil.copytree(run_dir, other)
    plot_learning_curves([run_dir, other], tmp_path / "curves.png", ["first", "second"])
    titles = [ax.get_title() for ax in figures[0].axes]
    assert "Reward terms (first)" in titles and "Reward terms (second)" in titles, titles


def test_demo_prints_the_results_table_once() -> None:
    """eval.suite prints its table; the Makefile's demo recipe must not print it again."""
    import subprocess

    proc = subprocess.run(["make", "-n", "demo"],
                          cwd=REPO, capture_output=True, text=True, timeout=60)
    assert proc.returncode == 0, proc.stderr
    recipe = proc.stdout.splitlines()
    assert sum("-m eval.suite" in line for line in recipe) == 1, recipe
    assert not any("cat " in line and "results_table.md" in line for line in recipe), recipe


def test_video_is_rendered_headless(tmp_path: Path) -> None:
    out = tmp_path / "vid"
    proc = run_module("eval", "--env", "InvertedPendulum-v5", "--agent", "random",
                      "--episodes", "1", "--video", "1", "--out", str(out),
                      "--env-kwargs", "width=96", "--env-kwargs", "height=96")
    assert proc.returncode == 0, proc.stderr
    res = json.loads((out / "results.json").read_text())
    video = Path(res["artefacts"]["video_0"])
    assert video.is_file() and video.stat().st_size > 1000 and video.suffix in (".mp4", ".gif")
    import imageio.v2 as iio

    frame = iio.imread(out / "videos" / "episode_000_frame.png")
    assert frame.shape == (96, 96, 3) and frame.std() > 1.0  # not a blank image


def test_suite_runs_a_manifest_into_one_table(run_dir: Path, tmp_path: Path) -> None:
    from eval.suite import run_suite
    from run_tools.errors import UsageError

    manifest = tmp_path / "suite.yml"
    manifest.write_text(f"""
episodes: 50
seed: 2
runs:
  - {{env: "{FAKE_ENV}", agent: ppo, checkpoint: "{run_dir}", label: PPO, plots: true}}
  - {{env: "{FAKE_ENV}", agent: random, env_kwargs: {{max_episode_steps: 5}}}}
""")
    table = run_suite(manifest, tmp_path / "out", {"episodes": 3, "video": None})
    rows = table.splitlines()[2:]
    assert len(rows) == 2 and rows[0].startswith("| PPO |") and rows[1].startswith("| random |")
    assert (tmp_path / "out" / "results_table.md").read_text() == table
    first = json.loads(next((tmp_path / "out").glob("00_*/results.json")).read_text())
    assert first["summary"]["episodes"] == 3 and first["seed"] == 2
    second = json.loads(next((tmp_path / "out").glob("01_*/results.json")).read_text())
    assert second["summary"]["mean_length"] == 5  # env_kwargs mapping reached gym.make
    manifest.write_text("runs:\n  - {env: Pendulum-v1, agnt: random}\n")
    with pytest.raises(UsageError, match="agnt"):
        run_suite(manifest, tmp_path / "out2", {})


def _agents_by_task(runs: list[dict]) -> dict[str, list[str]]:
    """Each task (the env id without its version) -> its agents in manifest order."""
    tasks: dict[str, list[str]] = {}
    for entry in runs:
        tasks.setdefault(entry["env"].rsplit("-", 1)[0], []).append(entry.get("agent", "ppo"))
    return tasks


@pytest.mark.parametrize("name, version", [("manifest.yml", "v1"), ("manifest_v0.yml", "v0")])
def test_shipped_manifest_names_registered_ids_and_shipped_checkpoints(name: str,
                                                                       version: str) -> None:
    """make results (the v1 ids) and make results-v0: every run parses, names a registered id
    of its version and, for PPO, a shipped run folder with a model; all four tasks appear."""
    import grasp_env  # noqa: F401  (registers the ids)
    from eval.suite import load_manifest

    runs = load_manifest(REPO / "agents" / "baselines" / name)
    for entry in runs:
        assert entry["env"].endswith(f"-{version}"), entry
        gym.spec(entry["env"])
        if entry.get("agent", "ppo") == "ppo":
            folder = REPO / entry["checkpoint"]
            assert (folder / "config.yaml").is_file() and any(folder.glob("*_model.zip")), entry
    assert set(_agents_by_task(runs)) == {f"grasp_env/{task}" for task in
                                          ("GraspCylinder", "GraspPyramid", "LiftCylinder",
                                           "LiftPyramid")}


def test_v1_manifest_evaluates_the_hold_tasks_with_the_v0_agents() -> None:
    """The v1 hold rows are v0's rows on the v1 ids; the v0 manifest keeps its 14 runs."""
    from eval.suite import load_manifest

    v0 = _agents_by_task(load_manifest(REPO / "agents" / "baselines" / "manifest_v0.yml"))
    v1 = _agents_by_task(load_manifest(REPO / "agents" / "baselines" / "manifest.yml"))
    assert sum(len(agents) for agents in v0.values()) == 14
    for task in ("grasp_env/GraspCylinder", "grasp_env/GraspPyramid"):
        assert v1[task] == v0[task] == ["ppo", "scripted", "half_tension", "max_squeeze",
                                        "random"]
    assert "scripted_lift" in v1["grasp_env/LiftCylinder"]
    assert "scripted_lift" in v1["grasp_env/LiftPyramid"]


# Shipped baselines (``python -m train.export RUN agents/baselines/<name>``): each must load
# with its VecNormalize statistics and succeed in at least 3 of the first 10 held-out
# episodes. The lowest-rate baseline, LiftPyramid-v0, lifts 76 % of 200 held-out episodes
# (4 of these 10); a 76 % policy lifts fewer than 3 of 10 with probability 0.0003. The
# trivial lift agents (random, frozen wrist, never closing) lift 0 of 200. LiftCylinder-v1's
# (PPO from scratch, staged curriculum, seed 0) lifts 66.0 % of 200 (docs/lift_learning.md).
BASELINES = sorted(p.parent for p in (REPO / "agents" / "baselines").glob("*/config.yaml"))


def test_the_grasp_and_lift_baselines_are_shipped() -> None:
    assert {b.name for b in BASELINES} >= {"GraspCylinder-v0", "GraspPyramid-v0",
                                           "LiftCylinder-v0", "LiftPyramid-v0"}, BASELINES


@pytest.mark.parametrize("baseline", [pytest.param(b, id=b.name) for b in BASELINES])
def test_shipped_baseline_succeeds_in_most_episodes(baseline: Path, tmp_path: Path) -> None:
    from eval.cli import evaluate
    from eval.config import EvalConfig

    env_id = f"grasp_env/{baseline.name}"  # a baseline's folder is named by the id it ships for
    res = evaluate(EvalConfig(env=env_id, out=str(tmp_path), checkpoint=str(baseline),
                              episodes=10, seed=0))
    assert res["training"]["vecnormalize_file"] is not None
    assert res["summary"]["success"]["successes"] >= 3, res["summary"]["success"]


def test_an_id_registered_as_another_with_its_kwargs_is_the_same_training_env() -> None:
    """A -v1 id is its -v0 class with physics kwargs: a run on either evaluates on the other."""
    import grasp_env
    from eval.training_env import env_mismatch

    physics = dict(grasp_env.LIFT_V1_PHYSICS)
    on_v0 = {"env": "grasp_env/LiftCylinder-v0", "env_kwargs": physics}
    assert env_mismatch(on_v0, "grasp_env/LiftCylinder-v1", {}) is None
    assert env_mismatch({"env": "grasp_env/LiftCylinder-v1", "env_kwargs": {}},
                        "grasp_env/LiftCylinder-v0", physics) is None
    assert "differing: frame_skip, timestep" in env_mismatch(on_v0, "grasp_env/LiftCylinder-v0", {})
    assert "evaluated on 'grasp_env/LiftPyramid-v1'" in env_mismatch(
        on_v0, "grasp_env/LiftPyramid-v1", {})
    # the hold -v1 physics is not the lift one: another env
    hold = {"env": "grasp_env/GraspCylinder-v0", "env_kwargs": physics}
    assert env_mismatch(hold, "grasp_env/GraspCylinder-v1", {}) is not None
    # a step limit given to gym.make is part of the env
    assert env_mismatch(on_v0, "grasp_env/LiftCylinder-v1", {"max_episode_steps": 5}) is not None
