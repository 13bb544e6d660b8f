"""One writer per run folder: an ``fcntl.flock`` on ``RUN_DIR/.lock``.

Two trainings (or a training and a resume) writing into one folder would interleave their
checkpoints, logs and ``state.json``; the second one to start fails at once instead, naming
the holder. The lock file holds the owner's pid and host (JSON). The operating system
releases a flock when its process dies, so a lock file whose lock is free is stale (its
process was killed): it is taken over, with a warning naming the previous owner. A clean
exit removes the file.
"""

from __future__ import annotations

import datetime
import fcntl
import json
import os
import socket
import sys
from pathlib import Path
from types import TracebackType
from typing import Any

from run_tools.errors import UsageError

LOCK_FILE = ".lock"


class RunFolderLocked(UsageError):
    """Another process holds the run folder's lock."""


def describe_owner(owner: dict[str, Any] | None) -> str:
    """``pid 123 on host h (since ...)`` for a lock file's content."""
    if not owner:
        return "an unknown process (the lock file is empty)"
    text = f"pid {owner.get('pid', '?')} on host {owner.get('host', '?')}"
    if owner.get("started_utc"):
        text += f" (since {owner['started_utc']})"
    return text


def read_owner(path: Path) -> dict[str, Any] | None:
    """The owner recorded in a lock file; None when it is empty or unreadable."""
    try:
        owner = json.loads(Path(path).read_text() or "null")
    except (OSError, ValueError):
        return None
    return owner if isinstance(owner, dict) else None


def holds_run_files(folder: Path) -> bool:
    """Whether a folder holds anything but its lock file: a folder with only a lock file (a
    stale one is taken over) is still empty for a new run."""
    return any(path.name != LOCK_FILE for path in Path(folder).iterdir())


def _try_flock(fd: int) -> bool:
    try:
        fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
    except BlockingIOError:
        return False
    return True


def lock_holder(run_dir: Path) -> str | None:
    """Who holds ``run_dir``'s lock right now (None: nobody), without taking it."""
    path = Path(run_dir) / LOCK_FILE
    try:
        fd = os.open(path, os.O_RDONLY)
    except FileNotFoundError:
        return None
    try:
        if _try_flock(fd):
            return None
        return describe_owner(read_owner(path))
    finally:
        os.close(fd)  # closing releases a lock taken just to probe


def ensure_unlocked(run_dir: Path, arg: str) -> None:
    """Raise :class:`RunFolderLocked` naming the holder when another process holds it."""
    holder = lock_holder(run_dir)
    if holder is not None:
        raise RunFolderLocked(f"{arg} {run_dir} is in use by another training: {holder}; "
                              "a run folder has one writer (wait for it to end, or stop it)")


class RunFolderLock:
    """Hold ``run_dir/.lock`` for the ``with`` block (the folder must exist).

    Entering fails with :class:`RunFolderLocked` when another process holds it and warns on
    stderr when it takes over a stale one; leaving removes the file and releases the lock.
    """

    def __init__(self, run_dir: Path, arg: str = "--run-dir") -> None:
        self.run_dir = Path(run_dir)
        self.path = self.run_dir / LOCK_FILE
        self.arg = arg
        self.fd: int | None = None

    def acquire(self) -> RunFolderLock:
        while True:
            fd = os.open(self.path, os.O_RDWR | os.O_CREAT, 0o644)
            if not _try_flock(fd):
                os.close(fd)
                ensure_unlocked(self.run_dir, self.arg)
                continue  # released between the two looks: try again
            try:
                same_file = os.fstat(fd).st_ino == os.stat(self.path).st_ino
            except FileNotFoundError:
                same_file = False
            if same_file:
                break
            os.close(fd)  # its owner removed the file after we opened it: open the new one
        previous = os.read(fd, 1 << 16)
        if previous.strip():
            try:
                owner = json.loads(previous)
            except ValueError:
                owner = None
            print(f"warning: {self.run_dir}: taking over the stale lock of "
                  f"{describe_owner(owner if isinstance(owner, dict) else None)}, which no "
                  "longer runs", file=sys.stderr)
        record = {"pid": os.getpid(), "host": socket.gethostname(),
                  "started_utc": datetime.datetime.now(datetime.UTC).isoformat(
                      timespec="seconds")}
        os.ftruncate(fd, 0)
        os.pwrite(fd, (json.dumps(record) + "\n").encode(), 0)
        os.fsync(fd)
        self.fd = fd
        return self

    def release(self) -> None:
        if self.fd is None:
            return
        try:
            self.path.unlink(missing_ok=True)  # still ours: nobody else can hold it
        finally:
            os.close(self.fd)
            self.fd = None

    def __enter__(self) -> RunFolderLock:
        return self.acquire()

    def __exit__(self, exc_type: type[BaseException] | None, exc: BaseException | None,
                 tb: TracebackType | None) -> None:
        self.release()
