"""Tables and matplotlib figures (the only package that imports matplotlib, and only when a figure is drawn)."""

from ._figures import plot_convergence as plot_convergence

__all__ = ["plot_convergence"]
