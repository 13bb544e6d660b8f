"""The backend switch: each compiled twin sits beside its numpy reference and loads by name."""

from __future__ import annotations

import importlib
from pathlib import Path

import pytest

from grasp_env.mechanics import backend

MECHANICS = Path(backend.__file__).parent


@pytest.mark.parametrize("name", backend.COMPILED_TWINS)
def test_every_twin_loads_beside_its_reference(name):
    twin = backend.compiled_twin(name)
    assert twin is importlib.import_module(f"grasp_env.mechanics.{name}_compiled")
    assert backend.require_compiled_twin(name) is twin
    reference = MECHANICS / f"{name}.py"
    assert reference.is_file() or (MECHANICS / name / "__init__.py").is_file()


def test_every_compiled_module_has_its_reference_beside_it():
    twins = sorted(MECHANICS.glob("*_compiled.py"))
    assert {t.stem for t in twins} >= {f"{name}_compiled" for name in backend.COMPILED_TWINS}
    for twin in twins:
        name = twin.stem.removesuffix("_compiled")
        assert (MECHANICS / f"{name}.py").is_file() or (MECHANICS / name).is_dir(), twin.name


def test_unknown_names_and_backends_are_refused_by_name():
    with pytest.raises(ValueError, match="'kernels'"):
        backend.compiled_twin("kernels")
    with pytest.raises(ValueError, match="'fast'"):
        backend.check_backend("fast")
