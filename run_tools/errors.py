"""Bad user input as one ``error:`` line: the exception types and the CLI runner."""

from __future__ import annotations

import sys
from collections.abc import Callable, Sequence


class UsageError(ValueError):
    """Bad user input (argument, file, env id): the CLIs print it as one ``error:`` line.

    Any other exception is a bug and keeps its traceback.
    """


class CheckpointError(UsageError):
    """A checkpoint or VecNormalize file is missing, corrupt or does not fit the env."""


class Interrupted(Exception):
    """SIGINT or SIGTERM ended a CLI after it cleaned up; ``signum`` picks the exit code."""

    def __init__(self, signum: int, message: str) -> None:
        super().__init__(message)
        self.signum = int(signum)


def run_cli(main: Callable[[list[str]], int], argv: Sequence[str] | None = None) -> int:
    """Run a CLI main; bad input (:class:`UsageError`, missing/unwritable/clashing paths)
    becomes one ``error: ...`` line on stderr and exit code 2; an interrupt exits with
    128 + signal number and one line; anything else is a bug and keeps its traceback."""
    args = list(sys.argv[1:] if argv is None else argv)
    try:
        return main(args)
    except (UsageError, FileNotFoundError, FileExistsError, NotADirectoryError,
            IsADirectoryError, PermissionError) as exc:
        print(f"error: {_one_line(exc)}", file=sys.stderr)
        return 2
    except Interrupted as exc:
        print(f"interrupted: {_one_line(exc)}", file=sys.stderr)
        return 128 + exc.signum
    except KeyboardInterrupt:
        print("error: interrupted", file=sys.stderr)
        return 130


def _one_line(exc: BaseException) -> str:
    return " ".join(str(exc).split())
