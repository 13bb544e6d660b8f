"""MuJoCo's warnings reach Python logging and no MUJOCO_LOG.TXT is written (grasp_env.mujoco_log).

In-process (the handler is process-wide and installed when mujoco is imported with grasp_env
loaded); under 1 s.
"""

from __future__ import annotations

import logging
import os
import subprocess
import sys
from pathlib import Path

import gymnasium as gym
import mujoco
import numpy as np

import grasp_env  # registers the envs and installs the handler
from grasp_env import mujoco_log

REPO = Path(__file__).resolve().parents[1]
FREE_BALL = '<mujoco><worldbody><body><freejoint/><geom size=".1"/></body></worldbody></mujoco>'


def _records(caplog) -> list[logging.LogRecord]:
    return [r for r in caplog.records if r.name == "grasp_env.mujoco"]


def _run_python(code: str, cwd: Path) -> subprocess.CompletedProcess:
    """``code`` in a fresh interpreter that imports this checkout (MuJoCo's callback is
    process-wide, so a test that replaces or breaks it runs apart)."""
    env = dict(os.environ, PYTHONPATH=os.pathsep.join(
        [str(REPO), *filter(None, [os.environ.get("PYTHONPATH")])]))
    return subprocess.run([sys.executable, "-c", code], cwd=cwd, env=env,
                          capture_output=True, text=True, timeout=120)


def test_the_handler_is_installed():
    assert mujoco.get_mju_user_warning() is mujoco_log.log_warning


def test_unstable_env_step_logs_and_writes_no_log_file(tmp_path, monkeypatch, caplog):
    monkeypatch.chdir(tmp_path)
    env = gym.make("grasp_env/GraspCylinder-v0")
    env.reset(seed=0)
    env.unwrapped.data.qvel[:] = 1e30  # blows up on the next mj_step
    with caplog.at_level(logging.WARNING, logger="grasp_env.mujoco"):
        _, _, _, truncated, info = env.step(np.zeros(env.action_space.shape, np.float32))
    env.close()
    assert truncated and info["sim_unstable"]  # the env still sees MuJoCo's warning counters
    records = _records(caplog)
    assert records and all(r.levelno == logging.WARNING for r in records)
    assert "unstable" in records[0].getMessage()
    assert os.listdir(tmp_path) == []


def test_warnings_of_any_model_in_the_process_are_logged(tmp_path, monkeypatch, caplog):
    monkeypatch.chdir(tmp_path)
    model = mujoco.MjModel.from_xml_string(FREE_BALL)
    data = mujoco.MjData(model)
    data.qvel[:] = 1e30
    with caplog.at_level(logging.WARNING, logger="grasp_env.mujoco"):
        mujoco.mj_step(model, data)
    assert any("QVEL" in r.getMessage() for r in _records(caplog))
    assert not (tmp_path / "MUJOCO_LOG.TXT").exists()


def test_a_users_own_handler_is_left_in_place(tmp_path):
    code = f"""
import mujoco
seen = []
mujoco.set_mju_user_warning(seen.append)
import grasp_env
m = mujoco.MjModel.from_xml_string({FREE_BALL!r})
d = mujoco.MjData(m)
d.qvel[:] = 1e30
mujoco.mj_step(m, d)
print(len(seen), mujoco.get_mju_user_warning() is not None)
"""
    r = _run_python(code, tmp_path)
    assert r.returncode == 0, r.stderr
    assert r.stdout.split() == ["1", "True"]
    assert "grasp_env.mujoco" not in r.stderr and "MuJoCo warning" not in r.stderr


def test_a_handler_that_fails_does_not_abort_the_process(tmp_path):
    """A log file whose folder is gone makes its handler raise on emit; the callback keeps
    the exception out of MuJoCo (where it would abort the process) and writes to stderr."""
    code = f"""
import logging, os, shutil, mujoco, grasp_env
gone = os.path.join({str(tmp_path)!r}, "gone")
os.mkdir(gone)
logger = logging.getLogger(grasp_env.MUJOCO_LOGGER)
logger.addHandler(logging.FileHandler(os.path.join(gone, "w.log"), delay=True))
logger.propagate = False
shutil.rmtree(gone)
m = mujoco.MjModel.from_xml_string({FREE_BALL!r})
d = mujoco.MjData(m)
d.qvel[:] = 1e30
mujoco.mj_step(m, d)
print("stepped", d.warning[mujoco.mjtWarning.mjWARN_BADQVEL].number)
"""
    r = _run_python(code, tmp_path)
    assert r.returncode == 0, r.stderr
    assert r.stdout.split() == ["stepped", "1"]
    assert "MuJoCo warning:" in r.stderr and "not logged: FileNotFoundError" in r.stderr


def test_an_evaluations_log_file_is_routed_for_its_block_only(tmp_path, caplog):
    """eval writes MuJoCo's warnings to its output folder's log only while it runs: the
    handler is removed and propagation restored afterwards (later warnings reach the usual
    loggers, not a file in a folder that may be gone)."""
    from run_tools.runtime import mujoco_warnings_to

    logger = logging.getLogger(grasp_env.MUJOCO_LOGGER)
    handlers, propagate = list(logger.handlers), logger.propagate
    log = tmp_path / "out" / "mujoco_warnings.log"
    with mujoco_warnings_to(log):
        mujoco_log.log_warning("inside")
        assert len(logger.handlers) == len(handlers) + 1 and not logger.propagate
    assert logger.handlers == handlers and logger.propagate == propagate
    assert "inside" in log.read_text()
    with caplog.at_level(logging.WARNING, logger=grasp_env.MUJOCO_LOGGER):
        mujoco_log.log_warning("after")
    assert any("after" in r.getMessage() for r in _records(caplog))
    assert "after" not in log.read_text()
