"""Notebook 1: the two time scales and the reduced model.

A marimo notebook: ``sptoolbox teach 01`` serves it as a web app; ``python 01_time_scales.py`` runs it as a script
(``SPTOOLBOX_QUICK=1``: a shorter simulation, the same cells).
"""

import marimo

__generated_with = "0.26.0"
app = marimo.App(width="medium", app_title="1. Two time scales and the reduced model")


@app.cell
def _():
    import marimo as mo
    import matplotlib

    matplotlib.use("Agg")  # (figures are drawn off screen and shown as images, in the app and as a script)
    import matplotlib.pyplot as plt
    import numpy as np

    from sptoolbox.models import load_model
    from sptoolbox.reference import slow_lqr
    from sptoolbox.report import closed_loop_response, quick_mode

    quick = quick_mode()
    return closed_loop_response, load_model, mo, np, plt, quick, slow_lqr


@app.cell
def _(mo):
    mo.md(r"""
    # 1. Two time scales and the reduced model

    The paper's plant (Chow and Kokotovic's example) has two slow states $y$ and two fast states $z$:

    $$\dot y = A_{11} y + A_{12} z + B_1 u, \qquad \varepsilon \dot z = A_{21} y + A_{22} z + B_2 u .$$

    As $\varepsilon \to 0$ the fast states settle onto the *quasi-steady state*
    $\bar z = -A_{22}^{-1}(A_{21} y + B_2 u)$ within a boundary layer of width $O(\varepsilon)$, and the slow
    states follow the *reduced model* $\dot y_s = A_s y_s + B_s u$. The controller of this course, the slow gain
    $\bar K$, is designed on that reduced model and applied to the real plant as $u = -\bar K y$.

    Move $\varepsilon$ and watch three things: the fast eigenvalues run off to the left like $1/\varepsilon$, the
    boundary layer narrows, and the slow state of the full plant approaches the reduced model's.
    """)
    return


@app.cell
def _(mo):
    eps = mo.ui.slider(steps=[0.001, 0.002, 0.005, 0.01, 0.02, 0.05, 0.1, 0.2, 0.3], value=0.01,
                       label="eps (time-scale ratio)", show_value=True)
    eps
    return (eps,)


@app.cell
def _(eps, load_model, np, slow_lqr):
    plant = load_model("chow-kokotovic").with_eps(eps.value)
    s, d = plant.system, plant.design
    Kbar = slow_lqr(s, d.Q, d.R).K
    # Eigenvalues of the full plant under u = -Kbar y, and of the two reduced subsystems
    A_cl = s.full().A - s.full().B @ Kbar @ s.T
    eig_full = np.linalg.eigvals(A_cl)
    slow_model = s.slow()
    eig_slow = np.linalg.eigvals(slow_model.A - slow_model.B @ Kbar)
    eig_fast = np.linalg.eigvals(s.A22) / s.eps
    return Kbar, d, eig_fast, eig_full, eig_slow, plant, s, slow_model


@app.cell
def _(Kbar, closed_loop_response, d, np, quick, s, slow_model):
    t_end = 3.0 if quick else 6.0
    full = closed_loop_response(s, Kbar, d.x0, t_end=t_end, measure="slow", dt=min(1e-3, s.eps / 10))
    reduced = closed_loop_response(slow_model, Kbar, s.T @ d.x0, t_end=t_end, dt=min(1e-3, s.eps / 10))
    y = full.x[:, : s.n_slow]
    z = full.x[:, s.n_slow:]
    # The quasi-steady state the fast states are attracted to: z_bar = -A22^-1 (A21 y + B2 u)
    z_bar = -np.linalg.solve(s.A22, (s.A21 @ y.T + s.B2 @ full.u.T)).T
    slow_gap = float(np.max(np.abs(y - reduced.x)))
    return full, reduced, slow_gap, y, z, z_bar


@app.cell
def _(eig_fast, eig_full, eig_slow, eps, full, mo, np, plt, reduced, s, slow_gap, y, z, z_bar):
    fig, ax = plt.subplots(1, 3, figsize=(13, 3.6))
    for i in range(s.n_slow):
        ax[0].plot(full.t, y[:, i], label=f"y{i + 1}, full plant")
        ax[0].plot(reduced.t, reduced.x[:, i], "--", color="k", lw=1, label="reduced model" if i == 0 else None)
    ax[0].set(title="slow states", xlabel="t [s]")
    ax[0].legend(fontsize=8)
    window = full.t <= max(20 * s.eps, 0.05)
    for i in range(s.n_fast):
        ax[1].plot(full.t[window], z[window, i], label=f"z{i + 1}")
        ax[1].plot(full.t[window], z_bar[window, i], ":", color="k", lw=1,
                   label="quasi-steady state" if i == 0 else None)
    ax[1].axvspan(0, 3 * s.eps, color="0.9")
    ax[1].set(title=f"fast states: the boundary layer (shaded: 3 eps = {3 * s.eps:.3g} s)", xlabel="t [s]")
    ax[1].legend(fontsize=8)
    ax[2].scatter(eig_full.real, eig_full.imag, label="full plant, u = -Kbar y", zorder=3)
    ax[2].scatter(eig_slow.real, eig_slow.imag, marker="x", color="k", label="reduced slow loop", zorder=4)
    ax[2].scatter(eig_fast.real, eig_fast.imag, marker="+", s=80, color="C3", label="A22 / eps", zorder=4)
    ax[2].set_xscale("symlog", linthresh=1.0)
    ax[2].set(title="eigenvalues", xlabel="Re (symlog)", ylabel="Im")
    ax[2].legend(fontsize=8)
    fig.tight_layout()
    mo.vstack([
        mo.md(f"**eps = {eps.value:g}**: fast bandwidth {s.fast_bandwidth:.3g} rad/s; slowest fast eigenvalue "
              f"{np.max(eig_fast.real):.3g}; largest gap between the full plant's slow states and the reduced "
              f"model's, max |y - y_s| = **{slow_gap:.3g}** (it shrinks like eps)."),
        fig,
    ])
    return (fig,)


@app.cell
def _(mo):
    mo.md(r"""
    ### Try

    * Halve $\varepsilon$ a few times: does $\max|y - y_s|$ halve too? (Theorem 1: the gap is $O(\varepsilon)$.)
    * At $\varepsilon = 0.3$ the fast eigenvalues are no longer far from the slow ones: the reduced model is a
      poor description and the slow design starts to lose its guarantees (notebook 4 measures where).
    """)
    return


@app.cell
def _(eps, mo, s, slow_gap):
    if mo.app_meta().mode == "script":  # (python FILE: say what was computed)
        print(f"eps = {eps.value:g}: fast bandwidth {s.fast_bandwidth:.3g} rad/s, max |y - y_s| = {slow_gap:.3g}")
    return


if __name__ == "__main__":
    app.run()
