"""python -m eval.trust_region: PPO update statistics from a run folder's logs."""

from __future__ import annotations

import csv

import pytest

from eval.trust_region import main, trust_region
from run_tools.errors import UsageError


def _run(tmp_path, rows, session="session_000"):
    logs = tmp_path / "logs" / session
    logs.mkdir(parents=True)
    with open(logs / "progress.csv", "w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=["time/total_timesteps", "train/approx_kl",
                                           "train/clip_fraction", "eval/success_rate"])
        w.writeheader()
        w.writerows(rows)
    return tmp_path


def test_medians_percentiles_and_shares_over_every_logged_update(tmp_path):
    kls = [0.01, 0.02, 0.04, 0.08, 0.30]
    clips = [0.1, 0.2, 0.25, 0.35, 0.6]
    rows = [{"time/total_timesteps": 1000 * (i + 1), "train/approx_kl": k,
             "train/clip_fraction": c, "eval/success_rate": ""}
            for i, (k, c) in enumerate(zip(kls, clips, strict=True))]
    rows.insert(2, {"time/total_timesteps": 2500, "train/approx_kl": "",
                    "train/clip_fraction": "", "eval/success_rate": 0.5})  # an eval-only row
    t = trust_region(_run(tmp_path, rows))
    assert t.updates == 5
    assert t.kl_median == pytest.approx(0.04) and t.clip_median == pytest.approx(0.25)
    assert t.kl_over == pytest.approx(2 / 5) and t.clip_over == pytest.approx(2 / 5)
    assert t.kl_p90 == pytest.approx(0.08 + 0.6 * (0.30 - 0.08))


def test_a_run_without_ppo_updates_or_logs_is_a_clear_error(tmp_path, capsys):
    run = _run(tmp_path, [{"time/total_timesteps": 10, "train/approx_kl": "",
                           "train/clip_fraction": "", "eval/success_rate": 0.1}])
    with pytest.raises(UsageError, match="no train/approx_kl"):
        trust_region(run)
    with pytest.raises(UsageError, match="not a run folder"):
        main([str(tmp_path / "nowhere")])


def test_the_cli_prints_one_row_per_run(tmp_path, capsys):
    rows = [{"time/total_timesteps": 100, "train/approx_kl": 0.02,
             "train/clip_fraction": 0.1, "eval/success_rate": ""}]
    assert main([str(_run(tmp_path, rows))]) == 0
    out = capsys.readouterr().out
    assert f"| {tmp_path} | 1 | 0.020 (0.020) | 0 % | 0.10 (0.10) | 0 % |" in out
