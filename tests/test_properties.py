"""Property-based tests (hypothesis, "ci" profile of tests/conftest.py) on random SP systems and networks.

- with eps -> 0 and noise-free data the slow learner returns Kbar;
- Kleinman's iterates are monotone on exact data: P_0 >= P_1 >= ... >= P* in the Loewner order (Kleinman 1968);
- certificates agree with the eigenvalues (verdict, eps*, eps_bar, decay rate, cost bound);
- model files round-trip exactly (TOML and JSON; singularly perturbed, LTI and network kinds).

Each property keeps its examples cheap (a few hundred learning intervals, small plants); the certificate
property runs the LMIs and so has the fewest examples.
"""

from __future__ import annotations

import warnings

import numpy as np
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st
from numpy.testing import assert_allclose, assert_array_equal

from sptoolbox.certify import certify
from sptoolbox.errors import AssumptionError, SolverError
from sptoolbox.learn import FullStateADP
from sptoolbox.models import ClusteredNetwork, Design, LTISystem, Plant, load_model, parse_model, save_model
from sptoolbox.reference import lqr, slow_lqr
from sptoolbox.sim import design_exploration, simulate
from sptoolbox.workflow import LearningSettings, run_learning
from tests.conftest import random_sp_system

seeds = st.integers(0, 2**32 - 1)
# Properties that write files get a fresh folder per example from tmp_path_factory (function-scoped tmp_path
# would be shared by all examples).
FILES = settings(suppress_health_check=[HealthCheck.function_scoped_fixture])


def stabilizing_slow_gain(system, q: float = 0.1) -> np.ndarray:
    """An LQR gain of the reduced model with other weights than the design's: a K0 that is not Kbar."""
    s = system.slow()
    try:
        return lqr(s.A, s.B, q * np.eye(system.n_slow), np.eye(system.n_inputs)).K
    except (AssumptionError, SolverError):
        assume(False)  # an unstabilizable random draw: no LQR problem to learn


# --------------------------------------------------------------------------- eps -> 0: the slow learner finds Kbar
@settings(max_examples=15, deadline=None)
@given(seed=seeds, r=st.integers(1, 3), nf=st.integers(1, 2), m=st.integers(1, 2))
def test_slow_learner_returns_kbar_as_eps_goes_to_zero(seed, r, nf, m):
    """Paper Theorem 2 at eps = 1e-6: K = Kbar + O(eps), with noise-free data; what is left is quadrature error
    and the conditioning of the data (measured 1e-7 .. 3e-4 on random plants)."""
    rng = np.random.default_rng(seed)
    system = random_sp_system(rng, r, nf, m, eps=1e-6)
    design = Design.build(r, r + nf, m, Q=1.0, R=1.0, K0=stabilizing_slow_gain(system), x0=rng.normal(size=r + nf))
    plant = Plant(system=system, design=design, name="random")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)  # an ill-conditioned draw is judged by its condition_
        run = run_learning(plant, "slow", LearningSettings(n_intervals=600))
    Kbar = slow_lqr(system, design.Q, design.R).K
    assume(run.learner.condition_ < 1e4)  # rank-poor exploration of an awkward draw says nothing about eps
    assert np.all(np.isfinite(run.learner.K_)) and run.learner.converged_
    assert np.linalg.norm(run.learner.K_ - Kbar) / np.linalg.norm(Kbar) < 2e-3
    assert run.stable is True


# --------------------------------------------------------------------------- Kleinman is monotone on exact data
@settings(max_examples=30, deadline=None)
@given(seed=seeds, r=st.integers(1, 3), m=st.integers(1, 2))
def test_kleinman_iterates_are_monotone_on_exact_data(seed, r, m):
    """Data of an LTI plant (no fast part, exact simulation): every P_k - P_(k+1) is positive semi-definite up to
    round-off, and the iterates end at the ARE solution."""
    rng = np.random.default_rng(seed)
    A, B = rng.normal(size=(r, r)), rng.normal(size=(r, m))
    try:
        K0 = lqr(A, B, 0.1 * np.eye(r), np.eye(m)).K
        opt = lqr(A, B, np.eye(r), np.eye(m))
    except (AssumptionError, SolverError):
        assume(False)
    fastest = float(np.max(np.abs(np.linalg.eigvals(A - B @ K0))))
    e = design_exploration(m, band=(0.1, max(2.0, 2 * fastest)), n_unknowns=r * (r + 1) // 2 + r * m, seed=seed % 1000)
    traj = simulate(LTISystem(A, B), e, n_intervals=400, interval=0.02, K0=K0, x0=rng.normal(size=r), measure="full")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)
        learner = FullStateADP(Q=1.0, R=1.0, K0=K0).fit(traj)
    assume(learner.condition_ < 1e5)
    P = [h.P for h in learner.history_]
    for k in range(len(P) - 1):
        assert np.linalg.eigvalsh(P[k] - P[k + 1]).min() >= -1e-7 * np.linalg.norm(P[k]), k
    assert_allclose(learner.P_, opt.P, rtol=1e-6, atol=1e-8 * np.linalg.norm(opt.P))


