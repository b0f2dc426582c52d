"""The paper's published numbers: the one copy in the toolbox (Section 7, Tables 1 and 2).

Mukherjee, Bai & Chakrabortty, "Reduced-Dimensional Reinforcement Learning Control using Singular Perturbation
Approximations", Section 7. Code that shows a published number beside ours (``sptoolbox demo``, the
``sptoolbox reproduce`` report) reads it from here. Plain Python data: importing this module is free.
"""

from __future__ import annotations

from typing import Any

__all__ = ["PAPER", "PAPER_7_2_COSTS"]

#: Published numbers (Section 7, Tables 1 and 2; Section 7.3 publishes settings, not results, for its SP plant).
PAPER: dict[str, Any] = {
    "7.1": {"K": [[3.80, 1.38]], "J": 7.72, "Kbar": [[3.1623, 1.9962]], "Jbar": 7.2950,
            "network_slow_eigenvalues": [0.0, -0.128, -0.195, -0.196, -0.2638],
            "network_slow_poles_Q10": [-3.14, -3.18, -3.17, -3.15, -3.16]},
    "table_1": {"min_learning_time_s": {"full": 18.75, "reduced": 0.75}, "cpu_s": {"full": 72.19, "reduced": 1.34},
                "interval_s": 0.01},
    "7.2": {"K_alpha": [3.139, 3.195, 3.130, 3.187, 3.173], "Kbar_alpha": 3.1623, "exploration_s": 0.2},
    "7.3": {"exploration_s": 0.7, "interval_s": 0.01, "x0": [1.0, 2.0, 1.0, 0.0],
            "network_slow_eigenvalues": [-0.127, -0.191, -0.192, -0.258]},
    "table_2": {"min_learning_time_s": {"full": 18.75, "reduced": 0.75}, "cpu_s": {"full": 298.0, "reduced": 13.82},
                "interval_s": 0.01, "exploration_s": {"full": 20.0, "reduced": 1.0}},
}


#: Section 7.2's per-cluster objective values, published beside the gains: ``Jbar^alpha`` of the decoupled
#: clusters under ``Kbar^alpha = sqrt(10)`` and ``J^alpha`` of the learned gains on the actual network (the initial
#: state is unpublished).
PAPER_7_2_COSTS: dict[str, list[float]] = {
    "Jbar_alpha": [1.317, 0.745, 1.765, 0.8451, 0.5244],
    "J_alpha": [1.308, 0.754, 1.7478, 0.8524, 0.5261],
}
