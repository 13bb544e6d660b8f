"""``python -m eval``: evaluate an agent over seeded held-out episodes and write a report.

Outputs in ``--out``: ``results.json`` (everything, including every episode), ``results.md``
(Markdown tables), ``plots/*.png`` with ``--plots``, ``videos/episode_<i>.mp4`` with
``--video K`` and ``mujoco_warnings.log`` if MuJoCo warned. A checkpoint is evaluated only on
the env (and env kwargs) it was trained on unless ``--allow-env-mismatch``.
"""

from __future__ import annotations

import datetime as _dt
import json
import os
import sys
import time
from pathlib import Path
from typing import Any

os.environ.setdefault("MUJOCO_GL", "egl")

from eval.config import EvalConfig  # noqa: E402
from eval.training_env import check_training_env, trained_env  # noqa: E402
from run_tools.argparse_bridge import parse_dataclass, parse_key_values  # noqa: E402
from run_tools.atomic import atomic_write_text  # noqa: E402
from run_tools.checkpoints import read_state  # noqa: E402
from run_tools.envs import make_env  # noqa: E402
from run_tools.errors import UsageError, run_cli  # noqa: E402
from run_tools.provenance import collect_versions  # noqa: E402
from run_tools.runtime import (  # noqa: E402
    mujoco_warnings_to,
    route_mujoco_warnings,
    set_torch_threads,
)
from run_tools.seeds import check_seed, eval_episode_seeds  # noqa: E402

#: MuJoCo's warnings during the evaluation (instead of MUJOCO_LOG.TXT in the cwd).
MUJOCO_LOG = "mujoco_warnings.log"

DESCRIPTION = (
    "Evaluate a PPO checkpoint, the random agent or a registered scripted agent over N "
    "seeded held-out episodes: success with a 95 % Wilson interval, grasp metrics, "
    "breakdowns by object size/weight/material, plots and videos."
)


def _training_info(agent: Any) -> dict[str, Any] | None:
    """Timesteps of the loaded model and the wall-clock of the run that produced it."""
    files = getattr(agent, "files", None)
    if files is None:
        return None
    timesteps = getattr(agent, "timesteps", None)  # exported policies carry their own
    if timesteps is None:
        timesteps = agent.model.num_timesteps
    info: dict[str, Any] = {"model_timesteps": int(timesteps),
                            "model_file": str(files.model),
                            "vecnormalize_file": str(files.vecnormalize)
                            if files.vecnormalize else None}
    if files.run_dir is not None:
        state = read_state(files.run_dir) or {}
        info["run_dir"] = str(files.run_dir)
        info["run_timesteps"] = state.get("num_timesteps")
        info["run_wall_clock_s"] = state.get("wall_clock_s")
        sessions = state.get("sessions") or []
        info["commands"] = [s.get("command") for s in sessions]
    return info


