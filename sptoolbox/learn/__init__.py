"""Model-free learning: the off-policy Kleinman core and the ADP learners built on it.

This package sees trajectory data and design weights only; it never imports a model
(``sptoolbox.models``, ``sptoolbox.reference``, ``sptoolbox.sim``, ``sptoolbox.certify``).
"""

from ._adp import FullStateADP as FullStateADP
from ._adp import OffPolicyADP as OffPolicyADP
from ._adp import SlowStateADP as SlowStateADP
from ._cluster import ClusterADP as ClusterADP
from ._cluster import DecentralizedClusterADP as DecentralizedClusterADP
from ._cluster import cluster_averages as cluster_averages
from ._data import DataMatrices as DataMatrices
from ._data import build_data_matrices as build_data_matrices
from ._kleinman import IterationRecord as IterationRecord
from ._kleinman import KleinmanResult as KleinmanResult
from ._kleinman import kleinman_offpolicy as kleinman_offpolicy

__all__ = [
    "ClusterADP",
    "DataMatrices",
    "DecentralizedClusterADP",
    "FullStateADP",
    "IterationRecord",
    "KleinmanResult",
    "OffPolicyADP",
    "SlowStateADP",
    "build_data_matrices",
    "cluster_averages",
    "kleinman_offpolicy",
]
