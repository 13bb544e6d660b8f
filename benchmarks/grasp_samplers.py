"""Grasp samplers and a plain-qhull oracle for testing and benchmarking ``hull_epsilon``.

Why here (not in the package): only ``benchmarks/bench_epsilon.py`` and the tests use them;
both must draw the same grasps and compare with the same oracle. Wrenches come from the library's
``primitive_wrenches`` (``wrenches``); ``qhull_epsilon`` is deliberately the *plain* route (one
``ConvexHull``, no rank test, no retries), an oracle independent of ``closure``'s reference.
"""

from __future__ import annotations

import numpy as np
from scipy.spatial import ConvexHull, QhullError

from grasp_env.mechanics import primitive_wrenches

__all__ = [
    "wrenches",
    "qhull_epsilon",
    "random_grasp",
    "sphere_grasp",
    "cylinder_grasp",
    "box_grasp",
    "symmetric_cases",
]


def wrenches(positions: np.ndarray, normals: np.ndarray, mu: float, center: np.ndarray,
             num_edges: int = 8) -> np.ndarray:
    """Point-contact primitive wrenches, rho = max |p - c| (``mechanics.primitive_wrenches``)."""
    return primitive_wrenches(positions, normals, mu, center, num_edges=num_edges)


def qhull_epsilon(wrenches: np.ndarray) -> float:
    """Plain reference: smallest facet offset of ``ConvexHull(wrenches)``, 0.0 if not positive.

    Flat sets (qhull QH6154/QH6214) and fewer than 7 points give 0.0.
    """
    if len(wrenches) < 7:
        return 0.0
    try:
        hull = ConvexHull(wrenches)
    except QhullError:
        return 0.0
    d = float(np.min(-hull.equations[:, -1]))
    return d if d > 0.0 else 0.0


def _unit(v: np.ndarray) -> np.ndarray:
    return v / np.linalg.norm(v, axis=-1, keepdims=True)


def sphere_grasp(rng: np.random.Generator, k: int, radius: float = 0.04):
    """k random contacts on a sphere, normals through the centre (into the object)."""
    u = _unit(rng.normal(size=(k, 3)))
    return radius * u, -u


def cylinder_grasp(rng: np.random.Generator, k: int, radius: float = 0.03, half: float = 0.06):
    """k random contacts on a z-axis cylinder (side or caps), inward normals."""
    pos = np.empty((k, 3))
    nrm = np.empty((k, 3))
    for i in range(k):
        if rng.random() < 0.8:
            th = rng.uniform(0, 2 * np.pi)
            e = np.array([np.cos(th), np.sin(th), 0.0])
            pos[i] = radius * e + np.array([0, 0, rng.uniform(-half, half)])
            nrm[i] = -e
        else:
            s = rng.choice([-1.0, 1.0])
            rr = radius * np.sqrt(rng.random())
            th = rng.uniform(0, 2 * np.pi)
            pos[i] = [rr * np.cos(th), rr * np.sin(th), s * half]
            nrm[i] = [0, 0, -s]
    return pos, nrm


def box_grasp(rng: np.random.Generator, k: int, half=(0.03, 0.04, 0.05)):
    """k random contacts on the faces of an axis-aligned box, inward normals."""
    h = np.asarray(half, float)
    pos = np.empty((k, 3))
    nrm = np.zeros((k, 3))
    for i in range(k):
        ax = rng.integers(3)
        s = rng.choice([-1.0, 1.0])
        p = rng.uniform(-h, h)
        p[ax] = s * h[ax]
        pos[i] = p
        nrm[i, ax] = -s
    return pos, nrm


def random_grasp(rng: np.random.Generator, k: int, m: int) -> np.ndarray:
    """Wrenches of a random grasp: k contacts on a sphere, cylinder or box, mu in [0.1, 1]."""
    shape = rng.integers(3)
    if shape == 0:
        pos, nrm = sphere_grasp(rng, k)
    elif shape == 1:
        pos, nrm = cylinder_grasp(rng, k)
    else:
        pos, nrm = box_grasp(rng, k)
    mu = float(rng.uniform(0.1, 1.0))
    return wrenches(pos, nrm, mu, np.zeros(3), m)


