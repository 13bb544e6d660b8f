"""The reward arms of the lift ablation: what the analytic reward buys PPO on a lift task.

Every arm trains the same PPO config and budget (``agents/hyperparams/ppo_lift_staged.yml``:
the staged reset-state curriculum; :data:`BUDGET` steps) on the same registered id,
``grasp_env/LiftCylinder-v1``; only ``gymnasium.make`` kwargs of the reward differ
(:data:`ARMS`):

* ``default``: the shipped reward. Its runs are the study's ``staged`` arm (that config on
  that id, no env kwargs), so its seeds are trained once, as that arm;
* ``gate_load_margin``: ``lift`` and ``hold`` count only on the steps whose
  ``info["load_margin"] >= 0``: the applied forces' friction along the weight at least
  carries it, the necessary condition for the hand to hold the object (moments aside). Of
  the analytic qualities in ``info`` it is the best predictor of a lift, read when the hand
  has closed and the wrist starts to lift (ROC AUC 0.958 cylinder, 0.816 pyramid on v0,
  docs/metric_validity.md); 0 is where its definition puts "carries / cannot carry", so the
  threshold is not fitted to any run;
* ``gate_contacts``: the same two terms gated by Isaac Lab Dexsuite's contact heuristic
  instead: the thumb and at least one other finger each press on the object with more than
  1 N (summed normal force of the finger's contacts);
* ``no_analytic``: reach, contact, lift, hold and drop only (every term computed from the
  grasp mechanics, and ``approach``, at weight 0); the arm the study's report
  (``benchmarks.lift_learning``) takes the ablation's Welch differences to;
* ``sparse``: ``success`` only (:data:`SPARSE_SUCCESS_WEIGHT` on the last step of a
  successful episode, every other term 0).

The study's archive keeps an arm's runs under its archive name (:func:`archive_arm`:
``staged`` for ``default``, ``staged_<arm>`` for the others; :data:`ABLATION_ARMS`), and its
report takes Welch differences to :data:`REFERENCE_ARM` between those arms only.
:func:`train_command` is the ``python -m train`` command of one arm and seed (run folder
``runs/lift_scratch/<arm>_s<seed>``, ``staged_s<seed>`` for ``default``; validation every
100 k steps on 50 episodes, checkpoints every 100 k steps); the run is archived with
``python -m benchmarks.lift_learning held-out RUN --arm <archive name> --episodes 200``.

    python -m benchmarks.lift_arms                 # every arm's command, seeds 0 1 2
    python -m benchmarks.lift_arms --arm sparse --seeds 0
    python -m benchmarks.lift_arms --probe 40      # how often each gate is open (below)

``--probe N`` (:func:`gate_probe`) runs the privileged scripted reference
(``agents.scripted_lift``) for N episodes on the config's physics and counts, per gate, on
how many steps it is open: before the hand touches the object (it should be closed), and
while a successful episode's object is at the lift height (it should be open: a gate closed
there withholds the reward from a grasp that does carry the object).
"""

from __future__ import annotations

import argparse
import json
import shlex
import sys
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parents[1]
if str(ROOT) not in sys.path:
    sys.path.insert(0, str(ROOT))

from benchmarks.reward_ablation import SPARSE_SUCCESS_WEIGHT  # noqa: E402
from grasp_env.tasks.lift import DEFAULT_WEIGHTS, REWARD_TERMS, THUMB  # noqa: E402
from grasp_env.tasks.rewards import RewardGate  # noqa: E402
from train.hyperparams import load_hyperparams  # noqa: E402

__all__ = ["ABLATION_ARMS", "ARMS", "ARCHIVE_PREFIX", "BUDGET", "CONFIG", "ENV_ID",
           "EVAL_EPISODES", "EVERY", "GateCounts", "KEPT_TERMS", "LiftArm", "PROBE_SEED",
           "REFERENCE", "REFERENCE_ARM", "RUN_ROOT", "SHIPPED", "SPARSE_SUCCESS_WEIGHT",
           "archive_arm", "arm_names", "config_env_kwargs", "gate_probe", "listing", "main",
           "run_folder", "train_command", "zero_weights"]

