"""Tables, matplotlib figures and the paper reproduction report.

The only package that imports matplotlib, and only when a figure is drawn. The figures of the paper's
Section 7 (and of the scripts in ``examples/``) are the ``figure_*`` functions; ``build_report`` writes the
report of ``sptoolbox reproduce``. The teaching notebooks of ``sptoolbox teach`` are listed by :func:`notebooks`.
"""

from ._atlas_figures import plot_atlas as plot_atlas
from ._figures import plot_convergence as plot_convergence
from ._figures import save_figure as save_figure
from ._gap_figures import plot_gap_study as plot_gap_study
from ._noise_figures import plot_noise_study as plot_noise_study
from ._notebooks import Notebook as Notebook
from ._notebooks import find_notebook as find_notebook
from ._notebooks import notebooks as notebooks
from ._observer_figures import plot_output_feedback as plot_output_feedback
from ._observer_figures import plot_state_estimates as plot_state_estimates
from ._paper_figures import closed_loop_response as closed_loop_response
from ._paper_figures import figure_cluster_convergence as figure_cluster_convergence
from ._paper_figures import figure_eps_stability as figure_eps_stability
from ._paper_figures import figure_network_response as figure_network_response
from ._paper_figures import figure_recorded_data as figure_recorded_data
from ._paper_figures import figure_slow_state as figure_slow_state
from ._paper_figures import network_initial_state as network_initial_state
from ._scripts import quick_mode as quick_mode
from ._scripts import script_arguments as script_arguments
from ._section7_figures import figure_estimates as figure_estimates
from ._section7_figures import figure_full_state_network as figure_full_state_network
from ._section7_figures import figure_network_observer_loop as figure_network_observer_loop
from ._section7_figures import figure_observer_loop as figure_observer_loop

__all__ = [
    "Notebook",
    "closed_loop_response",
    "figure_cluster_convergence",
    "figure_eps_stability",
    "figure_estimates",
    "figure_full_state_network",
    "figure_network_observer_loop",
    "figure_network_response",
    "figure_observer_loop",
    "figure_recorded_data",
    "figure_slow_state",
    "find_notebook",
    "network_initial_state",
    "notebooks",
    "plot_convergence",
    "plot_atlas",
    "plot_gap_study",
    "plot_noise_study",
    "plot_output_feedback",
    "plot_state_estimates",
    "quick_mode",
    "save_figure",
    "script_arguments",
]
