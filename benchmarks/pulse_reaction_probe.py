"""Feasibility probe (not a benchmark): can strong downward pulses and a
window-mean crush limit separate a reactive grip from a constant one on GraspCylinder?

Idea: a crush limit on the grip force averaged over ``WINDOW`` steps, below the grip a
downward pulse of K weights needs ((1 + K) m g / mu by friction alone), defeats every
constant command (it either crushes or slips during the pulse) but not a grip that squeezes
only while the pulse lasts. The probe patches the candidate-v1 cylinder (its own pulses off)
with one pulse per episode straight down (``DUR`` steps, raised-cosine ramps of ``RAMP``
steps) and an episode crush limit of C x m g / mu, and runs a reactive privileged grip (the
scripted agent's latched grip for the weight, plus the LP grip for the sensed pulse, 1.3 x
its value plus twice its trend; ``preview``: the pulse of the coming step instead of the
last one) or a constant command. It sets the episode's pulse and crush limit through the
env's probe hooks (``set_disturbance``, ``set_crush_limit``).

    python benchmarks/pulse_reaction_probe.py K C WINDOW reactive|baseline|const:<a> \
        [EPISODES [DUR RAMP [preview]]]

Measured (12 episodes, seeds 9000-9011; docs/hold_v1_rules.md, "Where it stands"): even
max squeeze holds 2 / 12 through a 3-weight pulse, so the pulses a constant grip cannot
survive under a crush limit also defeat every grip this simulated hand can apply.
"""

import math
import sys

import gymnasium as gym
import numpy as np

import grasp_env  # noqa: F401  (registers the envs)
from agents.scripted import MechanicsGripAgent
from grasp_env.envs.config import V1_CANDIDATE_KWARGS

K = float(sys.argv[1])  # pulse force, weights, straight down
C = float(sys.argv[2])  # crush limit, multiples of G_min = m g / mu (window mean)
WINDOW = int(sys.argv[3])  # crush window, env steps
WHO = sys.argv[4]  # reactive | baseline | const:<level>
N = int(sys.argv[5]) if len(sys.argv) > 5 else 20
DUR = int(sys.argv[6]) if len(sys.argv) > 6 else 5  # pulse length, env steps (0.2 s)
RAMP = int(sys.argv[7]) if len(sys.argv) > 7 else 2  # raised-cosine ramp, env steps
PREVIEW = len(sys.argv) > 8 and sys.argv[8] == "preview"


class Pulse:
    """One downward pulse of K weights starting at env step ``start``."""

    def __init__(self, start: int, weight: float) -> None:
        self.start, self.weight = start, weight

    def at(self, step: int) -> np.ndarray:
        k = step - self.start
        wrench = np.zeros(6)
        if 0 <= k < DUR:
            env = min(1.0, (k + 1) / (RAMP + 1), (DUR - k) / (RAMP + 1))
            wrench[2] = -K * self.weight * math.sin(0.5 * math.pi * env) ** 2
        return wrench


class Reactive(MechanicsGripAgent):
    """The latched grip for the weight, plus (unlatched) the LP grip for the sensed pulse."""

    def reset(self, obs=None, info=None):
        super().reset(obs, info)
        self.prev = np.zeros(3)

    def predict(self, obs, deterministic=True):
        base = self.env
        sensed = base.disturbance.at(base.step_count + (1 if PREVIEW else 0))[:3]
        trend = sensed - self.prev
        self.prev = sensed
        t0 = self.tensions()
        t = np.maximum(t0, self.last_tension) if self.latched else t0
        self.latched = self.latched or bool(np.any(t != self.closing))
        self.last_tension = t
        if np.linalg.norm(sensed) > 0:
            tp = self.grip_tensions(1.3 * (sensed + 2 * trend))
            t = np.maximum(t, self.t_max if tp is None else tp)
        return (2.0 * t / self.t_max - 1.0).astype(np.float32)


def main() -> None:
    kw = dict(V1_CANDIDATE_KWARGS["cylinder"])
    kw.update(disturbance_pulses=0, crush_scale=1.0, crush_window=WINDOW)
    env = gym.make("grasp_env/GraspCylinder-v0", **kw)
    u = env.unwrapped
    succ = crushed = 0
    peak = []
    for ep in range(N):
        obs, info = env.reset(seed=9000 + ep)
        weight = info["object"]["mass"] * 9.81
        g_min = weight / info["object"]["mu"]
        u.set_crush_limit(C * g_min)
        rng = np.random.default_rng(ep)
        u.set_disturbance(Pulse(int(rng.integers(u.hold_step + 2, u.time_horizon - DUR)),
                                weight))
        agent = None
        if WHO.startswith("const:"):
            action = np.full(16, float(WHO.split(":")[1]), np.float32)
        else:
            agent = Reactive(env) if WHO == "reactive" else MechanicsGripAgent(env)
            agent.reset(obs, info)
        done, top = False, 0.0
        while not done:
            obs, _, term, trunc, info = env.step(action if agent is None else agent.predict(obs))
            done = term or trunc
            top = max(top, info["grip_force"] / g_min)
        succ += info["is_success"]
        crushed += bool(info.get("crushed"))
        peak.append(top)
    print(f"K={K} C={C} window={WINDOW} {WHO}: success {succ}/{N}, crushed {crushed}, "
          f"largest window-mean grip / G_min, median over episodes {np.median(peak):.2f}")


if __name__ == "__main__":
    main()
