"""Measure the hand model's contact settings and speed: ``python -m benchmarks.hand_measure``.

For each setting: build the default scene, close all flexors at full tension over 1 s with the
support in place, release the support, hold 2 s and report how far the object slid down and
which links touch it; then time raw ``mj_step`` on the grasping scene. Results are in the
model card; rerun after changing contact parameters.

``--timestep``, ``--iterations`` and ``--tolerance`` run the same sweep with those solver options
instead of the model's (2 ms, 100, 1e-8), to measure a cheaper candidate physics
(docs/v1_physics.md) on the same scene: every phase keeps its length in
seconds, so only the integration changes. Joint-limit time constants below 2 x timestep are
raised to it by MuJoCo (refsafe), as they would be in an env stepped at that timestep.
"""

from __future__ import annotations

import argparse
import itertools
import math
import time
from dataclasses import dataclass

import mujoco
import numpy as np

from grasp_env import constants
from grasp_env.hand.params import FINGERS, HandParams
from grasp_env.hand.scene import build_scene, release_support, reset_scene
from grasp_env.hand.tendons import TENDONS
from grasp_env.shapes import CylinderSpec


@dataclass(frozen=True)
class SolverOptions:
    """Solver options that replace the model's for a measurement; None keeps the model's."""

    timestep: float | None = None
    iterations: int | None = None
    tolerance: float | None = None

    def __post_init__(self) -> None:
        for name in ("timestep", "tolerance"):
            v = getattr(self, name)
            if v is not None and (isinstance(v, bool) or not isinstance(v, (int, float))):
                raise ValueError(f"{name} must be a real number or None, got {v!r}")
        t, n, tol = self.timestep, self.iterations, self.tolerance
        if t is not None and not (math.isfinite(t) and 0.0 < t <= 0.04):
            raise ValueError(f"timestep must be in (0, 0.04] s, got {t!r}")
        if n is not None and (isinstance(n, bool) or not isinstance(n, int) or n < 1):
            raise ValueError(f"iterations must be an integer >= 1, got {n!r}")
        if tol is not None and not (math.isfinite(tol) and tol >= 0.0):
            raise ValueError(f"tolerance must be finite and >= 0, got {tol!r}")

    def apply(self, spec: mujoco.MjSpec) -> None:
        """Write the options that are set into ``spec.option``."""
        if self.timestep is not None:
            spec.option.timestep = self.timestep
        if self.iterations is not None:
            spec.option.iterations = self.iterations
        if self.tolerance is not None:
            spec.option.tolerance = self.tolerance


MODEL_SOLVER = SolverOptions()


def _touching(model: mujoco.MjModel, data: mujoco.MjData) -> list[str]:
    og = model.geom(constants.OBJECT_GEOM).id
    owner = {model.body(b).id: f for f in FINGERS for b in constants.BODY_NAMES[f]}
    owner[model.body(constants.PALM_BODY).id] = "palm"
    seen = set()
    for i in range(data.ncon):
        c = data.contact[i]
        if og in (c.geom1, c.geom2):
            other = c.geom2 if c.geom1 == og else c.geom1
            seen.add(owner.get(int(model.geom_bodyid[other]), "env"))
    return sorted(seen)


def hold_trial(
    friction: float,
    cone: str = "elliptic",
    condim: int = 3,
    noslip: int = 0,
    impratio: float = 100.0,
    tension_scale: float = 1.0,
    params: HandParams | None = None,
    mass: float = 0.1,
    solver: SolverOptions = MODEL_SOLVER,
) -> dict:
    """Slip of the default cylinder over 2 s of holding: total (mm, + = down) and the creep
    rate between 0.5 s and 2 s after release (mm/s); contacts and a warning flag."""
    spec = build_scene(params, CylinderSpec(friction=friction, mass=mass))
    solver.apply(spec)
    spec.option.cone = (
        mujoco.mjtCone.mjCONE_ELLIPTIC if cone == "elliptic" else mujoco.mjtCone.mjCONE_PYRAMIDAL
    )
    spec.option.noslip_iterations = noslip
    spec.option.impratio = impratio
    for g in spec.geoms:
        if g.name == constants.OBJECT_GEOM:
            g.condim = condim
    model = spec.compile()
    data = mujoco.MjData(model)
    reset_scene(model, data)
    flex = np.array([t.t_max if t.name.endswith("_flexor") else 0.0 for t in TENDONS])
    flex *= tension_scale
    dt = model.opt.timestep
    for i in range(int(1.3 / dt)):
        data.ctrl[:] = -flex * min(1.0, i * dt / 1.0)
        mujoco.mj_step(model, data)
    z0 = float(data.body(constants.OBJECT_BODY).xpos[2])
    release_support(model, data)
    for _ in range(int(0.5 / dt)):
        mujoco.mj_step(model, data)
    zh = float(data.body(constants.OBJECT_BODY).xpos[2])
    for _ in range(int(1.5 / dt)):
        mujoco.mj_step(model, data)
    z1 = float(data.body(constants.OBJECT_BODY).xpos[2])
    warn = any(data.warning[i].number for i in range(len(data.warning)))
    return {
        "slip_mm": 1000 * (z0 - z1),
        "creep_mm_s": 1000 * (zh - z1) / 1.5,
        "touching": _touching(model, data),
        "warning": warn,
    }