# --------------------------------------------------------------------------- certificates agree with eigenvalues
def max_real(system, K: np.ndarray, eps: float) -> float:
    full = system.with_eps(eps).full()
    return float(np.max(np.linalg.eigvals(full.A - full.B @ K @ system.T).real))


@settings(max_examples=6, deadline=None)
@given(seed=seeds, nf=st.integers(1, 2), log_eps=st.floats(-2.0, 0.0), gain=st.floats(0.2, 4.0))
def test_certificates_agree_with_eigenvalues(seed, nf, log_eps, gain):
    rng = np.random.default_rng(seed)
    system = random_sp_system(rng, 2, nf, 1, eps=10.0**log_eps)
    K = gain * stabilizing_slow_gain(system, q=1.0)  # scaled: some draws do not stabilize the full plant
    cert = certify(system, K, rtol=1e-2, max_pieces=2, time_limit=30)
    re = max_real(system, K, system.eps)
    if cert.stable is True:
        assert re < 0
        assert cert.decay_rate <= -re * (1 + 1e-9)  # no certificate beats the eigenvalues
    if cert.stable is False:
        assert re >= 0
    if cert.stable_eigenvalues is not None:
        assert cert.stable_eigenvalues == (re < 0)
    es = cert.eps_star_result
    if es.exact and es.value is not None and es.value > 0:
        top = min(es.value, 1e3)
        for e in np.geomspace(top * 1e-4, 0.95 * top, 5):
            assert max_real(system, K, e) < 0, (e, es.value)  # Hurwitz on all of (0, eps*)
    if cert.eps_bar_lmi is not None:
        if es.exact and es.value is not None:
            assert cert.eps_bar_lmi <= es.value * (1 + 1e-9)
        for e in np.geomspace(cert.eps_bar_lmi * 1e-4, cert.eps_bar_lmi, 5):
            assert max_real(system, K, e) < 0, e  # proven for every eps in (0, eps_bar]
    if cert.J_bound is not None:
        assert cert.J_bound >= cert.J_on_full * (1 - 1e-8)


# --------------------------------------------------------------------------- model files round-trip
def psd(rng: np.random.Generator, n: int, definite: bool) -> np.ndarray:
    M = rng.normal(size=(n, n))
    return M @ M.T + (0.1 if definite else 0.0) * np.eye(n)


def round_trip(plant, folder, suffix):
    path = folder / f"plant{suffix}"
    save_model(plant, path)
    return load_model(path)


@FILES
@given(seed=seeds, r=st.integers(1, 3), nf=st.integers(1, 3), m=st.integers(1, 2), eps=st.floats(1e-6, 0.5),
       suffix=st.sampled_from([".toml", ".json"]), with_C=st.booleans())
def test_sp_model_files_round_trip(tmp_path_factory, seed, r, nf, m, eps, suffix, with_C):
    rng = np.random.default_rng(seed)
    base = random_sp_system(rng, r, nf, m, eps)
    n = r + nf
    sp = base if not with_C else type(base)(**{k: getattr(base, k) for k in ("A11", "A12", "A21", "A22", "B1", "B2")},
                                            eps=eps, C=rng.normal(size=(2, n)))
    design = Design.build(r, n, m, Q=psd(rng, r, False), R=psd(rng, m, True), x0=rng.normal(size=n),
                          K0=rng.normal(size=(m, r)), Q_full=psd(rng, n, False), K0_full=rng.normal(size=(m, n)))
    plant = Plant(system=sp, design=design, name="random-sp", description="a random plant")
    back = round_trip(plant, tmp_path_factory.mktemp("sp"), suffix)
    for key in ("A11", "A12", "A21", "A22", "B1", "B2"):
        assert_array_equal(getattr(back.system, key), getattr(sp, key))
    assert back.system.eps == sp.eps and back.name == "random-sp" and back.description == "a random plant"
    assert (back.system.C is None) == (sp.C is None)
    if sp.C is not None:
        assert_array_equal(back.system.C, sp.C)
    for key in ("Q", "R", "x0", "K0", "Q_full", "R_full", "K0_full"):
        assert_array_equal(getattr(back.design, key), getattr(design, key))


