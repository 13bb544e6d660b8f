"""Check before training that every folder a run writes into can be written.

Without it a resume whose ``checkpoints/`` cannot be written trains until its first
checkpoint, fails there and leaves an empty training session on record.
"""

from __future__ import annotations

import os
from collections.abc import Iterable
from pathlib import Path

from run_tools.errors import UsageError


def nearest_existing(path: Path) -> Path:
    """``path`` itself, or the closest ancestor that exists (where it would be created)."""
    path = Path(path).absolute()
    while not path.exists() and path != path.parent:
        path = path.parent
    return path


def check_writable(run_dir: Path, subfolders: Iterable[str] = ()) -> None:
    """Raise a UsageError naming the first of ``run_dir`` and its ``subfolders`` that is not
    a writable folder (for one that does not exist yet: its nearest existing ancestor)."""
    for folder in (Path(run_dir), *(Path(run_dir) / name for name in subfolders)):
        target = nearest_existing(folder)
        if not target.is_dir():
            raise UsageError(f"{folder} cannot be a folder: {target} is a file")
        if not os.access(target, os.W_OK | os.X_OK):
            where = "" if target == folder.absolute() else f" (it would be created in {target})"
            raise UsageError(f"{folder} is not writable{where}; training would fail at its "
                             "first save")
