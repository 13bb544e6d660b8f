"""grasp_env.post_import_hooks: installers run when their module is imported, in either order.

In-process on throwaway modules, plus one subprocess for the real numba order (~1 s).
"""

from __future__ import annotations

import logging
import os
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest

from grasp_env.post_import_hooks import AfterImportFinder, run_after_import

REPO = Path(__file__).resolve().parents[1]


@pytest.fixture
def modules(tmp_path, monkeypatch):
    """A directory on sys.path for throwaway modules; forgets them afterwards."""
    monkeypatch.syspath_prepend(str(tmp_path))
    before = set(sys.modules)
    yield tmp_path
    for name in set(sys.modules) - before:
        del sys.modules[name]
    sys.meta_path[:] = [f for f in sys.meta_path if not isinstance(f, AfterImportFinder)
                        or not f.key[0].startswith("ai_")]


def test_installer_runs_after_the_module_executes(modules):
    (modules / "ai_target.py").write_text("READY = True\n")
    (modules / "ai_installer.py").write_text(textwrap.dedent("""
        import ai_target
        SAW_READY = ai_target.READY
    """))
    run_after_import("ai_target", "ai_installer")
    assert "ai_installer" not in sys.modules  # nothing happens before the import
    import ai_target  # noqa: F401

    assert sys.modules["ai_installer"].SAW_READY is True
    assert not any(isinstance(f, AfterImportFinder) and f.key[0] == "ai_target"
                   for f in sys.meta_path)  # one shot
    assert "exec_module" not in vars(sys.modules["ai_target"].__spec__.loader)  # restored


def test_installer_runs_at_once_when_the_module_is_already_imported(modules):
    (modules / "ai_early.py").write_text("")
    (modules / "ai_early_installer.py").write_text("import ai_early\n")
    import ai_early  # noqa: F401

    run_after_import("ai_early", "ai_early_installer")
    assert "ai_early_installer" in sys.modules


def test_a_failing_installer_logs_one_line_and_the_import_still_works(modules, caplog):
    (modules / "ai_fine.py").write_text("VALUE = 3\n")
    (modules / "ai_broken.py").write_text("raise ImportError('renamed in this release')\n")
    run_after_import("ai_fine", "ai_broken")
    with caplog.at_level(logging.WARNING, logger="grasp_env"):
        import ai_fine
    assert ai_fine.VALUE == 3
    (record,) = [r for r in caplog.records if r.name == "grasp_env"]
    assert "could not configure ai_fine" in record.getMessage()
    assert "renamed in this release" in record.getMessage()


def test_numba_imported_before_grasp_env_is_configured_too(tmp_path):
    code = textwrap.dedent("""
        import sys
        import numba
        import grasp_env
        configured = "grasp_env.numba_cache" in sys.modules  # by the hook, not by us
        from grasp_env import numba_cache
        print(configured, numba_cache.installed())
    """)
    r = subprocess.run([sys.executable, "-c", code], cwd=tmp_path, capture_output=True,
                       text=True, timeout=120, env=dict(os.environ, PYTHONPATH=str(REPO)))
    assert r.returncode == 0, r.stderr
    assert r.stdout.split() == ["True", "True"]
