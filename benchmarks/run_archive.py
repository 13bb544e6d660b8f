"""Keep the small files of ``python -m train`` run folders in git.

A run folder's models and checkpoints are large and stay outside the repository (they are
lost with the machine); what the study reports read (state, progress logs, cached held-out
results) and what says how the run was made (config, command, versions) is small, so it is
copied into ``benchmarks/results/<study>/`` and committed. The reports then rebuild every
table from git alone.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

#: What an archive keeps of a run folder: everything the reports read (state, progress logs,
#: the cached held-out results) and what says how the run was made; no model, statistics or
#: checkpoint (those stay in the run root).
ARCHIVED = ("state.json", "seed.txt", "config.yaml", "command.txt", "versions.json",
            "logs/session_*/progress.csv", "heldout_*/results.json")


def copy_run_files(src: Path, dest: Path, patterns: Sequence[str] = ARCHIVED) -> list[Path]:
    """Copy the files of ``src`` matching ``patterns`` (globs relative to the run folder) to
    the same relative paths under ``dest``, replacing older copies (a run that trained on has
    grown its files); returns the files written. Files of ``dest`` the run does not have
    (e.g. held-out results written straight into the archive) are left alone."""
    written = []
    for pattern in patterns:
        for f in sorted(Path(src).glob(pattern)):
            if not f.is_file():
                continue
            out = Path(dest) / f.relative_to(src)
            out.parent.mkdir(parents=True, exist_ok=True)
            out.write_bytes(f.read_bytes())
            written.append(out)
    return written
