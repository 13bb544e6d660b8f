"""``python -m train``: pick the backend (``--backend sb3|rllib``, first argument, default
sb3), parse its arguments and run one training session (:func:`train.backend.run_training`)."""

from __future__ import annotations

from run_tools.errors import UsageError, run_cli
from train.backend import Backend, run_training

BACKENDS = ("sb3", "rllib")


def make_backend(name: str) -> Backend:
    """The backend called ``name`` (RLlib's module imports Ray only when it trains)."""
    if name == "rllib":
        from train.rllib.backend import RllibBackend

        return RllibBackend()
    from train.sb3.backend import Sb3Backend

    return Sb3Backend()


def split_backend(argv: list[str]) -> tuple[str, list[str]]:
    """``--backend NAME`` (or ``--backend=NAME``) leading the arguments, and the rest."""
    if argv and argv[0].startswith("--backend"):
        name, _, value = argv[0].partition("=")
        if name == "--backend":
            rest = argv[1:]
            if not value:
                if not rest:
                    raise UsageError(f"--backend needs a value ({', '.join(BACKENDS)})")
                value, rest = rest[0], rest[1:]
            if value not in BACKENDS:
                raise UsageError(f"--backend must be one of {', '.join(BACKENDS)}, "
                                 f"got {value!r}")
            return value, rest
    if any(a == "--backend" or a.startswith("--backend=") for a in argv):
        raise UsageError("--backend must be the first argument of python -m train")
    return "sb3", argv


def main(argv: list[str]) -> int:
    name, argv = split_backend(argv)
    backend = make_backend(name)
    cfg, given = backend.parse(argv)
    run_training(backend, cfg, argv, given)
    return 0


def cli(argv: list[str] | None = None) -> int:
    return run_cli(main, argv)
