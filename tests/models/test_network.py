"""ClusteredNetwork: validation, matrices, eps estimates, generators, network25 (paper Sections 5, 7.1)."""

from __future__ import annotations

import numpy as np
import pytest
import scipy.sparse as sp
from hypothesis import given
from hypothesis import strategies as st
from numpy.testing import assert_allclose

from sptoolbox.errors import AssumptionError, DimensionError, ModelError, ModelFileError
from sptoolbox.models import _clustered_network as class_module
from sptoolbox.models import _network_spectrum as spectrum_module
from sptoolbox.models._network import (
    DENSE_LIMIT,
    PAPER_SLOW_EIGENVALUES,
    ClusteredNetwork,
    NetworkDesign,
    network25,
    network25_model,
    network_to_dict,
    parse_network,
    smallest_laplacian_eigenpairs,
)

EXACT = dict(rtol=0, atol=1e-12)  # identities that hold to rounding
NUMERIC = dict(rtol=1e-9, atol=1e-10)  # two computations of the same matrix
PAPER = dict(rtol=0, atol=5e-4)  # the paper prints 3-4 digits

# Two clusters of three scalar agents, indices interleaved: cluster 0 = {0, 2, 4}, cluster 1 = {1, 3, 5}.
SMALL_CLUSTERS = [[0, 2, 4], [1, 3, 5]]
SMALL_EDGES = [[0, 2, 10.0], [2, 4, 8.0], [4, 0, 9.0], [1, 3, 12.0], [3, 5, 7.0], [0, 1, 0.3], [4, 5, 0.2]]


def small() -> ClusteredNetwork:
    return ClusteredNetwork(SMALL_CLUSTERS, SMALL_EDGES)


# ---------------------------------------------------------------------------------------------------------
# bad input: one-line messages naming the cluster, agent or edge


@pytest.mark.parametrize(
    ("clusters", "edges", "match"),
    [
        ([[0, 1], [1, 2]], [[0, 1, 1.0], [1, 2, 1.0]], r"agent 1 is in cluster 0 and in cluster 1"),
        ([[0, 1, 1], [2]], [[0, 1, 1.0]], r"agent 1 is twice in cluster 0"),
        ([[0, 1], [3]], [[0, 1, 1.0]], r"cluster 1 names agent 3, .* agent\(s\) \[2\] are in no cluster"),
        ([[0, 1], [-1]], [[0, 1, 1.0]], r"cluster 1 names agent -1; agent indices start at 0"),
        ([[0, 1], []], [[0, 1, 1.0]], r"cluster 1 is empty"),
        ([[0, 1.5]], [], r"cluster 0: agent index 1.5 is not an integer"),
        ([], [], r"clusters must be a non-empty list"),
        ([[0, 1], [2, 3]], [[0, 1, 1.0], [2, 3, 0.0]], r"edge 1 \[2, 3, 0\] has weight 0; .* must be > 0"),
        ([[0, 1], [2, 3]], [[0, 1, -2.0], [2, 3, 1.0]], r"edge 0 \[0, 1, -2\] has weight -2"),
        ([[0, 1], [2, 3]], [[0, 1, 1.0], [2, 2, 1.0]], r"edge 1 \[2, 2, 1\] is a self-loop on agent 2"),
        ([[0, 1], [2, 3]], [[0, 1, 1.0], [2, 4, 1.0]], r"edge 1 \[2, 4, 1\] names agent 4, but there are 4 agents"),
        ([[0, 1], [2, 3]], [[0, 1, 1.0], [2, 3, 1.0], [1, 0, 2.0]], r"edge 2 \[1, 0, 2\] duplicates edge 0 \[0, 1"),
        ([[0, 1], [2, 3]], [[0, 1, 1.0], [2, 3.5, 1.0]], r"edge 1 .* agent indices must be integers"),
        ([[0, 1], [2, 3]], [[0, 1], [2, 3]], r"edges must be a list of \[i, j, weight\] triples"),
        ([[0, 1], [2, 3]], [[0, 1, 1.0], [2, 3, np.nan]], r"edge 1 .* non-finite"),
    ],
)
def test_bad_clusters_and_edges(clusters, edges, match):
    with pytest.raises(ModelError, match=match) as info:
        ClusteredNetwork(clusters, edges)
    assert "\n" not in str(info.value)


