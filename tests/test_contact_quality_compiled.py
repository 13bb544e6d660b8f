"""``ContactQuality.measure``'s compiled pass (``wrappers.contact_quality_compiled``) gives
its reference, the four stages of ``measure_stages``, bit for bit: on the Shadow hand's grasp
and random actions (the model's own pyramids, 8 and 4 cone edges, ``epsilon_every`` 1 and
3), with no contact, on our
own env, with cache buffers that must grow, and with the certified kernel switched off (then
it is not used). And
``assess_compiled.epsilon_clears_cuts`` says True only where ``closure.certified_epsilon``
answers the kernel's epsilon; the pass's sum of the least grip is numpy's, bit for bit; the
contact list ``ContactQuality`` keeps reads each step's contacts; the contact views it keeps
are read again only when a step has more contacts, and the pass refuses stale ones; and it
calls the pass past numba's type dispatch once the arguments passed it.
"""

from __future__ import annotations

import copy
import math

import gymnasium as gym
import mujoco
import numpy as np
import pytest

import grasp_env  # noqa: F401  (registers the envs)
from benchmarks.bench_grasp_quality import shadow_close_action
from grasp_env.mechanics import closure
from grasp_env.mechanics.assess_compiled import CUT_MARGIN, epsilon_clears_cuts
from grasp_env.mechanics.closure import ORIGIN_TOL, RANK_SAFETY, RANK_TOL, certified_epsilon
from grasp_env.wrappers import GraspQuality, contact_quality
from grasp_env.wrappers.contact_quality import ContactQuality, compiled_measure
from grasp_env.wrappers.contact_quality_compiled import numpy_sum
from tests.test_wrappers import robotics  # noqa: F401  (the Gymnasium-Robotics fixture)


def _reference_of(wrapper: GraspQuality) -> ContactQuality:
    """A ContactQuality on the wrapper's scene that always runs the stages."""
    quality = wrapper.contact_quality
    num_edges = None if quality.own_pyramid else quality.num_edges
    return ContactQuality(wrapper.unwrapped.model, wrapper.object_body, quality.object_mask,
                          quality.hand_geom, num_edges, quality.epsilon_every, compiled=False)


def _bits(reading) -> tuple:
    return tuple(np.float64(v).tobytes() for v in reading)


def _replay(wrapper: GraspQuality, actions, seeds, lift_block_at=None) -> int:
    """Step ``wrapper``'s env on ``actions`` for each seed and compare the compiled
    measure with the stages' on every step (figures and how the mechanics answered);
    returns the steps whose mechanics the compiled pass evaluated itself."""
    quality, reference = wrapper.contact_quality, _reference_of(wrapper)
    model, data = wrapper.unwrapped.model, wrapper.unwrapped.data
    for seed in seeds:
        wrapper.reset(seed=seed)
        reference.start(quality.torque_scale)
        quality.start(quality.torque_scale)
        for t, action in enumerate(actions(seed)):
            if t == lift_block_at:  # the block far above the palm: no contact
                block = model.jnt_qposadr[model.joint("object:joint").id]
                data.qpos[block + 2] += 0.2
                mujoco.mj_forward(model, data)
            wrapper.env.step(action)
            before = (quality.tally.evaluated, quality.tally.recomputed,
                      reference.tally.evaluated, reference.tally.recomputed)
            got, want = quality.measure(data), reference.measure(data)
            assert _bits(got) == _bits(want), (seed, t, got, want)
            assert (quality.tally.evaluated - before[0], quality.tally.recomputed - before[1]) \
                == (reference.tally.evaluated - before[2],
                    reference.tally.recomputed - before[3]), (seed, t)
    return quality.tally.recomputed


@pytest.mark.parametrize(("num_edges", "epsilon_every"),
                         [(None, 1), (None, 3), (8, 1), (4, 1), (8, 3)])
def test_the_compiled_pass_equals_the_stages_on_the_shadow_hand(robotics,  # noqa: F811
                                                                 num_edges, epsilon_every):
    wrapper = GraspQuality(gym.make("HandManipulateBlock-v1"), "object", num_edges=num_edges,
                           epsilon_every=epsilon_every)
    try:
        close = shadow_close_action(wrapper.unwrapped.model)
        rng = np.random.default_rng(num_edges or 0)
        _replay(wrapper, lambda seed: [close] * 30, (0, 1), lift_block_at=20)
        tally = wrapper.contact_quality.tally
        recomputed = _replay(wrapper, lambda seed: rng.uniform(
            -1.0, 1.0, (30, close.shape[0])).astype(np.float32), (2,))
        assert recomputed > 40  # it evaluated the grasps, not only answered from the cache
        assert (tally.evaluated < tally.measured) == (epsilon_every > 1)  # and reused them
    finally:
        wrapper.close()


