"""Tables and matplotlib figures (the only package that imports matplotlib, and only when a figure is drawn)."""

from ._figures import plot_convergence as plot_convergence
from ._gap_figures import plot_gap_study as plot_gap_study

__all__ = ["plot_convergence", "plot_gap_study"]