def step_rate(seconds: float = 2.0, which: str = "grasp", cone: str = "elliptic",
              solver: SolverOptions = MODEL_SOLVER) -> float:
    """Raw mj_step rate (steps/s): ``hand`` alone, ``idle`` scene, or scene in a ``grasp``."""
    from grasp_env.hand.model import REST_KEY, build_hand

    spec = build_hand() if which == "hand" else build_scene()
    solver.apply(spec)
    if cone != "elliptic":
        spec.option.cone = mujoco.mjtCone.mjCONE_PYRAMIDAL
    model = spec.compile()
    data = mujoco.MjData(model)
    mujoco.mj_resetDataKeyframe(model, data, model.key(REST_KEY).id)
    if which != "idle":
        data.ctrl[:] = [-t.t_max if t.name.endswith("_flexor") else 0.0 for t in TENDONS]
    for _ in range(500):
        mujoco.mj_step(model, data)
    n = int(seconds / model.opt.timestep)
    t0 = time.perf_counter()
    for _ in range(n):
        mujoco.mj_step(model, data)
    return n / (time.perf_counter() - t0)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--quick", action="store_true", help="default settings only")
    parser.add_argument("--timestep", type=float, default=None,
                        help="solver timestep, s (default: the model's)")
    parser.add_argument("--iterations", type=int, default=None,
                        help="solver iteration cap (default: the model's)")
    parser.add_argument("--tolerance", type=float, default=None,
                        help="solver tolerance (default: the model's)")
    args = parser.parse_args(argv)
    try:
        solver = SolverOptions(args.timestep, args.iterations, args.tolerance)
    except ValueError as e:
        parser.error(str(e))
    if solver != MODEL_SOLVER:
        print(f"solver options replacing the model's: {solver}\n")
    rows = (
        [(0.5, "elliptic", 3, 0, 1.0)]
        if args.quick
        else list(
            itertools.product(
                [0.25, 0.5, 1.0], ["elliptic", "pyramidal"], [3, 4], [0, 10], [1.0, 0.5]
            )
        )
    )
    print("| mu | cone | condim | noslip | T/T_max | slip 2 s (mm) | creep (mm/s) | touching |")
    print("|---|---|---|---|---|---|---|---|")
    for mu, cone, condim, noslip, scale in rows:
        r = hold_trial(mu, cone, condim, noslip, tension_scale=scale, solver=solver)
        flag = " WARNING" if r["warning"] else ""
        print(
            f"| {mu} | {cone} | {condim} | {noslip} | {scale} | {r['slip_mm']:.2f} | "
            f"{r['creep_mm_s']:.3f} | {','.join(r['touching'])}{flag} |"
        )
    if not args.quick:
        print("\n| mass (kg) | mu | slip 2 s (mm) | creep (mm/s) | held |")
        print("|---|---|---|---|---|")
        for mass, mu in itertools.product([0.1, 0.3, 1.0, 3.0], [0.25, 0.5]):
            r = hold_trial(mu, mass=mass, solver=solver)
            held = r["slip_mm"] < 5.0 and "thumb" in r["touching"]
            print(
                f"| {mass} | {mu} | {r['slip_mm']:.2f} | {r['creep_mm_s']:.3f} | "
                f"{'yes' if held else 'no'} |"
            )
    print()
    for which in ("hand", "idle", "grasp"):
        for cone in ("elliptic", "pyramidal"):
            rate = step_rate(which=which, cone=cone, solver=solver)
            print(f"raw mj_step, {which:<5} {cone:<9}: {rate:7.0f} /s")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
