"""A snapshot of one env (:class:`EnvState`): everything that decides its future steps.

``TaskEnv.get_state()`` returns one, ``TaskEnv.set_state(state)`` and
``reset(options={"state": state})`` put an env (the same one or a fresh ``gymnasium.make``
of the same id and arguments) back in it: replaying the same actions from there gives the
same observations, rewards, flags and info, bit for bit (``tests/test_state_api.py``). What it
holds (docs/state_api.md):

* the MuJoCo integration state (``mj_getState(..., mjSTATE_INTEGRATION)``: time, qpos, qvel,
  act, the solver's warm start, ctrl, applied forces, mocap poses, ...) and the forward
  kinematics of the last physics step (:data:`KINEMATICS`): after ``mj_step`` MuJoCo's
  positions lag ``qpos`` by one substep, and the observation and the hold task's release
  read them before the next step recomputes them;
* the episode's object (shape, mass, friction, material), which reset writes into the model,
  and the hand it was drawn for;
* the engine's counters and caches: step count, applied tensions, the task's last outcome,
  the grasp-mechanics cache (its reuse decides the next steps' figures), the crush window;
* the task's own state (trackers, release, wrist target, disturbance schedule);
* the env's random generator (the next reset's draws).

A state only fits an env of the same class and arguments (rendering aside): anything else
raises :class:`StateMismatchError`, naming what differs; a state whose contents were changed
after it was taken raises :class:`CorruptStateError` (its checksum covers the physics).
"""

from __future__ import annotations

import dataclasses
import hashlib
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import mujoco
import numpy as np

from grasp_env.hand.params import HandParams
from grasp_env.shapes import SceneObject

__all__ = ["CorruptStateError", "EnvState", "InvalidStateError", "KINEMATICS",
           "PHYSICS_STATE", "RENDER_FIELDS", "StateMismatchError", "as_env_state",
           "check_well_formed",
           "comparable_config", "config_difference", "read_kinematics",
           "read_only", "state_checksum", "write_kinematics"]

#: The MuJoCo state a snapshot holds (the full integration state).
PHYSICS_STATE = mujoco.mjtState.mjSTATE_INTEGRATION
#: ``MjData`` fields of the last forward pass a snapshot keeps (what is read before the next
#: ``mj_step`` recomputes them: the observation, the palm and object poses, rendering).
KINEMATICS: tuple[str, ...] = ("xpos", "xquat", "xmat", "xipos", "ximat", "geom_xpos",
                               "geom_xmat", "site_xpos", "site_xmat", "ten_length",
                               "sensordata", "subtree_com")
#: Config fields that do not change the dynamics (a state fits an env rendering otherwise).
RENDER_FIELDS: tuple[str, ...] = ("render_mode", "camera", "width", "height")


class InvalidStateError(ValueError):
    """A value given as an env state cannot be restored into this env."""


class StateMismatchError(InvalidStateError):
    """The state was taken from another env class, shape or set of arguments."""


class CorruptStateError(InvalidStateError):
    """The state is not a well-formed snapshot (wrong type, sizes, non-finite or altered)."""


def read_only(array: np.ndarray) -> np.ndarray:
    """A read-only copy of ``array``."""
    out = np.array(array, copy=True)
    out.flags.writeable = False
    return out


@dataclass(frozen=True, eq=False)
class EnvState:
    """One env's snapshot (see the module docstring). Arrays are read-only copies; the
    value pickles, so states can be stored and loaded in another process.

    ``env_class``: the env's qualified class name; ``config``: its validated arguments,
    rendering fields cleared (:func:`comparable_config`); ``hand``: the hand the scene was
    built for; ``obj``: the episode's object (None before the first reset); ``step``: env
    steps since reset; ``horizon``: the ``time`` observation's horizon; ``tension``: the
    last applied tendon tensions, N; ``outcome``: the task's last outcome; ``physics``:
    ``mj_getState(PHYSICS_STATE)``; ``kinematics``: :data:`KINEMATICS` by name;
    ``mechanics``, ``crush``, ``task``: the mechanics cache, crush window and task state
    (opaque to users); ``rng``: the generator's ``bit_generator.state``; ``checksum``: of
    the physics and counters (:func:`state_checksum`)."""

    env_class: str
    config: Any
    hand: HandParams
    obj: SceneObject | None
    step: int
    horizon: int
    tension: np.ndarray
    outcome: Any
    physics: np.ndarray
    kinematics: Mapping[str, np.ndarray]
    mechanics: Any
    crush: Any
    task: Mapping[str, Any]
    rng: Mapping[str, Any]
    checksum: str

    @property
    def time(self) -> float:
        """Simulated time of the snapshot, s (MuJoCo's ``data.time``)."""
        return float(self.physics[0])


