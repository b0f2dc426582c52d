"""Model-free learning: the off-policy Kleinman core, the ADP learners built on it, the neuro-adaptive observer.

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
from ._observer import NeuroAdaptiveObserver as NeuroAdaptiveObserver
from ._observer import ObserverDesign as ObserverDesign
from ._observer import kalman_observer_gain as kalman_observer_gain
from ._observer import observability_defect as observability_defect
from ._output import OutputFeedbackADP as OutputFeedbackADP
from ._uncertainty import UNCERTAINTY_WARN as UNCERTAINTY_WARN
from ._uncertainty import GainUncertainty as GainUncertainty
from ._uncertainty import jackknife_gain as jackknife_gain

__all__ = [
    "ClusterADP",
    "DataMatrices",
    "DecentralizedClusterADP",
    "FullStateADP",
    "GainUncertainty",
    "IterationRecord",
    "KleinmanResult",
    "NeuroAdaptiveObserver",
    "ObserverDesign",
    "OffPolicyADP",
    "OutputFeedbackADP",
    "SlowStateADP",
    "UNCERTAINTY_WARN",
    "build_data_matrices",
    "cluster_averages",
    "jackknife_gain",
    "kalman_observer_gain",
    "kleinman_offpolicy",
    "observability_defect",
]