#: The ablation's env id, PPO config and run root.
ENV_ID = "grasp_env/LiftCylinder-v1"
CONFIG = "agents/hyperparams/ppo_lift_staged.yml"
RUN_ROOT = Path("runs/lift_scratch")
#: Env steps per run: where the staged arm's seeds plateau (best validation 60 % and 74 %,
#: at 1.0 M and 1.5 M steps).
BUDGET = 1_500_000
#: The arm whose runs are the config's own (the shipped reward), and the reference arm.
SHIPPED = "default"
REFERENCE = "no_analytic"
#: The study's archive arm of the config's own runs; the other arms' are ``<prefix>_<arm>``.
ARCHIVE_PREFIX = "staged"
#: Validation (and checkpoint) period in env steps, and validation episodes.
EVERY = 100_000
EVAL_EPISODES = 50
#: The terms of the ``no_analytic`` arm: task bookkeeping, nothing read from the mechanics.
KEPT_TERMS = ("reach", "contact", "lift", "hold", "drop")
#: First seed of the gate probe's episodes (disjoint from training, validation and the
#: held-out seeds 2e10 + i).
PROBE_SEED = 3 * 10**9


@dataclass(frozen=True)
class LiftArm:
    """One arm: what it tests, and the ``gymnasium.make`` kwargs that make it."""

    description: str
    env_kwargs: Mapping[str, Any] = field(default_factory=dict)


def zero_weights(keep: Sequence[str]) -> dict[str, float]:
    """``<term>_weight = 0`` for every term not in ``keep`` whose default weight is not 0."""
    return {f"{t}_weight": 0.0 for t in REWARD_TERMS
            if t not in keep and DEFAULT_WEIGHTS[t] != 0.0}


#: Arm name -> :class:`LiftArm` (the names are the study's archive folders).
ARMS: dict[str, LiftArm] = {
    "default": LiftArm("the shipped reward"),
    "gate_load_margin": LiftArm(
        "the shipped reward, lift and hold counting only where load_margin >= 0 (the applied "
        "forces carry the weight)",
        {"lift_gate": "load_margin", "lift_gate_margin": 0.0}),
    "gate_contacts": LiftArm(
        "the shipped reward, lift and hold counting only where the thumb and another finger "
        "each press > 1 N (Isaac Lab Dexsuite's heuristic)",
        {"lift_gate": "contacts", "lift_gate_force": 1.0}),
    REFERENCE: LiftArm(
        "no analytic terms: reach, contact, lift, hold and drop only",
        zero_weights(KEPT_TERMS)),
    "sparse": LiftArm(
        f"sparse success only ({SPARSE_SUCCESS_WEIGHT:g} on the last step of a successful "
        "episode)",
        {**zero_weights(("success",)), "success_weight": SPARSE_SUCCESS_WEIGHT}),
}


def arm_names() -> tuple[str, ...]:
    """The arms, in :data:`ARMS` order."""
    return tuple(ARMS)


def known_arm(arm: str) -> str:
    """``arm`` itself, or a KeyError that names it and lists the arms."""
    if arm not in ARMS:
        raise KeyError(f"unknown arm {arm!r}; arms: {', '.join(ARMS)}")
    return arm


def archive_arm(arm: str) -> str:
    """The study's archive arm of ``arm`` (a KeyError names an unknown one):
    :data:`ARCHIVE_PREFIX` for :data:`SHIPPED`, ``<prefix>_<arm>`` for the others."""
    known_arm(arm)
    return ARCHIVE_PREFIX if arm == SHIPPED else f"{ARCHIVE_PREFIX}_{arm}"


#: The ablation's archive arms, in :data:`ARMS` order, and the one the report takes the
#: Welch differences to (``benchmarks.lift_learning``: only between these arms).
ABLATION_ARMS = tuple(archive_arm(a) for a in ARMS)
REFERENCE_ARM = archive_arm(REFERENCE)


