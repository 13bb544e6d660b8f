"""The lift tasks' reference agents against the trivial ones (the lift tasks' acceptance bar).

For LiftCylinder and LiftPyramid (``--version v0`` and / or ``v1``), over held-out seeds
(``--seed-base`` + i, disjoint from the seeds the scripted agent was developed on,
1000-1039), the success rate with a 95 % Wilson interval, the drop rate and the median
highest rise of:

* ``scripted_lift``: the privileged reference (``agents/scripted_lift.py``; target >= 80 %),
* ``lift_no_close``: its reach and lift with the fingers never closing (target <= 5 %),
* ``random``: uniform actions, seeded per episode (<= 5 %),
* ``lift_frozen <c>``: wrist still, every tendon at the constant command c, for
  c in {-1, -0.5, 0, 0.5, 1} (<= 5 %).

Every row also gives the contact sanity of its episodes (``benchmarks.contact_sanity``:
deepest penetration per episode, median / p95 / max, mm; mean contact count; MuJoCo
warnings). With both versions, each agent's v1 row is followed by its paired success
difference from v0 on the same seeds (95 % interval, seeds lost / gained). ``--candidate``
sets the physics the v1 arm runs (default :data:`grasp_env.LIFT_V1_PHYSICS`), and ``--outcomes``
writes every episode's outcome (one CSV row per env, version, agent and seed), so that runs
on disjoint seed ranges can be paired and pooled afterwards.

    python -m benchmarks.lift_reference_agents                    # 200 episodes per agent
    python -m benchmarks.lift_reference_agents --episodes 30 --only scripted_lift
    python -m benchmarks.lift_reference_agents --version v0 v1 --episodes 400 --only scripted_lift
    python -m benchmarks.lift_reference_agents --version v0 v1 --episodes 400 --only scripted_lift \
        --candidate '{"timestep": 0.004, "frame_skip": 10}' --outcomes /tmp/lift_outcomes.csv
    python -m benchmarks.lift_reference_agents --kwargs '{"timestep": 0.004, "frame_skip": 10}' \
        --episodes 40 --only scripted_lift          # another physics on every id (a screen)
"""

from __future__ import annotations

import argparse
import csv
import json
import sys
import time

import gymnasium as gym
import numpy as np

import grasp_env
from agents.policies import RandomAgent
from agents.scripted_lift import FrozenWristAgent, ScriptedLiftAgent
from benchmarks.contact_sanity import SANITY_HEADER, ContactSanity, sanity_summary
from benchmarks.physics_probes import paired_difference
from eval.stats import wilson_interval

ENV_IDS = ("grasp_env/LiftCylinder-v0", "grasp_env/LiftPyramid-v0")
VERSIONS = ("v0", "v1")
#: Columns of the ``--outcomes`` CSV, one row per episode.
OUTCOME_COLUMNS = ("env", "version", "physics", "agent", "seed", "success", "dropped",
                   "top_rise_mm", "depth_mm", "contacts", "warnings")
FROZEN_LEVELS = (-1.0, -0.5, 0.0, 0.5, 1.0)


def agents(env: gym.Env) -> dict[str, object]:
    made: dict[str, object] = {"scripted_lift": ScriptedLiftAgent(env),
                               "lift_no_close": ScriptedLiftAgent(env, close=False),
                               "random": None}
    for c in FROZEN_LEVELS:
        made[f"lift_frozen {c:+.1f}"] = FrozenWristAgent(env, tendon=c)
    return made