def evaluate(cfg: EvalConfig) -> dict[str, Any]:
    """Run the evaluation described by ``cfg``; write and return the results."""
    cfg.validate()
    check_seed(cfg.seed)
    seeds = eval_episode_seeds(cfg.seed, cfg.episodes)
    route_mujoco_warnings()  # to the "mujoco" logger, never MUJOCO_LOG.TXT in the cwd
    env_kwargs = parse_key_values(cfg.env_kwargs, "--env-kwargs")
    if cfg.video:
        env_kwargs.setdefault("render_mode", "rgb_array")
    env = make_env(cfg.env, env_kwargs)
    if not hasattr(env.action_space, "low"):
        raise UsageError(f"--env {cfg.env!r}: only Box action spaces are supported")

    from agents.policies import make_agent
    from eval.episodes import run_episodes
    from eval.report import summarize

    if cfg.agent == "ppo":
        set_torch_threads(cfg.torch_threads)
    from eval.exported_agent import load_exported_agent, rllib_policy_file

    extra = {"which": cfg.model} if cfg.agent == "ppo" else {}
    exported = rllib_policy_file(cfg.checkpoint, cfg.model) if cfg.agent == "ppo" else None
    if exported is not None:  # an RLlib run folder or exported policy: no Ray needed
        agent = load_exported_agent(exported, env, seed=cfg.seed)
    else:
        agent = make_agent(cfg.agent, env, checkpoint=cfg.checkpoint, seed=cfg.seed, **extra)
    files = getattr(agent, "files", None)
    trained = trained_env(files.run_dir) if files is not None else None
    mismatch = check_training_env(trained, cfg.env, env_kwargs, cfg.allow_env_mismatch)
    if mismatch:
        print(f"warning: {mismatch}", file=sys.stderr)
    out = Path(cfg.out)
    out.mkdir(parents=True, exist_ok=True)
    t0 = time.monotonic()
    try:
        with mujoco_warnings_to(out / MUJOCO_LOG):
            records, videos = run_episodes(env, agent, seeds, cfg.deterministic, cfg.video)
    finally:
        fps = float(env.metadata.get("render_fps") or 30)
        env.close()
    meta = {
        "env": cfg.env,
        "agent": cfg.agent,
        "agent_label": cfg.label or cfg.agent,
        "checkpoint": cfg.checkpoint,
        "deterministic": cfg.deterministic,
        "seed": cfg.seed,
        "eval_seeds": [seeds[0], seeds[-1]],
        "env_kwargs": {k: v for k, v in env_kwargs.items() if k != "render_mode"},
        "training": _training_info(agent),
        "training_env": trained,
        "warnings": [mismatch] if mismatch else [],
        "eval_wall_clock_s": round(time.monotonic() - t0, 3),
        "created_utc": _dt.datetime.now(_dt.UTC).isoformat(timespec="seconds"),
        "versions": collect_versions(),
    }
    results = summarize(records, meta)
    results["artefacts"] = {}
    _write(results, out)  # results first: a plotting/video failure must not lose them
    artefacts: dict[str, str] = {}
    if videos:
        from eval.video import write_video

        for i, frames in enumerate(videos):
            path = write_video(frames, out / "videos" / f"episode_{i:03d}", fps)
            artefacts[f"video_{i}"] = str(path)
    if cfg.plots:
        artefacts.update(_plots(results, out / "plots"))
    if artefacts:
        results["artefacts"] = artefacts
        _write(results, out)
    return results


def _write(results: dict[str, Any], out: Path) -> None:
    from eval.report import results_markdown

    atomic_write_text(out / "results.json", json.dumps(results, indent=2) + "\n")
    atomic_write_text(out / "results.md", results_markdown(results))


def _plots(results: dict[str, Any], plot_dir: Path) -> dict[str, str]:
    from eval.plots import plot_learning_curves, plot_success_bins, plot_tension_vs_weight

    made: dict[str, str] = {}
    run_dir = (results.get("training") or {}).get("run_dir")
    if run_dir:
        p = plot_learning_curves([Path(run_dir)], plot_dir / "learning_curves.png")
        if p:
            made["learning_curves"] = str(p)
    for name in ("size", "weight", "material"):
        p = plot_success_bins(results, name, plot_dir / f"success_by_{name}.png")
        if p:
            made[f"success_by_{name}"] = str(p)
    p = plot_tension_vs_weight(results, plot_dir / "tension_vs_weight.png")
    if p:
        made["tension_vs_weight"] = str(p)
    return made


def main(argv: list[str]) -> int:
    cfg, _ = parse_dataclass(EvalConfig, argv, prog="python -m eval", description=DESCRIPTION)
    results = evaluate(cfg)
    from eval.report import fmt_success

    s = results["summary"]
    print(f"{cfg.agent} on {cfg.env}: {s['episodes']} episodes, success "
          f"{fmt_success(s['success'])}, mean return {s['mean_return']:.4g} -> "
          f"{Path(cfg.out) / 'results.json'}")
    return 0


def cli(argv: list[str] | None = None) -> int:
    return run_cli(main, argv)
