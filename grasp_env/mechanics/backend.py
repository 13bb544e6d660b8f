"""The switch between the numpy references and their compiled twins: ``backend=``.

Every mechanics computation that has a compiled (numba) twin takes ``backend``:

* ``"reference"``: numpy/scipy, readable, validated; the definition the tests hold the
  compiled side to (``contacts.primitive_wrenches``, HiGHS in ``grip.min_grip_forces``,
  qhull in ``closure``, ``mj_jac`` + NNLS/BVLS in ``statics``).
* ``"compiled"``: the twins in ``grasp_env.mechanics.kernels``, for per-step use. Wrenches
  and Grasp validation are bitwise equal to the reference; the simplex LP has the reference's
  objective (tested to 1e-6 relative) but where the optimum is not unique it may return
  another optimal vertex, i.e. other contact forces; the hinge-chain statics agree to ~1e-12
  (torques) and 1e-7 (tensions, NNLS/BVLS).

The hull route of ``ferrari_canny``/``is_force_closure``/``epsilon_from_wrenches`` is their
``method`` ("qhull"/"lp" reference, "auto" the certified kernel of ``fast_hull``, which agrees
with qhull to ~1e-14 and defers to it when it cannot certify); ``assess`` sets it from
``backend`` ("auto" for compiled, "qhull" for reference), so one argument switches a whole
assessment; ``assess.assess_contacts`` runs the compiled assessment as one kernel call
(``kernels.assess_pass``), bitwise the same.

Defaults: ``"compiled"`` wherever the answer is the reference's (wrenches, epsilon, force
closure, ``assess``, ``TendonStatics``); ``"reference"`` for ``min_grip_forces``, whose HiGHS
answer is polished to an exact balance and carries HiGHS's status and message.
"""

from __future__ import annotations

from types import ModuleType

BACKENDS = ("compiled", "reference")
_KERNELS: list = []  # [module or None], filled on first use (importing it imports numba)


def check_backend(backend: object) -> str:
    """One of :data:`BACKENDS`, or ValueError naming ``backend``."""
    if backend not in BACKENDS:
        raise ValueError(f"backend must be one of {BACKENDS}, got {backend!r}")
    return str(backend)


def compiled_kernels() -> ModuleType | None:
    """``grasp_env.mechanics.kernels``, or None where numba cannot be imported.

    Callers whose compiled answer equals the reference (wrenches, Grasp validation) then take
    the numpy route; the LP and the statics need the module and raise instead.
    """
    if not _KERNELS:
        try:
            from grasp_env.mechanics import kernels
        except ImportError:
            kernels = None
        _KERNELS.append(kernels)
    return _KERNELS[0]


def require_kernels() -> ModuleType:
    """``compiled_kernels()``, or ImportError saying why the compiled backend is missing."""
    kernels = compiled_kernels()
    if kernels is None:
        raise ImportError('backend="compiled" needs numba; install it or pass '
                          'backend="reference"')
    return kernels


__all__ = ["BACKENDS", "check_backend", "compiled_kernels", "require_kernels"]
