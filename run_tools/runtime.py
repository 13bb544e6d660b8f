"""Process setup of the CLIs: torch device and threads, interrupts, MuJoCo's warnings."""

from __future__ import annotations

import contextlib
import logging
import multiprocessing
import signal
from collections.abc import Iterator
from pathlib import Path
from types import FrameType, TracebackType

from run_tools.errors import UsageError

INTERRUPT_SIGNALS = (signal.SIGINT, signal.SIGTERM)


def set_torch_threads(n: int) -> None:
    """Limit torch's intra-op threads (``--torch-threads``).

    One thread is the default of both CLIs: the policies are small MLPs that gain nothing from
    intra-op parallelism, while spare threads spin against the env workers for the same cores.
    Measured on the 2-core machine under load: 1024 PPO steps on Pendulum took 1.7 s with one
    thread and 16.4 s with two.
    """
    if isinstance(n, bool) or not isinstance(n, int) or n < 1:
        raise UsageError(f"--torch-threads must be a positive integer, got {n!r}")
    import torch

    torch.set_num_threads(n)


def check_device(device: str, arg: str = "--device") -> str:
    """Validate a torch device string (``cpu``, ``cuda``, ``cuda:1``, ``mps``, ``auto``)."""
    if device == "auto":
        return device
    import torch

    try:
        dev = torch.device(device)
    except (RuntimeError, TypeError, ValueError):
        raise UsageError(f"{arg}: {device!r} is not a torch device (e.g. cpu, cuda, cuda:0, "
                         "auto)") from None
    if dev.type == "cuda":
        if not torch.cuda.is_available():
            raise UsageError(f"{arg} {device}: CUDA is not available on this machine")
        if dev.index is not None and dev.index >= torch.cuda.device_count():
            raise UsageError(f"{arg} {device}: only {torch.cuda.device_count()} CUDA device(s)")
    elif dev.type == "mps" and not torch.backends.mps.is_available():
        raise UsageError(f"{arg} {device}: MPS is not available on this machine")
    elif dev.type not in ("cpu", "cuda", "mps"):
        raise UsageError(f"{arg} {device}: unsupported device type {dev.type!r}")
    return device


def ignore_interrupts_in_worker() -> None:
    """In a multiprocessing worker, ignore SIGINT/SIGTERM: the main process handles them.

    Ctrl-C reaches every process of the terminal's process group; without this each env
    worker dies with a KeyboardInterrupt traceback while the main process is still saving.
    A worker still ends when the main process closes it or dies (its pipe closes).
    """
    if multiprocessing.parent_process() is None:
        return
    for sig in INTERRUPT_SIGNALS:
        signal.signal(sig, signal.SIG_IGN)


class InterruptFlag:
    """While active, the first SIGINT/SIGTERM only sets :attr:`signum` (so training can stop
    at the next step and save); a second one raises KeyboardInterrupt at once."""

    def __init__(self) -> None:
        self.signum: int | None = None
        self._previous: dict[int, object] = {}

    def _handle(self, signum: int, frame: FrameType | None) -> None:
        if self.signum is not None:
            raise KeyboardInterrupt
        self.signum = signum

    @property
    def name(self) -> str:
        return signal.Signals(self.signum).name if self.signum is not None else ""

    def __enter__(self) -> InterruptFlag:
        for sig in INTERRUPT_SIGNALS:
            self._previous[sig] = signal.signal(sig, self._handle)
        return self

    def __exit__(self, exc_type: type[BaseException] | None, exc: BaseException | None,
                 tb: TracebackType | None) -> None:
        for sig, handler in self._previous.items():
            signal.signal(sig, handler)  # type: ignore[arg-type]
        self._previous.clear()


def route_mujoco_warnings(log_file: Path | str | None = None) -> None:
    """MuJoCo's warnings reach the ``grasp_env.MUJOCO_LOGGER`` logger, never ``MUJOCO_LOG.TXT``
    in the working directory: ``grasp_env`` installs that warning callback when MuJoCo loads
    (importing both here makes sure it has). With ``log_file``, also append them there (one line
    each, safe from several processes) instead of printing them on the terminal."""
    import mujoco  # noqa: F401  (loading it installs grasp_env's warning callback)

    import grasp_env

    if log_file is None:
        return
    logger = logging.getLogger(grasp_env.MUJOCO_LOGGER)
    path = str(Path(log_file).resolve())
    if any(getattr(h, "baseFilename", None) == path for h in logger.handlers):
        return
    Path(path).parent.mkdir(parents=True, exist_ok=True)
    handler = logging.FileHandler(path, delay=True)
    handler.setFormatter(logging.Formatter("%(asctime)s pid %(process)d: %(message)s"))
    logger.addHandler(handler)
    logger.propagate = False  # in the file, not once per step on the terminal


@contextlib.contextmanager
def mujoco_warnings_to(log_file: Path | str) -> Iterator[None]:
    """:func:`route_mujoco_warnings` to ``log_file`` for the block only: at exit the handler is
    closed and removed and the logger propagates as before, so a long-lived process (a test
    session, a notebook running several evaluations) keeps no handler on a file it no longer
    writes."""
    import grasp_env

    logger = logging.getLogger(grasp_env.MUJOCO_LOGGER)
    handlers, propagate = list(logger.handlers), logger.propagate
    route_mujoco_warnings(log_file)
    try:
        yield
    finally:
        for handler in [h for h in logger.handlers if h not in handlers]:
            logger.removeHandler(handler)
            handler.close()
        logger.propagate = propagate
