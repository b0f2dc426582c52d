"""Figures of the paper's Figs. 8-14 (sptoolbox.report._section7_figures) and the reference lines of Figs. 2, 6, 9:
what each draws, the failure mark, and the error panels' log axes."""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np
import pytest

pytest.importorskip("matplotlib")

from sptoolbox.report import _figures, _paper_figures, _section7_figures  # noqa: E402


@pytest.fixture
def captured(monkeypatch):
    """The figure each function would save (not closed), with the path it returns."""
    figs = []

    def keep(fig, path, **kw):
        figs.append(fig)
        return str(path)

    for module in (_figures, _paper_figures, _section7_figures):
        monkeypatch.setattr(module, "save_figure", keep)
    return figs


def test_estimates_have_an_error_panel_per_map_and_a_log_axis_above_exact_zeros(captured, tmp_path):
    t = np.linspace(0, 2, 201)
    x = np.column_stack([np.sin(t), np.cos(t), t])
    x_hat = x + 1e-3 * np.column_stack([np.ones_like(t)] * 3)
    x_hat[0] = x[0]  # an exact estimate at t = 0: an error of 0 must not drag the axis to 1e-12
    path = _section7_figures.figure_estimates(t, x, x_hat, tmp_path / "e.png",
                                              maps=[(np.eye(3)[:2], "slow", "y"), (np.eye(3)[2:], "fast", "z")],
                                              discard=0.3)
    assert path == str(tmp_path / "e.png")
    fig = captured[-1]
    axes = fig.axes
    assert len(axes) == 4 and [a.get_yscale() for a in axes] == ["linear", "log", "linear", "log"]
    assert axes[1].get_ylim()[0] == pytest.approx(1e-4)  # one decade below the 1 % percentile of 1e-3
    assert len(axes[0].get_lines()) == 4  # two coordinates, actual and estimate
    assert fig._suptitle is None  # no failure, no mark


def test_a_failed_design_is_marked_in_the_figure(captured, tmp_path):
    t = np.linspace(0, 1, 11)
    x = np.column_stack([1 + t, 2 - t])
    _section7_figures.figure_estimates(t, x, 0.9 * x, tmp_path / "f.png", maps=[(np.eye(2), "agents", "x")],
                                       failure="Learning FAILED (P_0 indefinite)")
    assert captured[-1]._suptitle.get_text() == "Learning FAILED (P_0 indefinite)"


def test_convergence_draws_pbar_and_kbar(captured, tmp_path):
    hist = [SimpleNamespace(P=np.eye(2) * (3 - k), K=np.array([[1.0 + k, 2.0]])) for k in range(3)]
    _figures.plot_convergence(hist, tmp_path / "c.png", reference_K=np.array([[3.0, 2.0]]),
                              reference_P=np.eye(2), reference_P_label="Pbar")
    ax_p, ax_k = captured[-1].axes
    dashed_p = [ln for ln in ax_p.get_lines() if ln.get_linestyle() == "--"]
    # one dashed line per upper-triangle entry of P (3) and the legend entry
    assert len(dashed_p) == 4 and sorted(ln.get_ydata()[0] for ln in dashed_p[:3]) == [0.0, 1.0, 1.0]
    assert "Pbar (dashed)" in [t.get_text() for t in ax_p.get_legend().get_texts()]


def test_cluster_convergence_draws_the_best_block_diagonal_gain(captured, tmp_path):
    hist = [[SimpleNamespace(P=np.array([[2.0]]), K=np.array([[3.0 + a / 10]]))] for a in range(2)]
    run = SimpleNamespace(learner=SimpleNamespace(history_=hist))
    _paper_figures.figure_cluster_convergence(run, tmp_path / "k.png", reference=np.sqrt(10), structured=[3.0, 3.1])
    ax_k = captured[-1].axes[1]
    dotted = [ln.get_ydata()[0] for ln in ax_k.get_lines() if ln.get_linestyle() == ":" and len(ln.get_ydata())]
    assert dotted == [3.0, 3.1]
