"""Design weights of a clustered network, the network plant, and the ``kind = "clustered_network"`` file form."""

from __future__ import annotations

import dataclasses
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import scipy.sparse as sp

from .._core._checks import check_length
from ..errors import ModelError, ModelFileError, SptoolboxError
from ._checks import as_matrix, as_vector, check_model_table, check_shape, weight_matrix
from ._clustered_network import ClusteredNetwork
from ._decompose import SPDecomposition
from ._sp import check_eps

__all__ = ["NetworkDesign", "NetworkPlant", "parse_network", "network_to_dict", "network_initial_state"]


def _square_or_scalar(value: Any, size: int, name: str) -> np.ndarray:
    """A gain: a scalar (times the identity) or a (size, size) matrix."""
    if _is_scalar(value):
        v = float(value)
        if not np.isfinite(v):
            raise ModelError(f"{name} must be finite; found {v}")
        return v * np.eye(size)
    arr = as_matrix(value, name)
    check_shape(arr, (size, size), name)
    return arr


def _is_scalar(value: Any) -> bool:
    """A bare number (``np.ndim`` cannot be used: ragged per-cluster lists are not arrays)."""
    return isinstance(value, int | float | np.number) or (isinstance(value, np.ndarray) and value.ndim == 0)


def per_cluster_weights(
    value: Any,
    r: int,
    s: int,
    name: str,
    *,
    definite: bool,
    default: Sequence[np.ndarray] | None = None,
    one_matrix: bool = False,
) -> list[np.ndarray]:
    """Per-cluster weights ``Q^alpha`` (or ``R^alpha``): r checked (s, s) matrices, one per cluster.

    The one validator of the network design (``Q_cluster``, ``R_cluster`` of a model file) and of the network
    references and costs.

    Parameters
    ----------
    value : float, or list of r floats or (s, s) arrays, or None
        A scalar applies to every cluster (times the identity).
    r, s : int
        Number of clusters and agent state dimension.
    name : str
        Name used in messages (``"Q_cluster"``: entries are named ``Q_cluster[1] (cluster 1)``).
    definite : bool
        Require positive definiteness (``R``) instead of semi-definiteness (``Q``).
    default : sequence of r arrays, optional
        Returned for ``value = None`` (otherwise ``None`` is refused).
    one_matrix : bool, default False
        Also take one (s, s) ndarray for every cluster (when ``r != s``, so that it cannot be read as r scalars).
    """
    if value is None and default is not None:
        return list(default)
    if _is_scalar(value) or (
        one_matrix and isinstance(value, np.ndarray) and value.ndim == 2 and value.shape == (s, s) and r != s
    ):
        # One weight for every cluster (a convenience: the schema's form is a list, one entry per cluster).
        return [weight_matrix(value, s, f"{name}[{a}]", definite=definite) for a in range(r)]
    if isinstance(value, np.ndarray) and value.ndim == 3:
        value = list(value)
    if not isinstance(value, Sequence | np.ndarray) or isinstance(value, str | bytes):
        raise ModelError(f"{name} must be a list with one weight per cluster ({r}); found {value!r}")
    if s == 1 and isinstance(value, np.ndarray) and value.ndim == 1:
        value = list(value)
    if len(value) != r:
        raise ModelError(f"{name} has {len(value)} entries; expected one per cluster ({r})")
    return [weight_matrix(v, s, f"{name}[{a}] (cluster {a})", definite=definite) for a, v in enumerate(value)]


