"""``agents/hyperparams/ppo.yml`` runs unchanged in rl-baselines3-zoo (``rl_zoo3``).

The zoo evaluates ``policy_kwargs`` strings as Python, ``python -m train`` parses the same
text without evaluating it (tests/test_run_tools.py); here the zoo trains a few hundred
steps on the pyramid with the file as shipped (only the rollout size is overridden, as the
zoo's ``-params`` allows) and the policy it built is checked against the file.
"""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import yaml

REPO = Path(__file__).resolve().parents[1]
HYPERPARAMS = REPO / "agents" / "hyperparams" / "ppo.yml"
ENV_ID = "grasp_env/GraspPyramid-v0"


def test_rl_zoo3_trains_with_the_shipped_hyperparameters(tmp_path: Path) -> None:
    import torch.nn as nn
    from stable_baselines3 import PPO

    logs = tmp_path / "logs"
    cmd = [sys.executable, "-m", "rl_zoo3.train", "--algo", "ppo", "--env", ENV_ID,
           "--gym-packages", "grasp_env", "--conf-file", str(HYPERPARAMS), "-n", "256",
           "--log-folder", str(logs), "--eval-freq", "-1", "--seed", "0",
           "-params", "n_envs:2", "n_steps:64", "batch_size:64", "n_epochs:1"]
    env = dict(os.environ, PYTHONPATH=str(REPO), MUJOCO_GL="egl")
    proc = subprocess.run(cmd, cwd=tmp_path, env=env, capture_output=True, text=True,
                          timeout=300)
    assert proc.returncode == 0, proc.stdout[-3000:] + proc.stderr[-3000:]
    (run,) = (logs / "ppo").glob("grasp_env-GraspPyramid-v0_*")
    model = PPO.load(run / "grasp_env-GraspPyramid-v0.zip", device="cpu")
    assert model.num_timesteps == 256
    assert (run / "grasp_env-GraspPyramid-v0" / "vecnormalize.pkl").is_file()  # normalize: on
    shipped = yaml.safe_load(HYPERPARAMS.read_text())[ENV_ID]
    assert model.gamma == shipped["gamma"] and model.n_epochs == 1 and model.n_steps == 64
    layers = list(model.policy.mlp_extractor.policy_net)
    assert [m.out_features for m in layers if isinstance(m, nn.Linear)] == [256, 256]
    assert all(isinstance(m, nn.Tanh) for m in layers if not isinstance(m, nn.Linear))
    # log_std_init -2.5 (pyramid-specific, see the file) reached the policy: one small update
    # moves it only slightly.
    assert abs(float(model.policy.log_std.detach().mean()) + 2.5) < 0.1
