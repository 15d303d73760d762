"""Memory of the zonotope core: O(n^2 m) per state, not O(n^3) or O(n^4) (issue 10).

Peak memory is measured with tracemalloc (which sees numpy's buffers) -- a
bound, not a timing.  The work arrays of the facet construction are bounded
by ``_zonohedron.BLOCK`` values whatever n is; the tests lower it to 4096 so
that what is left is the part that grows with n.  (The speed and the memory
of 25 to 200 joints are measured by ``benchmarks/memory_many_joints.py``.)
"""

from __future__ import annotations

import tracemalloc

import numpy as np
import pytest

from dynmanip.capability import margin_batch, signed_margin
from dynmanip.zonotope import _zonohedron, zonotope, zonotope_batch

BYTES_PER_N2M = 400
"""The bound: bytes of peak memory per n^2 m of one state, with vertices and facet
polygons (measured: about 250; the code before issue 10 took 1000 at n = 60 and 3400
at n = 120, growing with n)."""


@pytest.fixture
def small_blocks(monkeypatch):
    monkeypatch.setattr(_zonohedron, "BLOCK", 1 << 12)


def _peak(run) -> int:
    """Peak bytes traced while ``run()`` runs."""
    tracemalloc.start()
    try:
        run()
        return tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()


def _one_state(n: int, seed: int = 0):
    G = np.random.default_rng(seed).normal(size=(3, n))

    def run():
        z = zonotope(G, [100.0, 0.0, 0.0])  # zero acceleration outside: the distance too
        assert len(z.vertices) == n * (n - 1) + 2 and len(z.faces) == n * (n - 1)
        assert signed_margin(z) < 0

    return run


def test_one_state_of_60_generators_in_3d(small_blocks):
    _one_state(8)()  # imports and caches outside the measurement
    n, m = 60, 3
    assert _peak(_one_state(n)) < BYTES_PER_N2M * n * n * m


def test_memory_grows_as_n_squared(small_blocks):
    """Doubling n multiplies the peak by about 4 (n^3 would be 8, n^4 16)."""
    _one_state(8)()
    ratio = _peak(_one_state(120)) / _peak(_one_state(60))
    assert ratio < 6


def test_a_stack_needs_its_facets_and_little_more(small_blocks):
    """20 states of 40 generators, facets and margins: about the packed facets' size."""
    N, n, m = 20, 40, 3
    rng = np.random.default_rng(1)
    G = rng.normal(size=(N, m, n))
    C = 30.0 * rng.normal(size=(N, m))
    margin_batch(zonotope_batch(G[:1, :, :8], C[:1]))
    peak = _peak(lambda: margin_batch(zonotope_batch(G, C)))
    facets = N * n * (n - 1) * (m + 1) * 8  # normals and offsets, bytes
    assert peak < 3 * facets  # measured: 1.7 x (the code before issue 10: 17 x)


def test_analyze_batch_chunks_by_facet_count(monkeypatch):
    """The states per chunk shrink so that a chunk's facets stay within FACET_BUDGET."""
    import dynmanip as dm
    from dynmanip.analysis import _kernel

    assert _kernel.states_per_call(3, 200) == 105  # a 200-joint chain: 39 800 facets
    assert _kernel.states_per_call(3, 7) > dm.analysis.DEFAULT_CHUNK_SIZE  # arms: unchanged
    arm = dm.chiacchio3()  # m = 2, n = 3: 6 facets, 18 facet values a state
    monkeypatch.setattr(_kernel, "FACET_BUDGET", 18 * 5)
    Q = np.tile([0.3, -0.4, 0.5], (23, 1))
    sizes = [len(part) for _, part in dm.analysis.iter_analyze_batch(arm, Q, chunk_size=10)]
    assert sizes == [5, 5, 5, 5, 3]