def test_the_compiled_pass_equals_the_stages_on_our_env_and_grows_its_cache(monkeypatch):
    monkeypatch.setattr(contact_quality, "CACHE_ROWS", 1)  # every grasp outgrows it
    wrapper = GraspQuality(gym.make("grasp_env/GraspCylinder-v0"), "object")
    try:
        space = wrapper.action_space
        space.seed(0)
        _replay(wrapper, lambda seed: [space.sample() for _ in range(40)], (0, 1))
        assert wrapper.contact_quality.cache_rows > 1
    finally:
        wrapper.close()


def test_without_the_certified_kernel_the_stages_answer(robotics, monkeypatch):  # noqa: F811
    """With ``closure.hull_kernel`` None (qhull only) ``measure`` runs the stages: the
    figures are qhull's, which differ from the kernel's in the last bits on some grasp."""
    wrapper = GraspQuality(gym.make("HandManipulateBlock-v1"), "object")
    try:
        close = shadow_close_action(wrapper.unwrapped.model)
        wrapper.reset(seed=0)
        data = wrapper.unwrapped.data
        kernel, qhull = [], []
        for _ in range(12):
            wrapper.env.step(close)
            wrapper.contact_quality.start(wrapper.contact_quality.torque_scale)
            kernel.append(wrapper.contact_quality.measure(data).epsilon)
            monkeypatch.setattr(closure, "hull_kernel", None)
            wrapper.contact_quality.start(wrapper.contact_quality.torque_scale)
            qhull.append(wrapper.contact_quality.measure(data).epsilon)
            monkeypatch.undo()
        reference = _reference_of(wrapper)
        monkeypatch.setattr(closure, "hull_kernel", None)
        reference.start(wrapper.contact_quality.torque_scale)
        assert qhull[-1] == reference.measure(data).epsilon
        assert np.allclose(kernel, qhull, rtol=0.0, atol=1e-12) and kernel != qhull
    finally:
        wrapper.close()


def _wrenches(seed: int) -> np.ndarray:
    return np.random.default_rng(seed).normal(size=(40, 6))


@pytest.mark.parametrize("seed", range(5))
def test_epsilon_clears_the_cuts_only_where_the_reference_answers_it(seed):
    w = _wrenches(seed)
    sq = np.einsum("ij,ij->i", w, w)
    origin_cut = ORIGIN_TOL * math.sqrt(sq.max())
    rank_cut = RANK_SAFETY * RANK_TOL * math.sqrt(sq.sum())
    cut = max(origin_cut, rank_cut)
    for eps in (0.5, 1e-3, cut * (1.0 + 10 * CUT_MARGIN)):
        assert epsilon_clears_cuts(eps, w)
        assert certified_epsilon(eps, w) == eps
    for eps in (cut, cut * (1.0 + CUT_MARGIN / 10), cut / 2, 0.0, -1.0, math.nan):
        assert not epsilon_clears_cuts(eps, w)


def test_epsilon_clears_no_cut_of_wrenches_that_overflow():
    w = _wrenches(0)
    w[3, 2] = 1e200  # its square overflows to inf
    assert not epsilon_clears_cuts(0.5, w)
    w[3, 2] = math.nan
    assert not epsilon_clears_cuts(0.5, w)


def test_the_pass_sums_the_least_grip_as_numpy_does():
    """``numpy_sum`` (the least grip's total inside the pass) is ``float(a.sum())`` bit for
    bit: every length from 0 to 300 (numpy's pairwise blocks of 8 and 128 and its halving
    above), magnitudes over 12 decades, zeros and signed zeros."""
    rng = np.random.default_rng(7)
    for n in range(301):
        for _ in range(3):
            a = rng.normal(size=n) * 10.0 ** rng.uniform(-6.0, 6.0, size=n)
            assert numpy_sum(a) == float(a.sum()), n
    for a in (np.zeros(0), np.zeros(9), np.full(3, -0.0), np.full(20, -0.0), np.ones(129)):
        assert np.float64(numpy_sum(a)).tobytes() == np.float64(a.sum()).tobytes()