def test_disconnected_cluster_is_named():
    # Cluster 2 = agents [5, 9, 11]: 5-9 coupled, 11 only coupled to another cluster.
    clusters = [[0, 1, 2], [3, 4, 6, 7, 8, 10], [5, 9, 11]]
    edges = [
        [0, 1, 5.0],
        [1, 2, 5.0],
        [3, 4, 5.0],
        [4, 6, 5.0],
        [6, 7, 5.0],
        [7, 8, 5.0],
        [8, 10, 5.0],
        [5, 9, 5.0],
        [2, 3, 0.1],
        [10, 11, 0.1],
        [9, 0, 0.1],
    ]
    with pytest.raises(AssumptionError) as info:
        ClusteredNetwork(clusters, edges)
    msg = str(info.value)
    assert msg.startswith("cluster 2 (agents [5, 9, 11]) is not internally connected: A22 would not be Hurwitz")
    assert "[5, 9] | [11]" in msg
    assert isinstance(info.value, ValueError)


def test_B_of_wrong_shape():
    with pytest.raises(DimensionError, match=r"Incompatible dimensions of B; expected \(6, 6\) but found \(6, 2\)"):
        ClusteredNetwork(SMALL_CLUSTERS, SMALL_EDGES, B=np.ones((6, 2)))
    with pytest.raises(DimensionError, match=r"expected \(12, 12\) but found \(6, 6\)"):
        ClusteredNetwork(SMALL_CLUSTERS, SMALL_EDGES, F=np.zeros((2, 2)), B=sp.eye_array(6))


@pytest.mark.parametrize(
    ("F", "match"),
    [
        ([[0.1]], r"eigenvalue 0\.1.*positive real part: Assumption 3"),
        ([[0.0, 1.0], [0.0, 0.0]], r"non-semisimple eigenvalue 0.*algebraic multiplicity 2, geometric 1.*Assumption 3"),
        ([[0.0, 1.0, 0, 0], [-1.0, 0, 1.0, 0], [0, 0, 0, 1.0], [0, 0, -1.0, 0]], r"non-semisimple eigenvalue"),
    ],
)
def test_F_violating_assumption_3(F, match):
    with pytest.raises(AssumptionError, match=match):
        ClusteredNetwork(SMALL_CLUSTERS, SMALL_EDGES, F=F)


def test_marginally_stable_F_accepted():
    # Semisimple imaginary-axis eigenvalues (an oscillator, a repeated zero) and stable ones are fine.
    for F in ([[0.0, 1.0], [-1.0, 0.0]], np.zeros((2, 2)), [[-1.0, 5.0], [0.0, -2.0]]):
        assert ClusteredNetwork(SMALL_CLUSTERS, SMALL_EDGES, F=F).state_dim == 2
    with pytest.raises(DimensionError, match="F must be square"):
        ClusteredNetwork(SMALL_CLUSTERS, SMALL_EDGES, F=np.zeros((1, 2)))


def test_frozen():
    net = small()
    with pytest.raises(AttributeError):
        net.F = np.eye(1)  # type: ignore[misc]


# ---------------------------------------------------------------------------------------------------------
# matrices


def test_sizes_and_edge_canonical_form():
    net = small()
    assert (net.n_agents, net.n_clusters, net.state_dim, net.cluster_sizes) == (6, 2, 1, (3, 3))
    assert (net.n_states, net.n_slow, net.n_reduced_inputs, net.n_edges) == (6, 2, 2, 7)
    assert np.all(net.edge_index[:, 0] < net.edge_index[:, 1])  # [4, 0] stored as [0, 4]
    assert_allclose(net.edges[2], [0, 4, 9.0], **EXACT)
    assert net.cluster_of.tolist() == [0, 1, 0, 1, 0, 1]
    assert net.is_connected


