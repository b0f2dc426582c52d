"""Notebook 4: certificates of a slow gain on the full plant (eps*, the LMI bound, Q-sizing).

A marimo notebook: ``sptoolbox teach 04`` serves it as a web app; ``python 04_certificates.py`` runs it as a
script (``SPTOOLBOX_QUICK=1``: a coarser eps grid in the figure, the same cells).
"""

import marimo

__generated_with = "0.26.0"
app = marimo.App(width="medium", app_title="4. Certificates: eps*, the LMI bound, Q-sizing")


@app.cell
def _():
    import marimo as mo
    import matplotlib

    matplotlib.use("Agg")  # (figures are drawn off screen and shown as images, in the app and as a script)
    import matplotlib.pyplot as plt
    import numpy as np

    from sptoolbox.certify import certify, q_sizing
    from sptoolbox.models import SingularlyPerturbedSystem, load_model
    from sptoolbox.reference import closed_loop, slow_lqr, slow_to_full_gain
    from sptoolbox.report import quick_mode

    quick = quick_mode()
    return (SingularlyPerturbedSystem, certify, closed_loop, load_model, mo, np, plt, q_sizing, quick, slow_lqr,
            slow_to_full_gain)


@app.cell
def _(mo):
    mo.md(r"""
    # 4. Certificates: $\varepsilon^*$, the LMI bound, Q-sizing

    A slow gain is designed at $\varepsilon = 0$ and applied to a plant whose $\varepsilon$ is only known roughly.
    Before it is used it needs a certificate: **for which $\varepsilon$ does $u = -K y$ stabilize the full
    plant?** Two answers:

    * $\varepsilon^*$, exact: the smallest $\varepsilon$ at which a closed-loop eigenvalue crosses the imaginary
      axis (a generalized eigenvalue problem of a matrix pencil);
    * $\bar\varepsilon$, an LMI proof (cvxpy + Clarabel, re-checked): a Lyapunov function valid for every
      $\varepsilon \in (0, \bar\varepsilon]$, which also bounds the cost there. $\bar\varepsilon \le \varepsilon^*$.

    The paper plant is forgiving: $\bar K$ stabilizes it at every $\varepsilon$. The second plant is a small
    weakly separated one ($\dot y = 3y + 2z$, $\varepsilon \dot z = 2y - z + 2u$) where it does not.
    """)
    return


@app.cell
def _(SingularlyPerturbedSystem, load_model, np):
    def _m(v):
        return np.array([[float(v)]])

    paper = load_model("chow-kokotovic")
    plants = {
        "paper plant (Chow-Kokotovic)": (paper.system, paper.design.Q, paper.design.R, paper.design.x0),
        "weakly separated 1 + 1 plant": (
            SingularlyPerturbedSystem(A11=_m(3), A12=_m(2), A21=_m(2), A22=_m(-1), B1=_m(0), B2=_m(2), eps=0.1),
            np.eye(1), np.eye(1), np.array([1.0, 0.0])),
    }
    return paper, plants


@app.cell
def _(mo, plants):
    plant_choice = mo.ui.dropdown(options=list(plants), value="weakly separated 1 + 1 plant", label="plant")
    eps = mo.ui.slider(steps=[0.01, 0.03, 0.1, 0.2, 0.3, 0.4, 0.5, 1.0], value=0.1, label="eps", show_value=True)
    scale = mo.ui.slider(steps=[0.4, 0.5, 0.8, 1.0, 1.5, 2.0, 5.0], value=1.0, label="gain = scale x Kbar",
                         show_value=True)
    mo.hstack([plant_choice, eps, scale], justify="start")
    return eps, plant_choice, scale


@app.cell
def _(certify, eps, plant_choice, plants, scale, slow_lqr):
    system0, Q, R, x0 = plants[plant_choice.value]
    system = system0.with_eps(eps.value)
    Kbar = slow_lqr(system, Q, R).K
    K = scale.value * Kbar
    certificate = certify(system, K, Q=Q, R=R, x0=x0)
    return K, certificate, system


