"""Tables and matplotlib figures (the only package that imports matplotlib, and only when a figure is drawn)."""

from ._figures import plot_convergence as plot_convergence
from ._observer_figures import plot_output_feedback as plot_output_feedback
from ._observer_figures import plot_state_estimates as plot_state_estimates

__all__ = ["plot_convergence", "plot_output_feedback", "plot_state_estimates"]
