"""The numba internals ``grasp_env.numba_cache`` relies on exist in the installed numba.

Why: no public numba API places a cache or locks a compile, so the adapter uses numba's
private caching classes; a numba release that renames one must fail here, naming the numba
version and the attribute, rather than silently compile every kernel in every process.
"""

from __future__ import annotations

import numba
import pytest

from grasp_env import numba_cache


def test_every_numba_internal_the_cache_adapter_uses_exists():
    from grasp_env.mechanics import grasp_compiled  # a cache=True kernel of the package

    missing = numba_cache.missing_internals(grasp_compiled.checked_grasp)
    assert not missing, f"numba {numba.__version__} lacks {missing}: update grasp_env.numba_cache"
    assert numba_cache.installed()


def test_a_missing_internal_is_named(monkeypatch):
    monkeypatch.setattr(numba_cache, "NUMBA_INTERNALS",
                        (*numba_cache.NUMBA_INTERNALS, "numba.core.caching:CacheImpl._gone"))
    assert numba_cache.missing_internals() == ["numba.core.caching:CacheImpl._gone"]
    with pytest.raises(ImportError, match=rf"numba {numba.__version__} has no .*_gone"):
        numba_cache.require_internals()
    assert numba_cache.missing_internals(object()) == [
        "numba.core.caching:CacheImpl._gone", "Dispatcher._cache._impl.locator",
        "Dispatcher._cache_hits", "Dispatcher._cache_misses"]


def test_a_changed_callee_in_another_file_recompiles_its_cached_caller(tmp_path):
    """numba stamps a cached kernel with its own source file only, yet the callee's code is
    compiled into it: editing the callee's file must invalidate the caller's cache entry
    (``sources_digest``), or the caller keeps running the old callee."""
    import shutil
    import subprocess
    import sys
    from pathlib import Path

    package = Path(numba_cache.PACKAGE_DIR)
    copy = tmp_path / "src" / "grasp_env"
    shutil.copytree(package, copy, ignore=shutil.ignore_patterns("__pycache__"))
    (copy / "probe_caller.py").write_text(
        "import numba\nfrom grasp_env.probe_callee import value\n\n\n"
        "@numba.njit(cache=True)\ndef read():\n    return value()\n")
    callee = copy / "probe_callee.py"
    script = ("import sys; sys.path.insert(0, sys.argv[1]); import numba; import grasp_env; "
              "from grasp_env import numba_cache, probe_caller; "
              "assert numba_cache.PACKAGE_DIR.startswith(sys.argv[1]); print(probe_caller.read())")
    env = {"NUMBA_CACHE_DIR": str(tmp_path / "cache"), "PATH": "/usr/bin:/bin"}

    def run() -> str:
        out = subprocess.run([sys.executable, "-c", script, str(tmp_path / "src")], env=env,
                             capture_output=True, text=True, timeout=300)
        assert out.returncode == 0, out.stderr[-2000:]
        return out.stdout.strip().splitlines()[-1]

    callee.write_text("import numba\n\n\n@numba.njit\ndef value():\n    return 1\n")
    assert run() == "1"
    assert run() == "1"  # from the cache
    callee.write_text("import numba\n\n\n@numba.njit\ndef value():\n    return 2\n")
    assert run() == "2"
