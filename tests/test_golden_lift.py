"""The Lift envs reproduce ``tests/golden/episodes_lift_v0.npz`` (``record_lift.py``).

Replaying the recorded actions must give the same observations (SHA-256), rewards, flags,
info values and final MuJoCo state, and the scripted reference must choose the recorded
action on every step. Bitwise, except the keys whose last bits depend on the host (the
statics' NNLS; the same list as the hold envs' replay), compared within 1e-12.
"""

from __future__ import annotations

import importlib.util
from pathlib import Path

import numpy as np
import pytest

_SPEC = importlib.util.spec_from_file_location(
    "golden_record_lift", Path(__file__).with_name("golden") / "record_lift.py")
R = importlib.util.module_from_spec(_SPEC)
_SPEC.loader.exec_module(R)

STEP_KEYS = ("action", "reward", "terminated", "truncated", *R.INFO_KEYS)


@pytest.fixture(scope="module")
def recording():
    with np.load(R.PATH) as z:
        return R.unpack({k: z[k] for k in z.files})


_same = R.same  # record.py's comparison: bitwise but for its HOST_DEPENDENT keys


@pytest.mark.parametrize("env_id", R.ENV_IDS)
@pytest.mark.parametrize("policy", ["random", "scripted"])
def test_lift_replay_matches_recording(recording, env_id, policy):
    import gymnasium as gym

    env = gym.make(env_id)
    try:
        for n, (eid, pol, seed) in enumerate(R.episode_plan()):
            if (eid, pol) != (env_id, policy):
                continue
            want = recording[n]
            got = R.run_episode(env, policy, seed, actions=want["action"])
            for key in (*STEP_KEYS, "final_state"):
                _same(f"{n}/{key}", got[key], want[key])
            for key in ("obs", "reset_obs"):
                assert str(got[key]) == str(want[key]), f"{n}/{key} differs"
            if policy == "scripted":
                _same(f"{n}/agent_action", got["agent_action"], want["action"])
    finally:
        env.close()


def test_lift_recording_covers_lifts_and_failures(recording):
    plan = R.episode_plan()
    assert len(recording) == len(plan) == len(R.ENV_IDS) * (R.N_RANDOM + R.N_SCRIPTED)
    lifted = [bool(e["lifted"].any()) for e in recording]
    success = [bool(e["is_success"][-1]) for e in recording]
    scripted = [p == "scripted" for _, p, _ in plan]
    assert sum(s for s, k in zip(success, scripted, strict=True) if k) >= 12
    assert sum(not s for s in success) >= 24 and sum(lifted) >= 12
