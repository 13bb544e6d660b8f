"""What produced a result: the repository root, package versions and the git commit."""

from __future__ import annotations

import platform
import subprocess
import sys
from pathlib import Path
from typing import Any

#: The checkout holding ``train``, ``eval`` and ``agents`` (repository-relative paths in run
#: configs, such as the default hyperparameter file, are resolved against it).
REPO_ROOT = Path(__file__).resolve().parents[1]


def _git_commit(repo: Path) -> dict[str, Any]:
    try:
        sha = subprocess.run(
            ["git", "rev-parse", "HEAD"], cwd=repo, capture_output=True, text=True, timeout=10
        )
        dirty = subprocess.run(
            ["git", "status", "--porcelain", "--untracked-files=no"],
            cwd=repo,
            capture_output=True,
            text=True,
            timeout=10,
        )
    except (OSError, subprocess.SubprocessError):
        return {"git_commit": None}
    if sha.returncode != 0:
        return {"git_commit": None}
    return {"git_commit": sha.stdout.strip(), "git_dirty": bool(dirty.stdout.strip())}


def collect_versions() -> dict[str, Any]:
    """Versions of everything that changes results, plus the git commit of this checkout."""
    from importlib import metadata

    out: dict[str, Any] = {
        "python": sys.version.split()[0],
        "platform": platform.platform(),
    }
    for name, dist in (
        ("numpy", "numpy"),
        ("scipy", "scipy"),
        ("torch", "torch"),
        ("stable_baselines3", "stable-baselines3"),
        ("gymnasium", "gymnasium"),
        ("mujoco", "mujoco"),
        ("grasp_env", "grasp-env"),
    ):
        try:
            out[name] = metadata.version(dist)
        except metadata.PackageNotFoundError:
            out[name] = None
    out.update(_git_commit(REPO_ROOT))
    return out
