"""The hold envs reproduce their recordings: v0 the one made before the mechanics/env refactor.

``tests/golden/episodes_v0.npz`` holds 400 seeded episodes (per env 100 with uniform random
actions, 100 with the scripted agent) recorded on main at bd540d9 by
``tests/golden/record.py``; ``episodes_v1.npz`` 100 of the ``-v1`` ids (25 + 25 per env).
Replaying the recorded actions must give the same observations, rewards, flags, info values
and final MuJoCo state, and the scripted agent must choose the recorded action on every
step. (Observations are stored as SHA-256 digests of their float32
bytes: ``record.pack``.)

Comparison: bitwise (``==``, NaN/inf included) for everything, except the keys listed in
:data:`REORDERED`, whose last bits depend on the host (see the reasons there): those must
agree within 1e-12 (absolute + relative).
"""

from __future__ import annotations

import importlib.util
from pathlib import Path

import numpy as np
import pytest

_SPEC = importlib.util.spec_from_file_location(
    "golden_record", Path(__file__).with_name("golden") / "record.py")
R = importlib.util.module_from_spec(_SPEC)
_SPEC.loader.exec_module(R)

#: key -> why it is compared within 1e-12 instead of bitwise (the reasons: record.py).
REORDERED: dict[str, str] = R.HOST_DEPENDENT


VERSIONS = tuple(R.VERSIONS)


@pytest.fixture(scope="module")
def recordings() -> dict[str, list[dict[str, object]]]:
    out = {}
    for version, rec in R.VERSIONS.items():
        with np.load(rec.path) as z:
            out[version] = R.unpack({k: z[k] for k in z.files})
    return out


@pytest.fixture(scope="module")
def envs():
    import gymnasium as gym

    made = {env_id: gym.make(env_id) for rec in R.VERSIONS.values() for env_id in rec.env_ids}
    yield made
    for env in made.values():
        env.close()


_same = R.same


#: Episodes per test case: small chunks so that pytest-xdist spreads the replay over the cores.
CHUNK = 25


def _cases(version: str = "v0") -> list[tuple[str, str, list[int]]]:
    """(env id, policy, recording indices) per test case, covering every recorded episode."""
    groups: dict[tuple[str, str], list[int]] = {}
    for n, (env_id, policy, _seed) in enumerate(R.episode_plan(version)):
        groups.setdefault((env_id, policy), []).append(n)
    return [(env_id, policy, idx[i:i + CHUNK]) for (env_id, policy), idx in groups.items()
            for i in range(0, len(idx), CHUNK)]


@pytest.mark.parametrize(("version", "env_id", "policy", "episodes"),
                         [(v, *case) for v in VERSIONS for case in _cases(v)],
                         ids=lambda v: f"{v[0]}-{v[-1]}" if isinstance(v, list) else str(v))
def test_replay_matches_recording(recordings, envs, version, env_id, policy, episodes):
    plan = R.episode_plan(version)
    recording = recordings[version]
    for n in episodes:
        _, _, seed = plan[n]
        want = recording[n]
        ep = R.run_episode(envs[env_id], policy, seed, actions=want["action"])
        for key in (*R.STEP_KEYS, *R.EPISODE_KEYS):
            _same(f"{n}/{key}", ep[key], want[key])
        for key in R.DIGEST_KEYS:
            assert R.digest(ep[key]) == want[key + "_sha256"], f"{n}/{key} differs"
        if policy == "scripted":
            _same(f"{n}/agent_action", ep["agent_action"], want["action"])


@pytest.mark.parametrize("version", VERSIONS)
def test_cases_cover_every_recorded_episode(recordings, version):
    recording, rec = recordings[version], R.VERSIONS[version]
    covered = sorted(n for _, _, idx in _cases(version) for n in idx)
    assert covered == list(range(len(R.episode_plan(version)))) == list(range(len(recording)))
    assert len(R.episode_plan(version)) == len(rec.env_ids) * (rec.n_random + rec.n_scripted)
    assert len(R.episode_plan()) == len(R.ENV_IDS) * (R.N_RANDOM + R.N_SCRIPTED)


@pytest.mark.parametrize("version", VERSIONS)
def test_recording_covers_outcomes(recordings, version):
    """The recording exercises holds, drops and both phases (else it would prove little):
    at least 50 of v0's 400 episodes each, the same share of a smaller recording."""
    recording = recordings[version]
    success = [bool(e["is_success"][-1]) for e in recording]
    dropped = [bool(e["terminated"][-1]) for e in recording]
    least = 50 * len(recording) / 400
    assert sum(success) >= least and sum(dropped) >= least


def test_a_changed_observation_is_caught():
    """The digest comparison is sensitive to one ulp of one observation entry."""
    obs = np.linspace(-1, 1, 104, dtype=np.float32).reshape(1, 104)
    bumped = obs.copy()
    bumped[0, 50] = np.nextafter(bumped[0, 50], np.float32(2))
    assert R.digest(obs) != R.digest(bumped) and R.digest(obs) == R.digest(obs.copy())