@dataclass(frozen=True, eq=False)
class NetworkDesign:
    """Design weights of a clustered network (the ``[design]`` table of a ``clustered_network`` file).

    Attributes
    ----------
    Q : ndarray of shape (r s, r s)
        Weight on the cluster averages ``y`` (centralized reduced design); default ``I``.
    R : ndarray of shape (r s, r s)
        Weight on the reduced input ``u_tilde``; default ``I``.
    Q_cluster, R_cluster : tuple of r ndarrays of shape (s, s)
        Per-cluster weights ``Q^alpha``, ``R^alpha`` (decentralized design); default the diagonal blocks of
        ``Q``, ``R``.
    x0 : ndarray of shape (n s,) or None
        Initial network state; ``None``: costs are expectations over ``x0 ~ N(0, I)``.
    K0 : ndarray of shape (r s, r s) or None
        Initial stabilizing reduced gain (``u = -M K0 T x``).
    Q_full, R_full : ndarray of shape (n s, n s) or None
        Full-state weights; ``None`` means the default ``T' Q T`` and ``I`` (not materialized, so large networks
        stay sparse: use :meth:`full_weights`).
    K0_full : ndarray of shape (n s, n s) or None
        Initial stabilizing full-state gain.
    defaults : tuple of str
        Names of the fields that took their default.
    """

    Q: np.ndarray
    R: np.ndarray
    Q_cluster: tuple[np.ndarray, ...]
    R_cluster: tuple[np.ndarray, ...]
    x0: np.ndarray | None = None
    K0: np.ndarray | None = None
    Q_full: np.ndarray | None = None
    R_full: np.ndarray | None = None
    K0_full: np.ndarray | None = None
    defaults: tuple[str, ...] = ()

    KEYS = ("Q", "R", "Q_cluster", "R_cluster", "x0", "K0", "Q_full", "R_full", "K0_full")

    @classmethod
    def build(cls, network: ClusteredNetwork, **values: Any) -> NetworkDesign:
        """Validate raw design values (scalars, nested lists, arrays) against the network's sizes."""
        unknown = sorted(set(values) - set(cls.KEYS))
        if unknown:
            raise ModelError(f"unknown design key(s) {unknown}; expected some of {sorted(cls.KEYS)}")
        r, s, ns = network.n_clusters, network.state_dim, network.n_states
        rs = r * s
        defaults = [k for k in cls.KEYS if values.get(k) is None]
        Q = weight_matrix(1.0 if values.get("Q") is None else values["Q"], rs, "Q", definite=False)
        R = weight_matrix(1.0 if values.get("R") is None else values["R"], rs, "R", definite=True)
        blocks = [slice(a * s, (a + 1) * s) for a in range(r)]
        Q_default, R_default = [Q[b, b] for b in blocks], [R[b, b] for b in blocks]
        Qc = tuple(per_cluster_weights(values.get("Q_cluster"), r, s, "Q_cluster", definite=False, default=Q_default))
        Rc = tuple(per_cluster_weights(values.get("R_cluster"), r, s, "R_cluster", definite=True, default=R_default))
        x0 = values.get("x0")
        if x0 is not None:
            x0 = as_vector(x0, "x0")
            check_length(x0, ns, "x0")
        K0 = None if values.get("K0") is None else _square_or_scalar(values["K0"], rs, "K0")
        Q_full = None if values.get("Q_full") is None else weight_matrix(values["Q_full"], ns, "Q_full", definite=False)
        R_full = None if values.get("R_full") is None else weight_matrix(values["R_full"], ns, "R_full", definite=True)
        K0_full = None if values.get("K0_full") is None else _square_or_scalar(values["K0_full"], ns, "K0_full")
        return cls(
            Q=Q,
            R=R,
            Q_cluster=Qc,
            R_cluster=Rc,
            x0=x0,
            K0=K0,
            Q_full=Q_full,
            R_full=R_full,
            K0_full=K0_full,
            defaults=tuple(defaults),
        )

    def full_weights(self, network: ClusteredNetwork) -> tuple[np.ndarray, np.ndarray]:
        """Dense ``(Q_full, R_full)`` of shape (n s, n s) each, materializing the defaults ``T'QT`` and ``I``."""
        network._require_dense("full_weights()")
        Q_full = network.T.T @ self.Q @ network.T if self.Q_full is None else self.Q_full
        R_full = np.eye(network.n_inputs) if self.R_full is None else self.R_full
        return Q_full, R_full

    def to_dict(self, *, include_defaults: bool = False) -> dict[str, Any]:
        """Nested-list form (``None`` fields and, by default, defaulted fields omitted)."""
        out: dict[str, Any] = {}
        for key in self.KEYS:
            val = getattr(self, key)
            if val is None or (key in self.defaults and not include_defaults):
                continue
            out[key] = [np.asarray(v).tolist() for v in val] if isinstance(val, tuple) else np.asarray(val).tolist()
        return out


@dataclass(frozen=True, eq=False)
class NetworkPlant:
    """A clustered network as read from a model file or the catalogue: network plus design.

    Attributes
    ----------
    network : ClusteredNetwork
    design : NetworkDesign
    name : str
    kind : str
        Always ``"clustered_network"``.
    source : str
        Where it came from (path or ``builtin:<name>``).
    description : str
    raw : dict
        The dictionary it was parsed from.
    """

    network: ClusteredNetwork
    design: NetworkDesign
    name: str
    kind: str = "clustered_network"
    source: str = ""
    description: str = ""
    raw: dict[str, Any] = field(default_factory=dict, repr=False)

    def to_sp(self, *, projected: bool = False) -> SPDecomposition:
        """The network's SP form (see :meth:`ClusteredNetwork.to_sp`)."""
        return self.network.to_sp(projected=projected)

    def full_weights(self) -> tuple[np.ndarray, np.ndarray]:
        """Dense full-state weights ``(Q_full, R_full)``."""
        return self.design.full_weights(self.network)

    def with_eps(self, eps: float) -> NetworkPlant:
        """The same plant with the inter-cluster coupling rescaled to ``eps`` (:meth:`ClusteredNetwork.with_eps`)."""
        return dataclasses.replace(self, network=self.network.with_eps(eps))