def test_laplacian_split_and_state_matrix():
    net = ClusteredNetwork(SMALL_CLUSTERS, SMALL_EDGES, F=[[0.0, 1.0], [-1.0, 0.0]])
    for M in (net.Lap, net.L_I, net.L_ext, net.L_E, net.A, net.B, net.G1, net.G):
        assert sp.issparse(M) and M.format == "csr"
    Lap = net.Lap.toarray()
    assert_allclose(Lap @ np.ones(6), 0, **EXACT)
    assert_allclose(Lap, Lap.T, **EXACT)
    assert_allclose(Lap, (net.L_I + net.eps * net.L_E).toarray(), **NUMERIC)
    assert_allclose(Lap, (net.L_I + net.L_ext).toarray(), **EXACT)
    assert_allclose(net.L_ext.toarray()[0, 1], -0.3, **EXACT)  # absolute external weight
    assert net.L_I.toarray()[0, 1] == 0  # agents 0, 1 are in different clusters
    A = np.kron(np.eye(6), net.F) - np.kron(Lap, np.eye(2))
    assert_allclose(net.A.toarray(), A, **EXACT)
    assert_allclose(net.full().A, A, **EXACT)
    assert_allclose(net.full().B, np.eye(12), **EXACT)


def test_shuffled_indices_average_and_project_by_membership():
    net = small()
    x = np.array([1.0, 10.0, 2.0, 20.0, 3.0, 30.0])
    assert_allclose(net.T @ x, [2.0, 20.0], **EXACT)  # mean of agents {0, 2, 4} and {1, 3, 5}
    assert_allclose(net.M @ np.array([7.0, -1.0]), [7.0, -1.0, 7.0, -1.0, 7.0, -1.0], **EXACT)
    assert_allclose(net.U, net.M, **EXACT)  # s = 1
    # G1 rows e_i - e_ref with the first listed agent as reference
    assert_allclose(
        net.G1.toarray(), [[-1, 0, 1, 0, 0, 0], [-1, 0, 0, 0, 1, 0], [0, -1, 0, 1, 0, 0], [0, -1, 0, 0, 0, 1]], **EXACT
    )


def test_vector_agents():
    F = [[0.0, 2.0], [-2.0, 0.0]]
    net = ClusteredNetwork.random([3, 4, 2], seed=7, shuffle=True, F=F)
    s, n, r = 2, 9, 3
    assert net.T.shape == (r * s, n * s) and net.G.shape == ((n - r) * s, n * s) and net.M.shape == (n * s, r * s)
    assert_allclose(net.T @ net.M, np.eye(r * s), **EXACT)
    assert_allclose((net.G @ net.M), 0, **EXACT)
    # Slow eigenvalues: eig(F) - mu_k over the r smallest Laplacian eigenvalues mu_k.
    lam_A = np.linalg.eigvals(net.full().A)
    slow = net.slow_eigenvalues()
    assert slow.shape == (r * s,)
    for lam in slow:
        assert np.min(np.abs(lam_A - lam)) < 1e-9
    mu = np.linalg.eigvalsh(net.Lap.toarray())[:r]
    assert_allclose(np.sort(slow.real), np.sort(np.repeat(-mu, 2)), **NUMERIC)
    assert_allclose(np.sort(np.abs(slow.imag)), 2.0, **NUMERIC)
    dec = net.to_sp()
    assert dec.system.n_slow == r * s and dec.system.n_inputs == n * s
    assert np.linalg.eigvals(dec.system.A22).real.max() < 0


def test_to_sp_is_the_network_in_new_coordinates():
    net = ClusteredNetwork.random([4, 3, 5], seed=3, shuffle=True)
    for projected in (False, True):
        dec = net.to_sp(projected=projected)
        full = dec.system.full()
        Tcal = dec.transform
        assert_allclose(dec.T, net.T, **EXACT)
        assert_allclose(full.A, Tcal @ net.full().A @ np.linalg.inv(Tcal), **NUMERIC)
        B = net.full().B @ net.M if projected else net.full().B
        assert_allclose(full.B, Tcal @ B, **NUMERIC)
        assert dec.eps == net.eps
    # B = I: the reduced input does not reach the fast states (G M = 0), B2 = 0.
    assert_allclose(net.to_sp(projected=True).system.B2, 0, **EXACT)


def test_slow_eigenvalues_match_dense_eigenvalues():
    net = ClusteredNetwork.random([5, 6, 7, 4], seed=11, shuffle=True)
    lam = np.sort(np.linalg.eigvals(net.full().A).real)[::-1]
    assert_allclose(net.slow_eigenvalues(), lam[:4], **NUMERIC)
    assert net.slow_eigenvalues()[0] == 0.0