def comparable_config(config: Any) -> Any:
    """``config`` with the rendering fields at fixed values: two envs whose comparable
    configs are equal step alike."""
    return dataclasses.replace(config, render_mode=None, camera="", width=1, height=1)


def config_difference(mine: Any, theirs: Any) -> list[str]:
    """Names of the fields in which two comparable configs differ."""
    if type(mine) is not type(theirs):
        return [f"config type {type(theirs).__name__} (this env: {type(mine).__name__})"]
    return [f.name for f in dataclasses.fields(mine)
            if getattr(mine, f.name) != getattr(theirs, f.name)]


def read_kinematics(data: mujoco.MjData) -> dict[str, np.ndarray]:
    """Read-only copies of :data:`KINEMATICS` from ``data``."""
    return {name: read_only(getattr(data, name)) for name in KINEMATICS}


def write_kinematics(data: mujoco.MjData, kinematics: Mapping[str, np.ndarray]) -> None:
    """Write :data:`KINEMATICS` back into ``data`` (shapes checked by the caller)."""
    for name in KINEMATICS:
        getattr(data, name)[...] = kinematics[name]


def state_checksum(physics: np.ndarray, kinematics: Mapping[str, np.ndarray], step: int,
                   tension: np.ndarray) -> str:
    """SHA-256 of the physics vector, the kinematics, the step count and the tensions."""
    digest = hashlib.sha256()
    digest.update(np.ascontiguousarray(physics, dtype=np.float64).tobytes())
    for name in KINEMATICS:
        digest.update(np.ascontiguousarray(kinematics[name], dtype=np.float64).tobytes())
    digest.update(int(step).to_bytes(8, "little", signed=True))
    digest.update(np.ascontiguousarray(tension, dtype=np.float64).tobytes())
    return digest.hexdigest()


def as_env_state(state: object) -> EnvState:
    """``state`` if it is an :class:`EnvState`, else :class:`CorruptStateError`."""
    if not isinstance(state, EnvState):
        raise CorruptStateError(f"an env state must be an EnvState (from env.get_state()), "
                                f"got {type(state).__name__}")
    return state


def check_well_formed(state: EnvState, model: mujoco.MjModel, data: mujoco.MjData,
                      n_tendons: int) -> None:
    """:class:`CorruptStateError` naming the first problem unless the arrays of ``state``
    fit ``model`` and its checksum matches."""
    size = mujoco.mj_stateSize(model, PHYSICS_STATE)
    physics = state.physics
    if not isinstance(physics, np.ndarray) or physics.shape != (size,):
        raise CorruptStateError(f"state.physics must be a ({size},) array for this model, got "
                                f"{getattr(physics, 'shape', type(physics).__name__)}")
    if not np.all(np.isfinite(physics)):
        raise CorruptStateError("state.physics is not finite")
    if not isinstance(state.kinematics, Mapping) or set(state.kinematics) != set(KINEMATICS):
        raise CorruptStateError(f"state.kinematics must hold {list(KINEMATICS)}")
    for name in KINEMATICS:
        want = getattr(data, name).shape
        got = np.shape(state.kinematics[name])
        if got != want:
            raise CorruptStateError(f"state.kinematics[{name!r}] has shape {got}, this model "
                                    f"needs {want}")
    if np.shape(state.tension) != (n_tendons,):
        raise CorruptStateError(f"state.tension must have shape ({n_tendons},), got "
                                f"{np.shape(state.tension)}")
    if not isinstance(state.step, int) or state.step < 0:
        raise CorruptStateError(f"state.step must be an int >= 0, got {state.step!r}")
    if state.checksum != state_checksum(physics, state.kinematics, state.step, state.tension):
        raise CorruptStateError("the state's checksum does not match its contents (it was "
                                "changed after env.get_state())")
