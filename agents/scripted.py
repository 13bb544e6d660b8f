"""Scripted reference agents for the grasp envs: mechanics-derived grip and max squeeze.

* ``scripted`` (:class:`MechanicsGripAgent`): closes the hand with a fixed closing
  tension until the fingers touch, then commands the tendon tensions that the mechanics
  say hold the object: ``grasp_env.mechanics.assess`` of its contacts (the env's reward's
  assembly, ``envs.grasp_mechanics.assess_hand_contacts``, with the reference backend): the
  minimum-grip LP for the object's weight times a safety factor, mapped to joint torques
  (J^T f at MuJoCo's contacts) and to tendon tensions by tendon statics (bounded least
  squares with the springs,
  ``grasp_env.mechanics.statics.TendonStatics``). It is *privileged*: it
  reads the MuJoCo state and the true mass (``env.unwrapped.agent_view``), not the
  observation - a reference that shows the task is solvable, not a policy a robot could run as is.
  With the candidate v1 rules on (``envs.config.V1_CANDIDATE_KWARGS``) it also knows the
  rules: the LP load adds the largest disturbance pulse (``disturbance_force`` weights, along
  gravity, the worst case for a friction grip), and with a crush limit it scales its
  tensions down whenever the grip force passes :data:`CRUSH_CAP` of the limit (a gentler
  closing profile, tried, dropped most objects: the fingers then never close firmly). With
  those options off every step is v0's, bit for bit.
* ``max_squeeze``: every tendon at T_max on every step (action +1).

Both register with ``agents.policies.register_agent``; ``random`` is built in there.
"""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np

from agents.policies import register_agent
from grasp_env import constants
from grasp_env.envs import features
from grasp_env.envs.engine import TaskEnv
from grasp_env.envs.grasp import GraspEnv
from grasp_env.envs.grasp_mechanics import assess_hand_contacts
from grasp_env.mechanics.statics import TendonStatics

__all__ = ["ConstantTensionAgent", "MechanicsGripAgent"]

#: Tendons pulled while closing, as a fraction of their T_max: the finger flexors and the
#: thumb's opposition; everything else relaxed.
CLOSING: dict[str, float] = {
    "thumb_flexor": 0.45,
    "thumb_opponens": 0.6,
    "thumb_adductor": 0.3,
    "index_flexor": 0.5,
    "middle_flexor": 0.5,
    "ring_flexor": 0.5,
    "ring_arch": 0.3,
}


def _grasp_env(env: gym.Env) -> Any:
    base = env.unwrapped  # any task on the engine: the lift tasks' grip is this agent's too
    if not isinstance(base, TaskEnv):
        raise ValueError(f"the scripted agents need a grasp_env environment, got {base!r}")
    return base


#: Per-object defaults (measured over 40 seeds each, see docs/hold_tasks.md). The
#: apex-down pyramid is a wedge: its faces' inward normals point up, so squeezing harder
#: lifts it out of the hand; its profile closes with a uniform 25 % co-contraction of all
#: tendons (stiff but gentle) and tops it up where the statics ask for more.
PROFILES: dict[str, dict[str, float]] = {
    "cylinder": {"safety": 2.0, "floor": 0.5, "closing_scale": 1.0, "cocontraction": 0.0},
    "pyramid": {"safety": 1.2, "floor": 1.0, "closing_scale": 0.0, "cocontraction": 0.25},
}


#: Fraction of the crush limit the agent keeps its grip force under.
CRUSH_CAP = 0.6

#: With an upright bound (v1), the ring finger's tendons at this fraction of what the
#: closing profile and the statics ask: its contacts are the lowest on the object (~25 mm
#: below the com), and at full tension they tip a low-friction cylinder onto the palm the
#: moment its weight comes on (metal and glass: 30-45 degrees from upright; at 0.5 the
#: median tilt is ~11 degrees; 48 seeds, docs/hold_v1_rules.md).
UPRIGHT_TENDON_SCALE: dict[str, float] = {"ring_flexor": 0.5, "ring_arch": 0.5}
#: ... and no tendon below its closing tension (``floor`` 1; v0's cylinder profile 0.5): the
#: statics' grip for a heavy cylinder may unload a finger whose contact keeps it upright
#: (100 tuning seeds: floor 0.5 holds 81 %, 0.8 87 %, 1.0 91 %).
UPRIGHT_FLOOR = 1.0


