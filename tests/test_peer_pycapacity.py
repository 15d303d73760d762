"""Cross-check against the closest peer library, pycapacity, on the Panda.

pycapacity's ``robot.acceleration_polytope(J, M, t_max, t_min, t_bias)`` is
``{J M^-1 (tau - t_bias) : t_min <= tau <= t_max}`` (hyper-plane shifting for
the H-representation, qhull for the vertices).  Our Eq. (12) polytope is
``{J M^-1 tau + x_bias}`` with ``x_bias = -J M^-1 (C + G) + J_dot qd``, so:

* at rest (qd = 0) ours equals pycapacity's with ``t_bias = G``;
* moving, ours equals pycapacity's with ``t_bias = C + G`` translated by J_dot qd.
"""

from __future__ import annotations

import warnings

import numpy as np
import pytest

with warnings.catch_warnings():  # pycapacity imports numpy.matlib (deprecated), not ours to fix
    warnings.simplefilter("ignore", PendingDeprecationWarning)
    from pycapacity.robot import acceleration_polytope as peer_polytope

from dynmanip.analysis import analyze
from dynmanip.robot import load_robot


@pytest.fixture(scope="module")
def panda():
    return load_robot("panda")


def _states(panda, k, speed, seed):
    rng = np.random.default_rng(seed)
    Q = rng.uniform(panda.q_min, panda.q_max, (k, panda.n))
    QD = rng.normal(size=(k, panda.n))
    return Q, speed * QD / np.linalg.norm(QD, axis=1)[:, None]


def _unique_rows(A, tol):
    out = []
    for row in A:
        if not any(np.abs(row - r).max() <= tol for r in out):
            out.append(row)
    return np.array(out)


def _match(ours_n, ours_d, peer_H, peer_d, scale):
    """Pair each of our facets with a peer facet of the same normal; compare offsets."""
    norms = np.linalg.norm(peer_H, axis=1)
    Hn, dn = peer_H / norms[:, None], peer_d / norms
    used = set()
    for n, d in zip(ours_n, ours_d):
        j = int(np.argmin(np.abs(Hn - n).max(axis=1)))
        assert np.abs(Hn[j] - n).max() < 1e-7, "a facet normal of ours is missing in pycapacity's"
        assert dn[j] == pytest.approx(d, abs=1e-8 * scale)
        used.add(j)
    # and every distinct peer facet is one of ours
    assert len(_unique_rows(Hn, 1e-7)) == len(used) == ours_n.shape[0]


def _compare(P, peer, shift):
    scale = np.abs(P.vertices).max()
    _match(P.normals, P.offsets, peer.H, peer.d.ravel() + peer.H @ shift, scale)
    peer_vertices = _unique_rows(peer.vertices.T + shift, 1e-7 * scale)
    assert peer_vertices.shape == P.vertices.shape
    # same vertex set: sort both lexicographically after rounding away round-off
    key = 1e-6 * scale

    def canon(V):
        R = np.round(V / key) * key
        return V[np.lexsort(R.T[::-1])]

    np.testing.assert_allclose(canon(peer_vertices), canon(P.vertices), atol=1e-7 * scale)


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_static_polytope_equals_pycapacity_with_gravity_bias(panda, seed):
    Q, _ = _states(panda, 2, 0.0, seed)
    for q in Q:
        a = analyze(panda, q)
        t = a.terms
        peer = peer_polytope(t.J, t.M, panda.tau_max, panda.tau_min, t_bias=t.G)
        _compare(a.polytope, peer, np.zeros(3))


@pytest.mark.parametrize("seed", [3, 4, 5])
def test_moving_polytope_equals_pycapacity_shifted_by_jdot_qdot(panda, seed):
    Q, QD = _states(panda, 2, 2.5, seed)
    for q, qd in zip(Q, QD):
        a = analyze(panda, q, qd)
        t = a.terms
        assert np.linalg.norm(t.jdot_qdot) > 0.05  # the shift matters at this speed
        peer = peer_polytope(t.J, t.M, panda.tau_max, panda.tau_min, t_bias=t.C + t.G)
        _compare(a.polytope, peer, t.jdot_qdot)
        # without the J_dot qd shift the two differ: the test would notice a lost term
        with pytest.raises(AssertionError):
            _compare(a.polytope, peer, np.zeros(3))
