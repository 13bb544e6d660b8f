"""``python -m eval.collect`` round-trips: a tiny Minari dataset recorded here loads, names
its author, algorithm and code commit, holds the infos, rebuilds its env, and replaying its
actions from the stored seeds reproduces the recorded observations, rewards and infos."""

from __future__ import annotations

import numpy as np
import pytest

minari = pytest.importorskip("minari")

from eval.collect import cli  # noqa: E402

DATASET = "grasp_env/LiftCylinder-test-v0"


@pytest.fixture
def datasets(tmp_path, monkeypatch):
    monkeypatch.setenv("MINARI_DATASETS_PATH", str(tmp_path / "datasets"))
    return tmp_path / "datasets"


def _record(episodes: int = 2, dataset: str = DATASET, *extra: str) -> int:
    return cli(["--env", "grasp_env/LiftCylinder-v0", "--agent", "scripted_lift",
                "--episodes", str(episodes), "--seed", "1000", "--dataset-id", dataset,
                "--author", "tests", *extra])


def test_recorded_dataset_loads_and_replays_to_the_same_observations(datasets, capsys):
    assert _record() == 0
    assert "2 episodes, 250 steps" in capsys.readouterr().out
    dataset = minari.load_dataset(DATASET)
    meta = dataset.storage.metadata
    assert meta["algorithm_name"] == "scripted_lift" and "tests" in meta["author"]
    from run_tools.provenance import collect_versions

    assert collect_versions()["git_commit"] in meta["code_permalink"]
    env = dataset.recover_environment()
    assert env.spec.id == "grasp_env/LiftCylinder-v0"
    seeds = [m["seed"] for m in dataset.storage.get_episode_metadata([0, 1])]
    assert seeds == [1000, 1001]
    lifted = False
    for episode, seed in zip(dataset.iterate_episodes(), seeds, strict=True):
        n = len(episode.actions)
        assert episode.observations.shape == (n + 1, 130)
        assert np.all(np.isnan(episode.infos["epsilon"][0]))  # the reset row has no step
        obs, _ = env.reset(seed=int(seed))
        np.testing.assert_array_equal(obs, episode.observations[0])
        for t in range(n):
            obs, reward, term, trunc, info = env.step(episode.actions[t])
            np.testing.assert_array_equal(obs, episode.observations[t + 1])
            assert reward == episode.rewards[t]
            assert term == episode.terminations[t] and trunc == episode.truncations[t]
            assert info["object_rise"] == episode.infos["object_rise"][t + 1]
            assert info["is_success"] == episode.infos["is_success"][t + 1]
        lifted = lifted or bool(episode.infos["is_success"][-1])
    assert lifted  # the scripted agent lifted at least one of the two


def test_bad_arguments_are_usage_errors(datasets, capsys):
    assert _record(1, "no-version") == 2
    assert "--dataset-id must end in -v<N>" in capsys.readouterr().err
    assert _record(0) == 2
    assert "--episodes must be positive" in capsys.readouterr().err
    assert cli(["--env", "grasp_env/LiftCylinder-v9", "--dataset-id", DATASET]) == 2
    assert "unknown env id" in capsys.readouterr().err