@FILES
@given(seed=seeds, r=st.integers(1, 2), nf=st.integers(1, 3), m=st.integers(1, 2),
       suffix=st.sampled_from([".toml", ".json"]), by_T=st.booleans())
def test_lti_model_files_round_trip(tmp_path_factory, seed, r, nf, m, suffix, by_T):
    rng = np.random.default_rng(seed)
    n = r + nf
    # eigenvalues -0.1 .. -1 (slow) and -20 .. -100 (fast) in scrambled coordinates: a clear time-scale gap
    S = np.eye(n) + 0.3 * rng.normal(size=(n, n))
    lam = np.concatenate([-rng.uniform(0.1, 1.0, r), -rng.uniform(20.0, 100.0, nf)])
    A = S @ np.diag(lam) @ np.linalg.inv(S)
    data = {"kind": "lti", "name": "random-lti", "A": A.tolist(), "B": rng.normal(size=(n, m)).tolist(),
            "design": {"Q": 2.0, "R": 1.0, "x0": rng.normal(size=n).tolist()}}
    if by_T:
        data["T"] = np.linalg.inv(S)[:r].tolist()  # the slow modal coordinates
    else:
        data["n_slow"] = r
    plant = parse_model(data, source="random-lti")
    back = round_trip(plant, tmp_path_factory.mktemp("lti"), suffix)
    assert back.kind == "lti" and back.system.n_slow == r
    for key in ("A11", "A12", "A21", "A22", "B1", "B2"):
        assert_array_equal(getattr(back.system, key), getattr(plant.system, key))
    assert back.system.eps == plant.system.eps
    assert_array_equal(back.transform, plant.transform)
    assert_array_equal(back.design.x0, plant.design.x0)


@FILES
@given(seed=seeds, sizes=st.lists(st.integers(1, 4), min_size=2, max_size=4).map(lambda s: [max(s[0], 2), *s[1:]]),
       state_dim=st.integers(1, 2), suffix=st.sampled_from([".toml", ".json"]), shuffle=st.booleans(),
       with_eps=st.booleans())
def test_network_model_files_round_trip(tmp_path_factory, seed, sizes, state_dim, suffix, shuffle, with_eps):
    # sizes: the first cluster has at least two agents, so the network has fast states and an eps
    rng = np.random.default_rng(seed)
    F = np.zeros((state_dim, state_dim)) if state_dim == 1 else np.array([[0.0, 1.0], [-1.0, 0.0]])
    net = ClusteredNetwork.random(sizes, seed=rng, shuffle=shuffle, state_dim=state_dim, F=F)
    r, s = len(sizes), state_dim
    data = {"kind": "clustered_network", "name": "random-net", "clusters": [list(c) for c in net.clusters],
            "edges": net.edges.tolist(), "F": net.F.tolist(),
            "design": {"Q": psd(rng, r * s, False).tolist(), "R": 2.0,
                       "Q_cluster": [psd(rng, s, False).tolist() for _ in range(r)], "R_cluster": [3.0] * r,
                       "x0": rng.normal(size=net.n_states).tolist(), "K0": 1.0}}
    if with_eps:
        data["eps"] = float(rng.uniform(0.01, 0.2))
    plant = parse_model(data, source="random-net")
    back = round_trip(plant, tmp_path_factory.mktemp("net"), suffix)
    assert back.kind == "clustered_network" and back.name == "random-net"
    assert back.network.clusters == plant.network.clusters
    assert_array_equal(back.network.edges, plant.network.edges)
    assert_array_equal(back.network.F, plant.network.F)
    assert (back.network.B != plant.network.B).nnz == 0
    assert back.network.eps == plant.network.eps
    for key in ("Q", "R", "x0", "K0"):
        assert_array_equal(getattr(back.design, key), getattr(plant.design, key))
    for a in range(r):
        assert_array_equal(back.design.Q_cluster[a], plant.design.Q_cluster[a])
        assert_array_equal(back.design.R_cluster[a], plant.design.R_cluster[a])
