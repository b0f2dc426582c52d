"""Clustered multi-agent consensus networks (paper Sections 5-6; Chow & Kokotovic 1985).

See docs/theory/networks.md#network-sp-form.

Agents ``x_i' = F x_i + sum_j a_ij (x_j - x_i) + b_i u_i`` give ``x' = A x + B u`` with
``A = I_n ⊗ F - Lap ⊗ I_s``. Clusters of strongly coupled agents, weakly coupled to each other, split the
Laplacian as ``Lap = L_I + eps L_E`` and make the cluster averages ``y = T x`` the slow states.

Conventions (documented in docs/networks.md):

- matrices whose size grows with n in both dimensions (``Lap``, ``L_I``, ``L_ext``, ``L_E``, ``G1``, ``G``, ``A``,
  ``B``) are ``scipy.sparse`` CSR arrays; thin ones (``U``, ``T1``, ``T``, ``M``) and ``F`` are dense;
- dense n s x n s forms (``full()``, ``to_sp()``) are refused above :data:`DENSE_LIMIT` states;
- agents are numbered 0..n-1; clusters list their agents in any order; the first agent listed in a cluster is its
  reference agent (the ``e_ref`` of ``G1``);
- an undirected pair may appear only once in ``edges`` (a duplicate is refused, not merged: in a hand-written
  file a repeated pair is far more often a typo than two parallel couplings).

The code is in private modules by topic, its names re-exported here: :mod:`._clustered_network` (the class and
:data:`DENSE_LIMIT`), :mod:`._network_checks` (its validators), :mod:`._network_spectrum` (the Laplacian
eigensolver), :mod:`._network_random` (the random generator), :mod:`._network25` (the paper's network) and
:mod:`._network_files` (design weights, plant, file form and a default initial state).
"""

from __future__ import annotations

# Beyond __all__, PAPER_SLOW_EIGENVALUES, check_marginally_stable and _is_scalar stay importable from here (tests
# and sptoolbox.reference import them from this module).
from ._clustered_network import DENSE_LIMIT, ClusteredNetwork
from ._network25 import PAPER_SLOW_EIGENVALUES as PAPER_SLOW_EIGENVALUES
from ._network25 import network25, network25_model
from ._network_checks import check_marginally_stable as check_marginally_stable
from ._network_files import NetworkDesign, NetworkPlant, network_initial_state, network_to_dict, parse_network
from ._network_files import _is_scalar as _is_scalar
from ._network_spectrum import smallest_laplacian_eigenpairs

__all__ = [
    "DENSE_LIMIT",
    "ClusteredNetwork",
    "NetworkDesign",
    "NetworkPlant",
    "network25",
    "network25_model",
    "parse_network",
    "network_to_dict",
    "network_initial_state",
    "smallest_laplacian_eigenpairs",
]