# ---------------------------------------------------------------------------------------------------------
# eps estimates


def test_eps_estimates_and_override():
    net = small()
    # lambda_2 of the two internal triangles/paths, ||L_ext|| from the two external edges (disjoint: 2 w_max)
    lam2 = [np.linalg.eigvalsh(net.L_I.toarray()[np.ix_(c, c)])[1] for c in SMALL_CLUSTERS]
    assert_allclose(net.internal_lambda2, lam2, **NUMERIC)
    assert_allclose(net.external_norm, 0.6, **NUMERIC)
    assert_allclose(net.eps_coupling, 0.6 / min(lam2), **NUMERIC)
    mu = np.linalg.eigvalsh(net.Lap.toarray())
    assert_allclose(net.eps_spectral, mu[1] / mu[2], **NUMERIC)
    assert net.eps == net.eps_coupling
    over = ClusteredNetwork(SMALL_CLUSTERS, SMALL_EDGES, eps_override=0.05)
    assert over.eps == 0.05
    assert_allclose((over.L_I + 0.05 * over.L_E).toarray(), over.Lap.toarray(), **NUMERIC)
    with pytest.raises(ModelError, match="eps must be a finite number > 0"):
        ClusteredNetwork(SMALL_CLUSTERS, SMALL_EDGES, eps_override=-1.0)


def test_no_external_edges_has_no_eps():
    net = ClusteredNetwork([[0, 1], [2, 3]], [[0, 1, 1.0], [2, 3, 1.0]])
    assert net.eps_coupling == 0.0 and not net.is_connected
    with pytest.raises(ModelError, match="no inter-cluster edges"):
        _ = net.eps


def test_with_eps_rescales_external_coupling_only():
    net = network25()
    half = net.with_eps(net.eps / 2)
    assert_allclose(half.eps_coupling, net.eps / 2, rtol=1e-12)
    assert_allclose(half.L_I.toarray(), net.L_I.toarray(), **EXACT)
    assert_allclose(half.L_E.toarray(), net.L_E.toarray(), **NUMERIC)
    # Slow eigenvalues scale with eps to first order (Chow & Kokotovic 1985): ratio close to 1/2.
    ratio = half.slow_eigenvalues()[1:] / net.slow_eigenvalues()[1:]
    assert_allclose(ratio, 0.5, atol=0.01)


@given(
    sizes=st.lists(st.integers(1, 6), min_size=2, max_size=5),
    seed=st.integers(0, 2**31),
    s=st.sampled_from([1, 2]),
)
def test_coordinate_identities_for_random_partitions(sizes, seed, s):
    # G1 U = 0, T1 U = I, [T; G] invertible with inverse [M, G^+] (paper Section 5.1, Appendix C: T1 G1^+ = 0).
    net = ClusteredNetwork.random(sizes, seed=seed, shuffle=True, state_dim=s)
    U, T1, G1 = net.U, net.T1, net.G1.toarray()
    assert_allclose(G1 @ U, 0, **EXACT)
    assert_allclose(T1 @ U, np.eye(len(sizes)), **EXACT)
    G = net.G.toarray()
    Gp = np.linalg.pinv(G) if G.size else G.T
    assert_allclose(np.hstack([net.M, Gp]) @ np.vstack([net.T, G]), np.eye(net.n_states), atol=1e-10)
    if sum(sizes) > len(sizes):
        # the coupling ratio bounds the spectral ratio (Courant-Fischer on range(U), Weyl on L_I + L_ext)
        assert net.eps_spectral <= net.eps_coupling * (1 + 1e-9)


# ---------------------------------------------------------------------------------------------------------
# generators


def test_random_is_reproducible_connected_and_shuffled():
    a = ClusteredNetwork.random([4, 6, 3, 5], seed=42, shuffle=True)
    b = ClusteredNetwork.random([4, 6, 3, 5], seed=42, shuffle=True)
    assert a.clusters == b.clusters
    assert_allclose(a.edges, b.edges, **EXACT)
    assert a.cluster_sizes == (4, 6, 3, 5) and a.is_connected
    assert sorted(i for c in a.clusters for i in c) == list(range(18))
    assert any(c != tuple(range(c[0], c[0] + len(c))) for c in a.clusters)  # scattered indices
    w = a.edge_weight
    assert np.all((w[a.internal_edges] >= 5) & (w[a.internal_edges] <= 10))
    assert np.all((w[~a.internal_edges] >= 0.1) & (w[~a.internal_edges] <= 0.5))
    plain = ClusteredNetwork.random([4, 6], seed=1)
    assert plain.clusters == ((0, 1, 2, 3), (4, 5, 6, 7, 8, 9))