def symmetric_cases() -> dict[str, np.ndarray]:
    """Crafted sets with many tied or coplanar facets (and some that are not force closure)."""
    cases: dict[str, np.ndarray] = {}
    for k in (3, 4, 5, 6, 8):
        th = 2 * np.pi * np.arange(k) / k
        u = np.stack([np.cos(th), np.sin(th), np.zeros(k)], 1)
        for m in (4, 8):
            for mu in (0.2, 0.5, 1.0):
                cases[f"equator k={k} m={m} mu={mu}"] = wrenches(
                    0.04 * u, -u, mu, np.zeros(3), m
                )
    # octahedron / cube vertices on a sphere
    octa = np.vstack([np.eye(3), -np.eye(3)])
    for m in (4, 8):
        for mu in (0.3, 0.7):
            cases[f"octahedron m={m} mu={mu}"] = wrenches(
                0.05 * octa, -octa, mu, np.zeros(3), m
            )
    cube = _unit(np.array([[x, y, z] for x in (-1, 1) for y in (-1, 1) for z in (-1, 1)], float))
    for m in (4, 8):
        cases[f"cube-corners m={m}"] = wrenches(0.05 * cube, -cube, 0.4, np.zeros(3), m)
    # axis-aligned cube face centres and off-centre face contacts
    h = 0.03
    for m in (4, 8):
        for mu in (0.25, 0.6):
            cases[f"cube faces m={m} mu={mu}"] = wrenches(h * octa, -octa, mu, np.zeros(3), m)
        off = h * octa + 0.01 * np.array([[0, 1, 0], [0, 0, 1], [1, 0, 0]] * 2, float)
        cases[f"cube faces off-centre m={m}"] = wrenches(off, -octa, 0.5, np.zeros(3), m)
    # cylinder: rings of contacts
    for k in (3, 4, 6):
        th = 2 * np.pi * np.arange(k) / k
        e = np.stack([np.cos(th), np.sin(th), np.zeros(k)], 1)
        pos = np.vstack([0.03 * e + [0, 0, 0.05], 0.03 * e - [0, 0, 0.05]])
        cases[f"cylinder two rings k={k}"] = wrenches(
            pos, np.vstack([-e, -e]), 0.5, np.zeros(3), 8
        )
    # not force closure: four symmetric contacts under the object all pushing up (every
    # wrench has f_z > 0), a two-finger pinch (rank 5), frictionless contacts (mu = 0: 8 copies
    # of each normal, torque-free)
    u = _unit(np.array([[0.5, 0.5, -1], [-0.5, 0.5, -1], [-0.5, -0.5, -1], [0.5, -0.5, -1]]))
    for m in (4, 8):
        cases[f"bottom only m={m}"] = wrenches(0.04 * u, -u, 0.3, np.zeros(3), m)
    th = 2 * np.pi * np.arange(6) / 6
    e6 = np.stack([np.cos(th), np.sin(th), np.zeros(6)], 1)
    cases["equator k=6 mu=0"] = wrenches(0.04 * e6, -e6, 0.0, np.zeros(3), 8)
    e2 = np.array([[1.0, 0, 0], [-1.0, 0, 0]])
    cases["antipodal pair (rank 5)"] = wrenches(0.04 * e2, -e2, 0.5, np.zeros(3), 8)
    cases["equator k=3 tiny mu"] = wrenches(
        0.04 * np.array([[1, 0, 0], [-0.5, 0.866025403784, 0], [-0.5, -0.866025403784, 0]]),
        -np.array([[1, 0, 0], [-0.5, 0.866025403784, 0], [-0.5, -0.866025403784, 0]]),
        1e-3, np.zeros(3), 8,
    )
    return cases