class MechanicsGripAgent:
    """Tendon tensions from the minimum-grip LP + tendon statics (see module docstring).

    Args:
        env: a grasp_env environment (wrapped or not).
        safety: factor on the object's weight fed to the LP (>= 1).
        min_fingers: fingers in contact before switching from closing to the statics grip.
        floor: lower bound on each commanded tension as a fraction of its closing tension,
            so the hand stays closed where the LP leaves a finger unloaded.
        closing_scale: factor on the :data:`CLOSING` tensions.
        cocontraction: fraction of T_max added to every tendon's closing tension
            (antagonists included): joint stiffness that steadies the grip.
        Unset values come from :data:`PROFILES` for the env's object kind.
    """

    def __init__(self, env: gym.Env, safety: float | None = None, min_fingers: int = 3,
                 floor: float | None = None, closing_scale: float | None = None,
                 cocontraction: float | None = None) -> None:
        self.env = _grasp_env(env)
        rules = self.env.config
        self.fragile = rules.fragility.active
        #: the largest pulse force, in weights, the grip must carry on top of the weight.
        self.pulse = rules.disturbance.force_scale if rules.disturbance.active else 0.0
        prof = PROFILES[self.env.agent_view.shape.kind]
        # the lift tasks reuse this grip and have no upright bound (LiftConfig has no field)
        upright = (getattr(rules, "upright_angle", None) is not None
                   and self.env.agent_view.shape.kind == "cylinder")
        safety = prof["safety"] if safety is None else safety
        floor = (UPRIGHT_FLOOR if upright else prof["floor"]) if floor is None else floor
        closing_scale = prof["closing_scale"] if closing_scale is None else closing_scale
        cocontraction = prof["cocontraction"] if cocontraction is None else cocontraction
        if not safety >= 1.0:
            raise ValueError(f"safety must be >= 1, got {safety!r}")
        #: per-tendon factor on the closing and statics tensions (all 1 without an upright
        #: bound, so v0's actions are unchanged bit for bit).
        self.tendon_scale = np.array([UPRIGHT_TENDON_SCALE.get(n, 1.0) if upright else 1.0
                                      for n in constants.ALL_TENDONS])
        self.closing_scale, self.cocontraction = closing_scale, cocontraction
        self._read_model()
        self.safety = float(safety)
        self.min_fingers = int(min_fingers)
        self.floor = float(floor)
        #: latch from the first step (never below the closing tensions) under the upright
        #: profile: the LP's first grip may relax a closing finger for one step, enough to
        #: let a heavy cylinder start to tip (v0: the latch starts with the first LP grip).
        self.latch_from_start = upright
        self.last_tension = self.closing.copy()
        self.latched = upright

    def _read_model(self) -> None:
        """T_max, the tendon statics and the closing tensions of the env's current model
        (a hand drawn per episode comes with its own model)."""
        view = self.env.agent_view
        self._model = view.model
        t_max = view.t_max
        self.t_max = t_max
        self.statics = TendonStatics(view.model, view.ids.tendons, view.ids.hand_dof)
        self.closing = np.zeros(len(view.ids.actuators))
        for i, name in enumerate(constants.ALL_TENDONS):
            frac = self.closing_scale * CLOSING.get(name, 0.0) + self.cocontraction
            self.closing[i] = min(frac, 1.0) * t_max[i] * self.tendon_scale[i]

    def reset(self, obs: np.ndarray | None = None, info: dict | None = None) -> None:
        if self.env.agent_view.model is not self._model:  # another hand size this episode
            self._read_model()
        self.last_tension = self.closing.copy()
        self.latched = self.latch_from_start

    def tensions(self) -> np.ndarray:
        """Tendon tensions (N) for the current MuJoCo state."""
        t = self.grip_tensions(np.zeros(3))
        return self.closing.copy() if t is None else t

    def grip_tensions(self, extra_force: np.ndarray) -> np.ndarray | None:
        """The statics grip for ``safety`` (+ the largest pulse) x the weight plus
        ``extra_force`` (3,) N: the closing tensions while fewer than ``min_fingers`` touch,
        None when the contacts cannot carry that load."""
        e = self.env.agent_view
        m, d, ids = e.model, e.data, e.ids
        cs = features.hand_object_contacts(m, d, e.object_geom_mask, ids.geom_finger)
        if cs.fingers_in_contact(ids.n_fingers) < self.min_fingers:
            return self.closing.copy()
        load = (self.safety + self.pulse) * e.object.mass * m.opt.gravity + extra_force
        # the reference backend (HiGHS LP, mj_jac + bounded least squares): this agent is
        # the readable oracle, the env's reward uses the compiled twins of the same chain
        quality = assess_hand_contacts(cs, d.xipos[ids.object_body], load, self.statics, d,
                                       m.geom_bodyid, backend="reference", quality=False,
                                       max_tension=self.t_max)
        if not quality.grip_feasible:
            return None
        return np.clip(np.maximum(quality.tensions * self.tendon_scale,
                                  self.floor * self.closing), 0.0, self.t_max)

    def predict(self, obs: np.ndarray, deterministic: bool = True) -> np.ndarray:
        # Latch: never relax a tendon within an episode, so the grip does not creep as the
        # contact set (and with it the LP optimum) changes from step to step.
        t = np.maximum(self.tensions(), self.last_tension) if self.latched else self.tensions()
        self.latched = self.latched or bool(np.any(t != self.closing))
        if self.fragile:
            t = self.under_crush_cap(t)
        self.last_tension = t
        return (2.0 * t / self.t_max - 1.0).astype(np.float32)

    def under_crush_cap(self, t: np.ndarray) -> np.ndarray:
        """``t`` scaled down by the grip force's excess over :data:`CRUSH_CAP` x the limit."""
        e = self.env.agent_view
        cs = features.hand_object_contacts(e.model, e.data, e.object_geom_mask,
                                           e.ids.geom_finger)
        grip = float(cs.normal_forces.sum())
        cap = CRUSH_CAP * self.env.crush_limit
        return t * (cap / grip) if grip > cap else t