def test_random_bad_arguments():
    with pytest.raises(ModelError, match="cluster_sizes"):
        ClusteredNetwork.random([3, 0])
    with pytest.raises(ModelError, match="internal weight range"):
        ClusteredNetwork.random([3, 3], internal=(2.0, 1.0))
    with pytest.raises(ModelError, match="p_external must be a probability"):
        ClusteredNetwork.random([3, 3], p_external=1.5)


@pytest.mark.parametrize(("n", "r"), [(1000, 20), (10_000, 20)])
def test_large_networks_stay_sparse(n, r):
    # Speed targets live in benchmarks/ (sptoolbox bench); here only the structure is pinned.
    net = ClusteredNetwork.random([n // r] * r, seed=5, shuffle=True)
    A, L_ext, G, T, M = net.A, net.L_ext, net.G, net.T, net.M
    assert A.shape == (n, n) and sp.issparse(A) and A.nnz < 20 * n
    assert T.shape == (r, n) and M.shape == (n, r) and G.shape == (n - r, n) and L_ext.nnz > 0
    if n > DENSE_LIMIT:
        with pytest.raises(ModelError, match="DENSE_LIMIT"):
            net.full()


def test_sparse_eigensolver_path_matches_dense(monkeypatch):
    # Lower the dense/sparse threshold so a 300-agent network takes the shift-invert Lanczos path.
    net = ClusteredNetwork.random([15] * 20, seed=8, shuffle=True)
    dense = net.slow_eigenvalues()
    monkeypatch.setattr(spectrum_module, "DENSE_EIG_AGENTS", 100)
    monkeypatch.setattr(class_module, "DENSE_EIG_AGENTS", 100)
    again = ClusteredNetwork(net.clusters, net.edges)
    assert_allclose(again.slow_eigenvalues(), dense, rtol=1e-8, atol=1e-12)
    assert_allclose(again.eps_coupling, net.eps_coupling, rtol=1e-8)
    assert_allclose(again.eps_spectral, net.eps_spectral, rtol=1e-8)


def test_large_network_slow_eigenpairs():
    # 2,000 agents: above the dense threshold; check the Lanczos eigenpairs by their residuals.
    net = ClusteredNetwork.random([100] * 20, seed=8, shuffle=True)
    slow = net.slow_eigenvalues()
    assert slow.shape == (20,) and slow[0] == 0.0 and np.all(np.diff(slow) <= 0)
    lam, V = smallest_laplacian_eigenpairs(net.Lap, 21)
    assert_allclose(-lam[:20], slow, **EXACT)
    assert_allclose(V.T @ V, np.eye(21), atol=1e-10)
    assert np.abs(net.Lap @ V - V * lam).max() < 1e-9 * lam[-1]
    assert net.eps_spectral <= net.eps_coupling


def test_network25_slow_eigenvalues_near_the_paper():
    # Paper Section 7.1: 25 agents, 5 clusters, F = 0; slow eigenvalues -0.128, -0.195, -0.196, -0.2638 and 0.
    net = network25()
    assert (net.n_agents, net.n_clusters, net.state_dim, net.cluster_sizes) == (25, 5, 1, (5,) * 5)
    assert_allclose(net.slow_eigenvalues(), PAPER_SLOW_EIGENVALUES, **PAPER)
    lam = np.sort(np.linalg.eigvalsh(-net.Lap.toarray()))[::-1]
    assert_allclose(lam[:5], PAPER_SLOW_EIGENVALUES, **PAPER)
    assert lam[5] < -18  # fast eigenvalues well separated: eps_spectral about 0.0145
    assert_allclose(net.eps_spectral, 0.0145, atol=5e-4)
    assert net.eps_spectral < net.eps_coupling < 0.1


# ---------------------------------------------------------------------------------------------------------
# design and model files


def test_design_defaults_and_per_cluster_blocks():
    net = ClusteredNetwork.random([2, 3, 2], seed=2, state_dim=2)
    Q = np.diag(np.arange(1.0, 7.0))
    d = NetworkDesign.build(net, Q=Q, R=2.0)
    assert_allclose(d.Q_cluster[1], np.diag([3.0, 4.0]), **EXACT)
    assert_allclose(d.R_cluster[2], 2 * np.eye(2), **EXACT)
    assert "Q_cluster" in d.defaults and "Q" not in d.defaults
    Qf, Rf = d.full_weights(net)
    assert_allclose(Qf, net.T.T @ Q @ net.T, **EXACT)
    assert_allclose(Rf, np.eye(14), **EXACT)
    with pytest.raises(ModelError, match=r"Q_cluster has 2 entries; expected one per cluster \(3\)"):
        NetworkDesign.build(net, Q_cluster=[1.0, 1.0])
    with pytest.raises(DimensionError, match=r"Q_cluster\[1\] \(cluster 1\); expected \(2, 2\) but found \(3, 3\)"):
        NetworkDesign.build(net, Q_cluster=[1.0, np.eye(3), 1.0])
    with pytest.raises(ModelError, match=r"R_cluster\[0\] \(cluster 0\) must be positive definite"):
        NetworkDesign.build(net, R_cluster=[0.0, 1.0, 1.0])
    with pytest.raises(DimensionError, match=r"Incompatible dimensions of K0; expected \(6, 6\)"):
        NetworkDesign.build(net, K0=np.eye(3))
    with pytest.raises(ModelError, match=r"unknown design key\(s\) \['Qc'\]"):
        NetworkDesign.build(net, Qc=1.0)


def test_parse_network_round_trip_and_catalogue_entry():
    data = network25_model()
    plant = parse_network(data, source="builtin:network25")
    assert plant.kind == "clustered_network" and plant.name == "network25"
    assert_allclose(plant.design.Q, 10 * np.eye(5), **EXACT)
    assert [float(q[0, 0]) for q in plant.design.Q_cluster] == [10.0] * 5
    back = parse_network(network_to_dict(plant), source="again")
    assert back.network.clusters == plant.network.clusters
    assert_allclose(back.network.edges, plant.network.edges, **EXACT)
    assert_allclose(back.design.K0, np.eye(5), **EXACT)
    # vector agents, a non-identity B and an eps override survive the round trip
    net = ClusteredNetwork.random([2, 3], seed=1, F=[[0.0, 1.0], [-1.0, 0.0]], B=2 * np.eye(10))
    raw = {
        "kind": "clustered_network",
        "clusters": [list(c) for c in net.clusters],
        "edges": net.edges.tolist(),
        "F": net.F.tolist(),
        "B": (2 * np.eye(10)).tolist(),
        "eps": 0.02,
        "design": {"Q_cluster": [np.eye(2).tolist(), 3.0], "x0": list(range(10))},
    }
    p = parse_network(raw, source="dir/vec.json")
    assert p.name == "vec" and p.network.eps == 0.02 and p.network.state_dim == 2
    q = parse_network(network_to_dict(p), source="x")
    assert_allclose(q.network.B.toarray(), 2 * np.eye(10), **EXACT)
    assert q.network.eps == 0.02
    assert_allclose(q.design.Q_cluster[1], 3 * np.eye(2), **EXACT)
    assert parse_network(raw, source="s", eps=0.5).network.eps == 0.5


@pytest.mark.parametrize(
    ("change", "match"),
    [
        # Model-file cases (unknown and missing keys, bad edges, B, design weights) are in tests/test_bad_input.py,
        # through load_model and the CLI; this one only parse_network itself can see.
        ({"kind": "lti"}, r"m\.toml: parse_network reads kind 'clustered_network'"),
    ],
)
def test_parse_network_bad_files(change, match):
    data = {"kind": "clustered_network", "clusters": [[0, 1], [2, 3]], "edges": [[0, 1, 1.0], [2, 3, 1.0], [1, 2, 0.1]]}
    data.update(change)
    data = {k: v for k, v in data.items() if v is not None}
    with pytest.raises(ModelFileError, match=match) as info:
        parse_network(data, source="m.toml")
    assert "\n" not in str(info.value)
