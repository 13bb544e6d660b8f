"""hull_epsilon on recorded grasps: the Shadow-hand close-and-hold and the LiftCylinder-v0
scripted lift (``benchmarks/results/grasp_sets_2026-12-24.npz``, recorded by
``python -m benchmarks.bench_epsilon --record``), against the qhull reference."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from benchmarks.bench_epsilon import load_grasps, profile_recorded, save_grasps
from grasp_env.mechanics import Grasp, epsilon_from_wrenches, primitive_wrenches
from grasp_env.mechanics.hull_epsilon import epsilon_fast

RECORDED = Path(__file__).resolve().parents[1] / "benchmarks/results/grasp_sets_2026-12-24.npz"
EXACT = 1e-12  # as tests/test_hull_epsilon.py: absolute, on wrenches of norm ~1
#: Every how many-th recorded grasp of each source the qhull comparison takes (qhull needs
#: about 50 ms on a 145-wrench Shadow-hand set).
STRIDE = {"shadow close and hold": 10, "LiftCylinder-v0 scripted lift": 40}


@pytest.fixture(scope="module")
def recorded():
    return load_grasps(RECORDED)


def test_both_sources_are_recorded(recorded):
    assert set(recorded) == set(STRIDE)
    shadow = recorded["shadow close and hold"]
    assert len(shadow) == 200 and all(g.model == "soft" for g in shadow)
    assert np.median([g.count for g in shadow]) >= 10  # the many-contact grasp of the docs
    assert len(recorded["LiftCylinder-v0 scripted lift"]) > 100


@pytest.mark.parametrize("num_edges", [8, 4])
@pytest.mark.parametrize("source", sorted(STRIDE))
def test_kernel_equals_the_qhull_reference_on_recorded_grasps(recorded, source, num_edges):
    positive = 0
    for grasp in recorded[source][::STRIDE[source]]:
        w = primitive_wrenches(grasp, num_edges=num_edges)
        eps, certified = epsilon_fast(w)
        assert certified, f"{source}, {num_edges} edges: not certified"
        ref = epsilon_from_wrenches(w, method="qhull")
        assert abs(eps - ref) <= EXACT, f"{source}, {num_edges} edges: {eps!r} vs {ref!r}"
        positive += ref > 0.0
    assert positive >= len(recorded[source][::STRIDE[source]]) - 1  # held grasps


def test_save_and_load_keep_every_field(tmp_path, recorded):
    grasps = recorded["shadow close and hold"][:3] + recorded["LiftCylinder-v0 scripted lift"][:2]
    rows = [_rows(g) for g in grasps]
    save_grasps({"a": rows[:3], "b": rows[3:]}, tmp_path / "sets.npz")
    back = load_grasps(tmp_path / "sets.npz")
    assert list(back) == ["a", "b"]
    # Grasp normalises the normals again, so compare with the Grasps of the saved rows
    want = [Grasp(r["positions"], r["normals"], r["mu"], r["center"],
                  model="soft" if r["soft"] else "point", torsion=r["torsion"],
                  torque_scale=r["torque_scale"]) for r in rows]
    assert back["a"] + back["b"] == want  # Grasp equality: every array and field
    assert [g.model for g in want] == [g.model for g in grasps]


def _rows(grasp: Grasp) -> dict[str, object]:
    return {"positions": grasp.positions, "normals": grasp.normals, "mu": grasp.mu,
            "torsion": grasp.torsion, "center": grasp.center,
            "torque_scale": grasp.torque_scale, "soft": grasp.model == "soft"}


def test_profile_counts_every_grasp_and_agrees_with_qhull(recorded):
    few = {"shadow close and hold": recorded["shadow close and hold"][:4]}
    rows = profile_recorded(few, edges=(4,), repeats=1)
    (row,) = rows
    assert row["grasps"] == 4
    assert row["positive"] + row["zero"] + row["fallback"] == 4
    assert row["iterations"][0] >= 1 and row["facets"][0] > 7
    assert row["max diff"] <= EXACT
