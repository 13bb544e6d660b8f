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