def run(env: gym.Env, name: str, agent: object, episodes: int,
        seed_base: int) -> tuple[str, np.ndarray, list[dict[str, object]]]:
    """The agent's row (success, drops, rise, contact sanity), its outcome per seed, and one
    record per episode (the ``OUTCOME_COLUMNS`` an episode determines)."""
    wins = drops = 0
    rises = []
    outcomes = np.zeros(episodes, bool)
    records: list[dict[str, object]] = []
    sanity = ContactSanity()
    depth, contacts, warnings = [], [], []
    data = env.unwrapped.data
    t0 = time.perf_counter()
    for i in range(episodes):
        seed = seed_base + i
        obs, info = env.reset(seed=seed)
        sanity.start(data)
        if agent is None:
            policy = RandomAgent(env.action_space, seed=seed)
        else:
            policy = agent
            policy.reset(obs, info) if hasattr(policy, "reset") else None
        top = 0.0
        while True:
            obs, _, term, trunc, info = env.step(policy.predict(obs))
            sanity.observe(data)
            top = max(top, info["object_rise"])
            if term or trunc:
                break
        outcomes[i] = bool(info["is_success"])
        wins += bool(info["is_success"])
        drops += bool(info["dropped"])
        rises.append(top)
        episode = sanity.result(data)
        depth.append(episode["depth_mm"])
        contacts.append(episode["contacts"])
        warnings.append(episode["warnings"])
        records.append({"seed": seed, "success": int(outcomes[i]),
                        "dropped": int(bool(info["dropped"])),
                        "top_rise_mm": round(1000 * top, 3), **episode})
    lo, hi = wilson_interval(wins, episodes)
    return (f"{name:<20s} {100 * wins / episodes:5.1f}%  [{100 * lo:5.1f}%, {100 * hi:5.1f}%]"
            f"  dropped {100 * drops / episodes:5.1f}%  median top rise "
            f"{1000 * float(np.median(rises)):6.1f} mm  n={episodes}  "
            f"({time.perf_counter() - t0:.0f} s)  sanity "
            f"{sanity_summary(depth, contacts, warnings)}", outcomes, records)


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--episodes", type=int, default=200)
    p.add_argument("--seed-base", type=int, default=3_000_000)
    p.add_argument("--env", choices=ENV_IDS, action="append")
    p.add_argument("--only", action="append", help="agent names to run (default: all)")
    p.add_argument("--version", nargs="+", choices=VERSIONS, default=["v0"],
                   help="v0, and / or v1: the v0 id on --candidate's physics (by default "
                        "the registered -v1 ids' physics)")
    p.add_argument("--kwargs", type=json.loads, default={},
                   help="gym.make keyword arguments for every id, as JSON (e.g. other physics)")
    p.add_argument("--candidate", type=json.loads, default=dict(grasp_env.LIFT_V1_PHYSICS),
                   help="the physics of the v1 arm, as JSON gym.make keyword arguments "
                        "(default grasp_env.LIFT_V1_PHYSICS)")
    p.add_argument("--outcomes", help="append every episode's outcome to this CSV")
    args = p.parse_args(argv)
    if args.episodes < 1:
        p.error(f"--episodes must be >= 1, got {args.episodes}")
    print(f"sanity columns: {SANITY_HEADER}")
    writer = None
    if args.outcomes:
        out = open(args.outcomes, "a", newline="")  # noqa: SIM115 - open for the whole run
        writer = csv.DictWriter(out, fieldnames=OUTCOME_COLUMNS)
        if out.tell() == 0:
            writer.writeheader()
    for base_id in args.env or ENV_IDS:
        outcomes: dict[tuple[str, str], np.ndarray] = {}
        for version in args.version:
            # "v1" is the v0 id on --candidate (by default the same env as the -v1 id)
            kwargs = {**(args.candidate if version == "v1" else {}), **args.kwargs}
            env = gym.make(base_id, **kwargs)
            env_id = f"{base_id} ({version})"
            print(f"## {env_id} {kwargs or ''} (held-out seeds {args.seed_base}..."
                  f"{args.seed_base + args.episodes - 1})", flush=True)
            for name, agent in agents(env).items():
                if args.only and name.split()[0] not in args.only:
                    continue
                row, outcomes[version, name], records = run(env, name, agent, args.episodes,
                                                            args.seed_base)
                print(row, flush=True)
                if writer is not None:
                    physics = json.dumps(kwargs, sort_keys=True)
                    writer.writerows({"env": base_id, "version": version, "physics": physics,
                                      "agent": name, **r} for r in records)
                    out.flush()
                if version != "v0" and ("v0", name) in outcomes:
                    d, lo, hi, lost, gained = paired_difference(outcomes["v0", name],
                                                                outcomes[version, name])
                    print(f"{'':<20s} {version} - v0, paired: {100 * d:+.1f} points "
                          f"[{100 * lo:+.1f}, {100 * hi:+.1f}] (lost {lost} / gained {gained})",
                          flush=True)
            env.close()
    if writer is not None:
        out.close()
    return 0


if __name__ == "__main__":
    sys.exit(main())