def run_folder(arm: str, seed: int, root: Path = RUN_ROOT) -> Path:
    """The run folder of one arm and seed: ``<root>/<arm>_s<seed>``, and for
    :data:`SHIPPED` the config's own run, ``<root>/staged_s<seed>`` (a KeyError names an
    unknown arm)."""
    name = ARCHIVE_PREFIX if known_arm(arm) == SHIPPED else arm
    return Path(root) / f"{name}_s{seed}"


def train_command(arm: str, seed: int, root: Path = RUN_ROOT, env_id: str = ENV_ID,
                  python: str = "python", vec_env: str = "subproc",
                  timesteps: int = BUDGET) -> list[str]:
    """The ``python -m train`` argv of ``arm`` (a KeyError names an unknown one) and
    ``seed``: the ablation's config for ``timesteps`` steps, its run folder, validation every
    :data:`EVERY` steps on :data:`EVAL_EPISODES` episodes, checkpoints every :data:`EVERY`,
    then the arm's env kwargs (each ``--env-kwargs KEY=VALUE``, the value as JSON, which the
    option reads as YAML)."""
    known_arm(arm)
    cmd = [python, "-m", "train", "--env", env_id, "--hyperparams", CONFIG,
           "--seed", str(seed), "--timesteps", str(timesteps),
           "--eval-freq", str(EVERY), "--eval-episodes", str(EVAL_EPISODES),
           "--checkpoint-freq", str(EVERY), "--run-dir", str(run_folder(arm, seed, root)),
           "--vec-env", vec_env, "--no-progress-bar"]
    for key, value in ARMS[arm].env_kwargs.items():
        cmd += ["--env-kwargs", f"{key}={json.dumps(value)}"]
    return cmd


def config_env_kwargs(env_id: str = ENV_ID, config: str = CONFIG) -> dict[str, Any]:
    """The ``env_kwargs`` of ``env_id`` in the ablation's PPO config (its physics)."""
    return dict(load_hyperparams(config, env_id).get("env_kwargs") or {})


@dataclass
class GateCounts:
    """Steps on which one gate was open, of the probe's steps before the first hand-object
    contact and of its successful episodes' steps at the lift height; and the successful
    episodes whose gate stayed closed on every step at the height (no lift or hold reward)."""

    before_contact: int = 0
    open_before_contact: int = 0
    at_height: int = 0
    open_at_height: int = 0
    never_open_at_height: int = 0

    def add(self, is_open: bool, touched: bool, at_height: bool) -> None:
        if not touched:
            self.before_contact += 1
            self.open_before_contact += is_open
        if at_height:
            self.at_height += 1
            self.open_at_height += is_open


def gate_probe(episodes: int, env_id: str = ENV_ID,
               env_kwargs: Mapping[str, Any] | None = None,
               seed: int = PROBE_SEED) -> tuple[int, dict[str, GateCounts]]:
    """(successful episodes, gate arm -> :class:`GateCounts`) over ``episodes`` episodes of
    the scripted reference (seeds ``seed + i``). Both gates are read on the same steps of
    one plain env: a gate changes the reward only, never the trajectory."""
    import gymnasium as gym

    import grasp_env  # noqa: F401  (registers the ids)
    from agents.scripted_lift import ScriptedLiftAgent

    gates = {arm: RewardGate(str(ARMS[arm].env_kwargs["lift_gate"]),
                             float(ARMS[arm].env_kwargs.get("lift_gate_margin", 0.0)),
                             float(ARMS[arm].env_kwargs.get("lift_gate_force", 1.0)))
             for arm in ("gate_load_margin", "gate_contacts")}
    counts = {arm: GateCounts() for arm in gates}
    env = gym.make(env_id, **dict(config_env_kwargs(env_id) if env_kwargs is None
                                  else env_kwargs))
    task = env.unwrapped.task
    successes = 0
    try:
        for i in range(episodes):
            obs, info = env.reset(seed=seed + i)
            agent = ScriptedLiftAgent(env)
            agent.reset(obs, info)
            steps, touched, done = [], False, False
            while not done:
                obs, _, terminated, truncated, info = env.step(agent.predict(obs))
                touched = touched or info["contact_count"] > 0
                forces = task.finger_forces()
                steps.append((touched, env.unwrapped.outcome.at_height,
                              {a: g.is_open(info["load_margin"], forces, THUMB)
                               for a, g in gates.items()}))
                done = terminated or truncated
            success = bool(info["is_success"]) and not terminated
            successes += success
            for arm, c in counts.items():
                for was_touched, at_height, opened in steps:
                    c.add(opened[arm], was_touched, success and at_height)
                c.never_open_at_height += success and not any(
                    opened[arm] for _, at_height, opened in steps if at_height)
    finally:
        env.close()
    return successes, counts


