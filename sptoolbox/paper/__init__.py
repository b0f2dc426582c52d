"""The paper's Section 7 experiments, each a function returning its numbers beside the published ones.

Mukherjee, Bai & Chakrabortty, "Reduced-Dimensional Reinforcement Learning Control using Singular Perturbation
Approximations", Section 7. Where the paper's inputs are unpublished (exploration signals, network weights, K0)
the functions say what they use instead. ``PAPER`` holds the published numbers (``sptoolbox/paper/_constants.py``,
the toolbox's one copy of them); the experiments are in ``sptoolbox/paper/_section7.py``.
"""

from ._constants import PAPER as PAPER
from ._constants import PAPER_7_2_COSTS as PAPER_7_2_COSTS
from ._section7 import section_7_1 as section_7_1
from ._section7 import section_7_2 as section_7_2
from ._section7 import section_7_3 as section_7_3
from ._section7 import table_1 as table_1
from ._section7 import table_2 as table_2

__all__ = ["PAPER", "section_7_1", "table_1", "section_7_2", "section_7_3", "table_2"]