@app.cell
def _(K, certificate, closed_loop, eps, mo, np, plt, quick, slow_to_full_gain, system):
    _grid = np.geomspace(1e-3, 3.0, 60 if quick else 240)
    _KT = slow_to_full_gain(system, K)  # (u = -K y = -K T x)
    _max_re = [float(np.max(np.linalg.eigvals(closed_loop(system.with_eps(e), _KT)).real)) for e in _grid]
    fig, ax = plt.subplots(figsize=(7.5, 3.8))
    ax.semilogx(_grid, _max_re, color="C0", label="max Re eig of the full closed loop")
    ax.axhline(0, color="k", lw=0.8)
    _star = certificate.eps_star
    _bar = certificate.eps_bar_result.value if certificate.eps_bar_result is not None else None
    if np.isfinite(_star) and _star > 0:
        ax.axvline(_star, color="C3", ls="--", label=f"eps* = {_star:.4g}")
    if _bar is not None and np.isfinite(_bar) and _bar <= _grid[-1]:
        ax.axvspan(_grid[0], _bar, color="C2", alpha=0.15, label=f"LMI proof: eps in (0, {_bar:.4g}]")
    ax.axvline(eps.value, color="0.4", ls=":", label=f"this plant's eps = {eps.value:g}")
    ax.set(xlabel="eps'", ylabel="max Re", title="stability of u = -K y on the full plant, against eps'")
    ax.legend(fontsize=8)
    fig.tight_layout()
    mo.vstack([mo.md(f"K = `{np.array2string(K, precision=4)}`"), mo.md("```\n" + str(certificate) + "\n```"),
               fig])
    return (fig,)


@app.cell
def _(mo):
    mo.md(r"""
    ## Q-sizing (Theorem 3)

    The learner's iterates $K_k$ are computed from data of the full plant, so each carries an $O(\varepsilon)$
    error $\Delta K_k$. Theorem 3 sizes the weight $Q = q\,Q_0$ so that every iterate still stabilizes the full
    plant: $q$ large enough for the Lyapunov margin, small enough that $\Delta K_k$ stays within it. Below, on
    the paper plant, the range of $q$ the theorem admits, and the direct check of every iterate.
    """)
    return


@app.cell
def _(mo):
    q_eps = mo.ui.slider(steps=[0.003, 0.01, 0.03, 0.1], value=0.01, label="eps (paper plant)", show_value=True)
    q_eps
    return (q_eps,)


@app.cell
def _(mo, np, paper, plt, q_eps, q_sizing):
    sizing = q_sizing(paper.with_eps(q_eps.value))
    _rows = [r for r in sizing.rows if r.theorem3_margin is not None]
    fig_q, _ax = plt.subplots(figsize=(7.5, 3.4))
    if _rows:
        _q = np.array([r.q for r in _rows])
        _m = np.array([r.theorem3_margin for r in _rows])
        _ax.semilogx(_q, np.sign(_m) * np.log10(1 + np.abs(_m)), "o-", ms=3)
        _ax.axhline(0, color="k", lw=0.8)
        if sizing.q_high is not None:
            _ax.axvline(sizing.q_high, color="C3", ls="--", label=f"q_high = {sizing.q_high:.4g}")
            _ax.legend(fontsize=8)
    _ax.set(xlabel="q (Q = q Q0)", ylabel="sign(m) log10(1 + |m|)", title="Theorem 3 margin m against q")
    fig_q.tight_layout()
    if sizing.q_low is None or sizing.q_high is None:
        _range = "no q of the grid"
    else:
        # q_low at the bottom of the grid means "as small as we looked", not a limit of the theorem
        _edge = (sizing.q_low_evidence or {}).get("at_grid_edge")
        _low = f"{sizing.q_low:.4g} (the smallest q tried; smaller q may work too)" if _edge else f"{sizing.q_low:.4g}"
        _range = f"from {_low} up to {sizing.q_high:.4g}"
    mo.vstack([mo.md(f"Theorem 3 admits q **{_range}** at eps = {q_eps.value:g}."), fig_q])
    return fig_q, sizing


@app.cell
def _(mo):
    mo.md(r"""
    ### Try

    * On the 1 + 1 plant, move $\varepsilon$ past $\varepsilon^* = 1/3$: the verdict turns, and the LMI bound
      stops short of $\varepsilon^*$ by a small margin.
    * Scale the gain on the 1 + 1 plant: does $\varepsilon^*$ grow or shrink? And at 0.4 times $\bar K$?
      (Exercise 4 of the teaching page derives the answer by hand.)
    * On the paper plant, $\varepsilon^* = \infty$: nothing to fear from $\varepsilon$. What does Q-sizing still
      say about large $q$?
    """)
    return


@app.cell
def _(certificate, mo, plant_choice, sizing):
    if mo.app_meta().mode == "script":  # (python FILE: say what was computed)
        print(f"{plant_choice.value}: stable {certificate.stable}, eps* {certificate.eps_star:.4g}; "
              f"Q-sizing q_high {sizing.q_high}")
    return


if __name__ == "__main__":
    app.run()