def probe_report(episodes: int, env_id: str) -> str:
    """The probe's markdown table."""
    successes, counts = gate_probe(episodes, env_id)
    lines = [f"{env_id}, {config_env_kwargs(env_id)}, scripted reference, {episodes} "
             f"episodes (seeds {PROBE_SEED} + i), {successes} successful", "",
             "| arm | open before the first contact | open at the lift height (successful "
             "episodes) | successful episodes never open at the height |", "|---|---|---|---|"]
    for arm, c in counts.items():
        before = c.open_before_contact / max(c.before_contact, 1)
        held = c.open_at_height / max(c.at_height, 1)
        lines.append(f"| {arm} | {c.open_before_contact} / {c.before_contact} "
                     f"({before:.1%}) | {c.open_at_height} / {c.at_height} ({held:.1%}) | "
                     f"{c.never_open_at_height} / {successes} |")
    return "\n".join(lines)


def listing(arms: Sequence[str], seeds: Sequence[int], root: Path = RUN_ROOT,
            vec_env: str = "subproc") -> str:
    """The training commands of ``arms`` and ``seeds`` (background, with a log), each with the
    command that archives its run and evaluates it held out. :data:`SHIPPED`'s runs are the
    config's own, already trained as the archive arm ``staged``: its command is printed as a
    comment, not to be run again."""
    lines = []
    for seed in seeds:
        for arm in arms:
            run = run_folder(arm, seed, root)
            cmd = shlex.join(train_command(arm, seed, root, vec_env=vec_env))
            lines.append(f"# {arm} (archive arm {archive_arm(arm)}): {ARMS[arm].description}")
            if arm == SHIPPED:
                lines += [f"# its seed {seed} is the {ARCHIVE_PREFIX} arm's run ({run}), "
                          f"trained as that arm: not trained again here. Its command was:",
                          f"#   {cmd}"]
                continue
            lines += [f"{cmd} > {shlex.quote(str(run.with_suffix('.log')))} 2>&1 &",
                      f"#   then: python -m benchmarks.lift_learning held-out "
                      f"{shlex.quote(str(run))} --arm {archive_arm(arm)} --episodes 200"]
    return "\n".join(lines)


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(
        prog="python -m benchmarks.lift_arms",
        description="Print the lift ablation's training commands (background, with a log).")
    parser.add_argument("--arm", nargs="+", choices=arm_names(), default=list(arm_names()))
    parser.add_argument("--seeds", nargs="+", type=int, default=[0, 1, 2])
    parser.add_argument("--root", type=Path, default=RUN_ROOT)
    parser.add_argument("--vec-env", choices=("subproc", "dummy"), default="subproc",
                        help="python -m train --vec-env (default: subproc)")
    parser.add_argument("--probe", type=int, metavar="N",
                        help="instead: how often each gate is open on N scripted episodes")
    parser.add_argument("--env", default=ENV_ID, help="the probe's env id")
    args = parser.parse_args(argv)
    if args.probe is not None:
        print(probe_report(args.probe, args.env))
        return 0
    print(listing(args.arm, args.seeds, args.root, args.vec_env))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