_NETWORK_KEYS = {"kind", "name", "description", "clusters", "edges", "F", "B", "eps", "design"}
_NETWORK_REQUIRED = {"clusters", "edges"}


def parse_network(data: dict[str, Any], *, source: str = "<dict>", eps: float | None = None) -> NetworkPlant:
    """Build a :class:`NetworkPlant` from the dictionary form of a ``kind = "clustered_network"`` file.

    Schema: ``clusters`` (lists of 0-based agent indices), ``edges`` (``[i, j, weight]``), optional ``F`` (s x s,
    default ``[[0]]``), ``B`` (n s x n s, default identity), ``eps`` (override of the coupling-ratio estimate),
    ``name``, ``description``, and a ``[design]`` table with ``Q``, ``R`` (r s x r s or scalar), ``Q_cluster``,
    ``R_cluster`` (one s x s matrix or scalar per cluster), ``x0``, ``K0``, ``Q_full``, ``R_full``, ``K0_full``.

    Parameters
    ----------
    data : dict
        Parsed TOML/JSON content.
    source : str
        Prefix of error messages.
    eps : float, optional
        Override the file's (or the estimated) eps.

    Returns
    -------
    NetworkPlant

    Raises
    ------
    ModelFileError
        Missing, unknown or malformed keys, or an invalid network; one line starting with ``source``.
    """
    if not isinstance(data, dict):
        raise ModelFileError(f"{source}: a model file must hold a table/object at the top level")
    kind = data.get("kind", "clustered_network")
    if kind != "clustered_network":
        raise ModelFileError(f"{source}: parse_network reads kind 'clustered_network'; found {kind!r}")
    design_raw = check_model_table(data, source, kind, _NETWORK_KEYS, _NETWORK_REQUIRED, NetworkDesign.KEYS)
    try:
        override = eps if eps is not None else data.get("eps")
        network = ClusteredNetwork(
            clusters=data["clusters"],
            edges=data["edges"],
            F=data.get("F", [[0.0]]),
            B=data.get("B"),
            eps_override=None if override is None else check_eps(override),
        )
        design = NetworkDesign.build(network, **design_raw)
    except SptoolboxError as exc:
        raise ModelFileError(f"{source}: {exc}") from None
    name = data.get("name") or Path(source).stem
    return NetworkPlant(
        network=network,
        design=design,
        name=name,
        source=source,
        description=data.get("description", ""),
        raw=dict(data),
    )


def network_to_dict(plant: NetworkPlant) -> dict[str, Any]:
    """Dictionary (model-file) form of a :class:`NetworkPlant`; ``parse_network`` reads it back."""
    net = plant.network
    out: dict[str, Any] = {"kind": "clustered_network", "name": plant.name}
    if plant.description:
        out["description"] = plant.description
    out["clusters"] = [list(c) for c in net.clusters]
    out["edges"] = [[int(i), int(j), float(w)] for i, j, w in net.edges]
    if net.state_dim != 1 or np.any(net.F != 0):
        out["F"] = net.F.tolist()
    eye = sp.eye_array(net.n_states, format="csr")
    if (net.B != eye).nnz:
        net._require_dense("writing a non-identity B")
        out["B"] = net.B.toarray().tolist()
    if net.eps_override is not None:
        out["eps"] = net.eps_override
    design = plant.design.to_dict()
    if design:
        out["design"] = design
    return out


def network_initial_state(network: Any, *, seed: int = 7) -> np.ndarray:
    """A reproducible initial state for a network without one: distinct cluster levels plus agent spread.

    The paper's initial states are unpublished ("different initial conditions"); this one gives every cluster
    its own average (levels 1, -0.5, 2, -1.5, 0.5, repeating) and every agent a spread of 0.3 around it. The
    report's network figures start from it, and so does the observer-in-the-loop simulation of the network
    output learners when the design table has no ``x0``.

    Returns
    -------
    ndarray of shape (n_states,)
    """
    levels = np.array([1.0, -0.5, 2.0, -1.5, 0.5])
    rng = np.random.default_rng(seed)
    s = network.state_dim
    x0 = np.empty(network.n_states)
    for a, members in enumerate(network.clusters):
        for i in members:
            x0[i * s : (i + 1) * s] = levels[a % levels.size] + 0.3 * rng.standard_normal(s)
    return x0
