"""The block-jackknife uncertainty of a learned gain (docs/theory/algorithm-1.md#uncertainty)."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from sptoolbox.errors import ModelError, NotFittedError
from sptoolbox.learn import (
    UNCERTAINTY_WARN,
    DecentralizedClusterADP,
    FullStateADP,
    GainUncertainty,
    build_data_matrices,
    jackknife_gain,
    kleinman_offpolicy,
)
from sptoolbox.learn._uncertainty import _without_block

A = np.array([[-1.0, 0.5], [-0.3, -2.0]])
B = np.array([[0.0], [1.0]])
FREQS = np.array([[0.5, 1.3, 2.7, 4.1]])


def _traj(simulate, *, noise: float = 0.0, seed: int = 1):
    rng = np.random.default_rng(seed)
    traj = simulate(A, B, freqs=FREQS, amps=1.0, phases=rng.uniform(0, 2 * np.pi, FREQS.shape), x0=[1.0, -1.0],
                    t_final=20.0, step=0.01, interval=0.1)
    if noise:
        traj = dataclasses.replace(traj, x=traj.x + noise * rng.standard_normal(traj.x.shape))
    return traj


def test_exact_data_pin_the_gain(simulate):
    est = FullStateADP(Q=np.eye(2), R=1.0).fit(_traj(simulate))
    u = est.uncertainty()
    assert isinstance(u, GainUncertainty) and u.trustworthy and not u.failed
    assert u.n_blocks == 8 and len(u.block_K_rel) == 8
    assert u.K_rel < 1e-4  # exact data: every leave-one-block-out refit finds the same gain


def test_noise_raises_the_uncertainty_and_it_tracks_the_error(simulate):
    exact = FullStateADP(Q=np.eye(2), R=1.0).fit(_traj(simulate)).K_
    noisy = FullStateADP(Q=np.eye(2), R=1.0).fit(_traj(simulate, noise=0.05))
    u = noisy.uncertainty()
    err = np.linalg.norm(noisy.K_ - exact) / np.linalg.norm(exact)
    assert u.K_rel > 1e-3
    assert err < 5 * u.K_rel  # the standard error is the error's order (not a bound)


def test_a_transient_in_the_first_block_is_what_the_jackknife_points_at(simulate):
    # Add a decaying disturbance to the start of the record that no LTI model of (x, u) explains.
    traj = _traj(simulate)
    bump = 2.0 * np.exp(-traj.t / 2.0)[:, None] * np.array([[1.0, -1.0]])
    est = FullStateADP(Q=np.eye(2), R=1.0).fit(dataclasses.replace(traj, x=traj.x + bump))
    u = est.uncertainty()
    assert u.K_rel > UNCERTAINTY_WARN and not u.trustworthy
    assert int(np.argmax(u.block_K_rel)) == 0


def test_the_block_gram_matrix_is_the_gram_matrix_of_the_kept_rows(simulate):
    traj = _traj(simulate)
    data = build_data_matrices(traj.t, traj.x, traj.u, interval=0.1)
    lo, hi = 40, 80
    sub = _without_block(data, lo, hi)
    keep = np.r_[0:lo, hi : data.n_intervals]
    direct = data.Z[keep].T @ data.Z[keep]
    assert np.allclose(sub.gram, direct, rtol=1e-10, atol=1e-10 * np.abs(direct).max())
    assert sub.n_intervals == data.n_intervals - (hi - lo)


def test_jackknife_gain_refits_from_the_learned_gain(simulate):
    traj = _traj(simulate)
    data = build_data_matrices(traj.t, traj.x, traj.u, interval=0.1)
    K = kleinman_offpolicy(data, np.eye(2), np.eye(1), np.zeros((1, 2))).K
    u = jackknife_gain(data, np.eye(2), np.eye(1), K, n_blocks=4)
    assert u.n_blocks == 4 and u.K_rel < 1e-4
    d = u.to_dict()
    assert set(d) == {"K_rel", "block_K_rel_max", "n_blocks", "block_K_rel", "failed", "method", "threshold"}
    assert d["threshold"] == UNCERTAINTY_WARN == 0.03


def test_a_failing_refit_is_reported_not_hidden(simulate):
    traj = _traj(simulate)
    data = build_data_matrices(traj.t, traj.x, traj.u, interval=0.1)
    # A gain that destabilizes the plant: its evaluation meets an indefinite P in every refit.
    u = jackknife_gain(data, np.eye(2), np.eye(1), np.array([[0.0, -10.0]]), n_blocks=3)
    assert u.failed and u.K_rel == float("inf") and not u.trustworthy
    assert u.failed[0].startswith("block 0: ")


def test_uncertainty_needs_a_fitted_learner_and_a_block_count(simulate):
    est = FullStateADP(Q=np.eye(2), R=1.0)
    with pytest.raises(NotFittedError):
        est.uncertainty()
    est.fit(_traj(simulate))
    with pytest.raises(ModelError, match=r"^n_blocks must be an integer >= 2; got 1$"):
        est.uncertainty(n_blocks=1)


def test_decentralized_uncertainty_combines_the_clusters(simulate):
    # Two identical, decoupled 1-state agents, one per cluster: the block-diagonal gain's uncertainty.
    a = np.array([[-1.0]])
    Ablk, Bblk = np.kron(np.eye(2), a), np.eye(2)
    freqs = np.array([[0.5, 1.3, 2.7], [0.7, 1.9, 3.1]])
    traj = simulate(Ablk, Bblk, freqs=freqs, amps=1.0, x0=[1.0, -1.0], t_final=20.0, step=0.01, interval=0.1)
    est = DecentralizedClusterADP(clusters=[[0], [1]], Q=1.0, R=1.0).fit(traj)
    u = est.uncertainty(n_blocks=4)
    assert u.n_blocks == 4 and u.trustworthy and u.K_rel < 1e-4