class ConstantTensionAgent:
    """Every tendon at the same fraction of its T_max, every step, whatever it observes.

    ``fraction=1`` is the max-squeeze agent (co-contraction included); ``fraction=0.5``
    (action 0, the mean of an untrained Gaussian policy) is the half-tension agent, the
    baseline a learned policy must beat on effort, since it already holds most objects.
    """

    def __init__(self, env: gym.Env, fraction: float = 1.0) -> None:
        if not 0.0 <= fraction <= 1.0:
            raise ValueError(f"fraction must be in [0, 1], got {fraction!r}")
        self.action = np.full(env.action_space.shape, 2.0 * fraction - 1.0, dtype=np.float32)

    def predict(self, obs: np.ndarray, deterministic: bool = True) -> np.ndarray:
        return self.action.copy()


def make_scripted_agent(env: gym.Env, checkpoint: Any = None, seed: int = 0,
                        **kwargs: Any) -> MechanicsGripAgent:
    if not isinstance(_grasp_env(env), GraspEnv):  # its 16 tendon actions are the hold tasks'
        raise ValueError(f"the scripted agent is for the grasp_env hold tasks, got "
                         f"{env.unwrapped!r} (the lift tasks: scripted_lift)")
    return MechanicsGripAgent(env, **kwargs)


def make_max_squeeze_agent(env: gym.Env, checkpoint: Any = None, seed: int = 0,
                           **kwargs: Any) -> ConstantTensionAgent:
    return ConstantTensionAgent(env, fraction=1.0)


def make_half_tension_agent(env: gym.Env, checkpoint: Any = None, seed: int = 0,
                            **kwargs: Any) -> ConstantTensionAgent:
    return ConstantTensionAgent(env, fraction=0.5)


register_agent("scripted", make_scripted_agent,
               description="privileged mechanics grip: min-grip LP x safety -> tendon statics")
register_agent("max_squeeze", make_max_squeeze_agent,
               description="all tendons at T_max every step")
register_agent("half_tension", make_half_tension_agent,
               description="all tendons at T_max / 2 every step (action 0)")