def test_a_kept_contact_list_reads_each_step_s_contacts(robotics):  # noqa: F811
    """``ContactQuality`` keeps ``data.contact`` per MjData: MuJoCo's contact list reads the
    current contacts on every field access, so on every step of a grasp and of random
    actions its fields equal a fresh list's (shape, bits and memory)."""
    env = gym.make("HandManipulateBlock-v1")
    try:
        data = env.unwrapped.data
        kept = data.contact
        close = shadow_close_action(env.unwrapped.model)
        rng = np.random.default_rng(3)
        counts = set()
        for seed in (0, 1):
            env.reset(seed=seed)
            for t in range(30):
                env.step(close if seed == 0 else
                         rng.uniform(-1.0, 1.0, close.shape).astype(np.float32))
                fresh = data.contact
                counts.add(data.ncon)
                for field in ("geom", "exclude", "efc_address", "dim", "frame", "friction",
                              "pos"):
                    a, b = getattr(kept, field), getattr(fresh, field)
                    assert a.shape == b.shape and a.tobytes() == b.tobytes(), (seed, t, field)
                    assert a.size == 0 or np.shares_memory(a, b), (seed, t, field)
        assert len(counts) > 3  # the contact count changed between steps
    finally:
        env.close()


def test_the_pass_keeps_its_contact_views_until_a_step_has_more_contacts(robotics,  # noqa: F811
                                                                        monkeypatch):
    """``ContactQuality`` reads ``data.contact``'s fields for the compiled pass only when a
    step has more contacts than the kept views hold (or another MjData): over a grasp and
    random actions far fewer reads than steps, each at a new most contacts, and the figures
    are the stages' on every step (``_replay``). The pass refuses views that are too short
    or point at another MjData's contacts (``VIEWS_STALE``) and reads nothing then."""
    wrapper = GraspQuality(gym.make("HandManipulateBlock-v1"), "object")
    try:
        quality = wrapper.contact_quality
        read = quality._read_contact_views
        reads = []

        def counted():
            reads.append(wrapper.unwrapped.data.ncon)
            read()

        monkeypatch.setattr(quality, "_read_contact_views", counted)
        close = shadow_close_action(wrapper.unwrapped.model)
        rng = np.random.default_rng(5)
        _replay(wrapper, lambda seed: [close] * 30 if seed == 0 else rng.uniform(
            -1.0, 1.0, (30, close.shape[0])).astype(np.float32), (0, 1))
        assert 1 <= len(reads) < 20  # of 60 steps and 2 resets
        assert reads[1:] == sorted(set(reads[1:]))  # each read at a new most contacts
        data = wrapper.unwrapped.data
        assert data.ncon > 1
        twin = compiled_measure()
        args = list(quality._args)
        other = copy.copy(data)  # the same contacts in another MjData's memory
        short = [field[:data.ncon - 1] for field in args[:7]]
        for dim_now, views in ((other.contact.dim, args[:7]), (data.contact.dim, short)):
            got = twin.measure_pass(dim_now, data.efc_force, *views, *args[7:])
            assert got[0] == twin.VIEWS_STALE
        assert quality._cache[1][1] == quality.measure(data).contact_count  # untouched above
    finally:
        wrapper.close()


def test_the_pass_is_called_past_numbas_type_dispatch_once_checked(robotics):  # noqa: F811
    """After one call through numba's dispatcher (which checks every argument's type) the
    wrapper calls the compiled pass's entry directly (this numba exposes it), with the
    same figures as through the dispatcher; new inputs (another episode) go through the
    dispatcher again."""
    wrapper = GraspQuality(gym.make("HandManipulateBlock-v1"), "object")
    try:
        twin = compiled_measure()
        quality = wrapper.contact_quality
        entry = contact_quality._entry_point(twin.measure_pass)
        assert entry is not twin.measure_pass and quality._entry is entry
        wrapper.reset(seed=0)
        close = shadow_close_action(wrapper.unwrapped.model)
        data = wrapper.unwrapped.data
        for _ in range(8):
            wrapper.env.step(close)
            assert quality._run is entry
            args = (data.contact.dim, data.efc_force, *quality._args)
            state = [a.copy() for a in quality._cache]
            direct = entry(*args)
            for kept, saved in zip(quality._cache, state, strict=True):
                kept[...] = saved
            assert direct == twin.measure_pass(*args)
            quality.measure(data)
        quality.start(quality.torque_scale)
        assert quality._inputs_data is None  # the next step's inputs are checked again
    finally:
        wrapper.close()
