"""The Lift envs reproduce ``tests/golden/episodes_lift_v0.npz`` and, for the ``-v1`` ids
(4 ms x 10), ``episodes_lift_v1.npz`` (``record_lift.py``).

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


VERSIONS = tuple(R.VERSIONS)


@pytest.fixture(scope="module")
def recordings():
    out = {}
    for version, rec in R.VERSIONS.items():
        with np.load(rec.path) as z:
            out[version] = R.unpack({k: z[k] for k in z.files})
    return out


_same = R.same  # record.py's comparison: bitwise but for its HOST_DEPENDENT keys


@pytest.mark.parametrize(("version", "env_id"),
                         [(v, e) for v, rec in R.VERSIONS.items() for e in rec.env_ids])
@pytest.mark.parametrize("policy", ["random", "scripted"])
def test_lift_replay_matches_recording(recordings, version, env_id, policy):
    import gymnasium as gym

    recording = recordings[version]
    env = gym.make(env_id)
    try:
        for n, (eid, pol, seed) in enumerate(R.episode_plan(version)):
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


@pytest.mark.parametrize("version", VERSIONS)
def test_lift_recording_covers_lifts_and_failures(recordings, version):
    """At least v0's counts (12 scripted successes, 24 failures, 12 lifts of 48 episodes),
    the same shares of a smaller recording."""
    recording, rec = recordings[version], R.VERSIONS[version]
    plan = R.episode_plan(version)
    assert len(recording) == len(plan) == len(rec.env_ids) * (rec.n_random + rec.n_scripted)
    assert len(R.episode_plan()) == len(R.ENV_IDS) * (R.N_RANDOM + R.N_SCRIPTED)
    share = len(recording) / 48
    lifted = [bool(e["lifted"].any()) for e in recording]
    success = [bool(e["is_success"][-1]) for e in recording]
    scripted = [p == "scripted" for _, p, _ in plan]
    assert sum(s for s, k in zip(success, scripted, strict=True) if k) >= 12 * share
    assert sum(not s for s in success) >= 24 * share and sum(lifted) >= 12 * share
