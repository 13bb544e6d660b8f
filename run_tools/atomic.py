"""Atomic file writes: a reader (or a resumed run) sees the old file or the whole new one."""

from __future__ import annotations

import os
import pickle
import tempfile
import threading
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import IO, Any

_UMASK_LOCK = threading.Lock()


def current_umask() -> int:
    """The process umask: from ``/proc/self/status`` where Linux reports it (no side effect),
    else by setting and restoring it (serialised by a lock)."""
    try:
        with open("/proc/self/status") as fh:
            for line in fh:
                if line.startswith("Umask:"):
                    return int(line.split()[1], 8)
    except OSError:
        pass
    with _UMASK_LOCK:
        mask = os.umask(0o022)
        os.umask(mask)
    return mask


def _write_temporary(path: Path, write: Callable[[IO[bytes]], None]) -> str:
    """``write`` into a flushed, fsynced temporary file beside ``path``; its name. On failure
    the temporary file is removed again."""
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    try:
        os.fchmod(fd, 0o666 & ~current_umask())
        with os.fdopen(fd, "wb") as fh:  # a BufferedWriter, which SB3's save() accepts
            write(fh)
            fh.flush()
            os.fsync(fh.fileno())
    except BaseException:
        try:
            os.unlink(tmp)
        except FileNotFoundError:
            pass
        raise
    return tmp


def _fsync_directory(folder: Path) -> None:
    """Make the renames into ``folder`` durable."""
    try:
        dir_fd = os.open(folder, os.O_RDONLY)
        try:
            os.fsync(dir_fd)
        finally:
            os.close(dir_fd)
    except OSError:  # pragma: no cover - some filesystems refuse directory fsync
        pass


def atomic_write_all(
    writes: Sequence[tuple[Path | str, Callable[[IO[bytes]], None]]],
) -> list[Path]:
    """Write files that belong together (a model and its statistics) so that a failed
    ``write`` leaves every target as it was.

    Each ``(path, write)`` first goes to its own temporary file (as in :func:`atomic_write`);
    only when all are complete are they ``os.replace``-d over their targets, in order. A
    kill can then mix old and new files only between those renames, not during the writes.
    """
    paths = [Path(path) for path, _ in writes]
    temporaries: list[str] = []
    try:
        for path, (_, write) in zip(paths, writes, strict=True):
            temporaries.append(_write_temporary(path, write))
        for path, tmp in zip(paths, temporaries, strict=True):
            os.replace(tmp, path)
    except BaseException:
        for tmp in temporaries:
            try:
                os.unlink(tmp)
            except FileNotFoundError:  # already renamed over its target
                pass
        raise
    for folder in dict.fromkeys(path.parent for path in paths):
        _fsync_directory(folder)
    return paths


def atomic_write(path: Path | str, write: Callable[[IO[bytes]], None]) -> Path:
    """Write a file via ``write(fileobj)`` so readers see the old file or the whole new one.

    The bytes go to a temporary file in the same directory (same filesystem), are flushed and
    fsynced, and only then ``os.replace``-d over the target. If ``write`` raises (or the
    process dies), the target is untouched and the temporary file is removed (or, after a
    kill, left as an ignorable ``.<name>.*.tmp``). The file gets the mode a plain ``open``
    would give it (``0o666`` less the umask), not ``mkstemp``'s private ``0o600``.
    """
    return atomic_write_all([(path, write)])[0]


def atomic_write_text(path: Path | str, text: str) -> Path:
    """Atomic UTF-8 text write (see :func:`atomic_write`)."""
    return atomic_write(path, lambda fh: fh.write(text.encode("utf-8")))


def save_model_atomic(model: Any, path: Path | str) -> Path:
    """``model.save`` through :func:`atomic_write` (a killed run never truncates a model)."""
    return atomic_write(path, lambda fh: model.save(fh))


def save_vecnormalize_atomic(vec_normalize: Any, path: Path | str) -> Path:
    """Pickle VecNormalize statistics atomically (same content as ``VecNormalize.save``)."""
    return atomic_write(path, lambda fh: pickle.dump(vec_normalize, fh))


def save_model_pair_atomic(model: Any, model_path: Path | str, vec_normalize: Any | None,
                           vecnorm_path: Path | str) -> Path | None:
    """A model and its VecNormalize statistics (None: the model alone) through
    :func:`atomic_write_all`, so a best or final pair is never half replaced by a failed
    save; the statistics' path, or None."""
    writes: list[tuple[Path | str, Callable[[IO[bytes]], None]]] = [
        (model_path, lambda fh: model.save(fh))]
    if vec_normalize is None:
        atomic_write_all(writes)
        return None
    writes.append((vecnorm_path, lambda fh: pickle.dump(vec_normalize, fh)))
    return atomic_write_all(writes)[1]
