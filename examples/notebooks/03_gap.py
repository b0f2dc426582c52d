"""Notebook 3: the O(eps) gap and its slope (Theorem 2).

A marimo notebook: ``sptoolbox teach 03`` serves it as a web app; ``python 03_gap.py`` runs it as a script
(``SPTOOLBOX_QUICK=1``: fewer eps values and one seed, the same cells).
"""

import marimo

__generated_with = "0.26.0"
app = marimo.App(width="medium", app_title="3. The O(eps) gap and its slope")


@app.cell
def _():
    import marimo as mo
    import matplotlib

    matplotlib.use("Agg")  # (figures are drawn off screen and shown as images, in the app and as a script)
    import matplotlib.pyplot as plt
    import numpy as np

    from sptoolbox.models import load_model
    from sptoolbox.report import quick_mode
    from sptoolbox.study import eps_sweep

    quick = quick_mode()
    return eps_sweep, load_model, mo, np, plt, quick


@app.cell
def _(mo):
    mo.md(r"""
    # 3. The $O(\varepsilon)$ gap and its slope

    The slow design gives up something: $\bar K$ is optimal for the reduced model, not for the plant. Theorem 2
    says how much: the learned gain is $O(\varepsilon)$ from $\bar K$, and its cost on the full plant is
    $O(\varepsilon)$ above $\bar J$. On a log-log plot an $O(\varepsilon)$ quantity is a line of slope 1.

    The study below learns the slow gain from data at each $\varepsilon$ (one run per seed), and beside it computes
    the model-based gaps: the exact slow-model gain $K(\varepsilon)$ against $\bar K$, the cost of $\bar K$ on the
    full plant against $\bar J$, and the Chow-Kokotovic composite controller's cost against the full optimum,
    which is $O(\varepsilon^2)$: slope 2.
    """)
    return


@app.cell
def _(mo, quick):
    eps_min = mo.ui.slider(steps=[0.0001, 0.0002, 0.0005, 0.001, 0.002], value=0.0001, label="smallest eps",
                           show_value=True)
    eps_max = mo.ui.slider(steps=[0.005, 0.01, 0.02, 0.05, 0.1, 0.2], value=0.01, label="largest eps",
                           show_value=True)
    points = mo.ui.slider(3, 9, value=4 if quick else 5, label="eps values", show_value=True)
    seeds = mo.ui.slider(1, 5, value=1 if quick else 2, label="seeds per eps", show_value=True)
    mo.hstack([eps_min, eps_max, points, seeds], justify="start")
    return eps_max, eps_min, points, seeds


@app.cell
def _(eps_max, eps_min, eps_sweep, load_model, np, points, seeds):
    eps_values = [float(e) for e in np.geomspace(eps_min.value, eps_max.value, points.value)]
    result = eps_sweep(load_model("chow-kokotovic"), eps_values, seeds=seeds.value)
    return eps_values, result


@app.cell
def _(mo, np, plt, result):
    _curves = {
        "K_learned": ("K_learned_gap", "||K_learned - Kbar||", "o"),
        "K_exact_slow": ("K_exact_slow_gap", "||K(eps) - Kbar||", "s"),
        "J_slow_on_full": ("J_slow_on_full_gap", "J(Kbar on the full plant) - Jbar", "^"),
        "J_composite": ("J_composite_gap", "J(composite) - J_full_opt", "v"),
    }
    _ok = [r for r in result.rows if r["status"] == "ok"]
    fig, ax = plt.subplots(figsize=(7.5, 4.5))
    for _i, (_name, (_col, _label, _marker)) in enumerate(_curves.items()):
        _pts = [(r["eps"], r[_col]) for r in _ok if r[_col] is not None and r[_col] > 0]
        if not _pts:
            continue
        _e, _v = np.array(_pts).T
        _slope = result.slopes.get(_name)
        _fitted = _slope is not None and _slope.slope is not None
        _text = f"  (slope {_slope.slope:.2f})" if _fitted else ""
        ax.loglog(_e, _v, _marker, color=f"C{_i}", label=_label + _text, alpha=0.8)
        if _fitted:  # the fitted line log y = a + p log eps
            _x = np.geomspace(_e.min(), _e.max(), 2)
            ax.loglog(_x, np.exp(_slope.intercept) * _x**_slope.slope, "-", color=f"C{_i}", lw=0.8)
    ax.set(xlabel="eps", ylabel="gap", title="O(eps) gaps on the paper plant")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=8)
    fig.tight_layout()
    _table = "\n".join(
        f"| {name} | {s.slope:.3f} | [{s.ci_low:.3f}, {s.ci_high:.3f}] | {s.n} |"
        for name, s in result.slopes.items() if s.slope is not None and s.ci_low is not None)
    mo.vstack([
        fig,
        mo.md("| gap | slope | 95 % interval | points |\n| --- | --- | --- | --- |\n" + _table),
        mo.md(f"{len(_ok)} of {len(result.rows)} runs learned; {result.seconds:.1f} s."),
    ])
    return (fig,)


@app.cell
def _(mo):
    mo.md(r"""
    ### Try

    * The rates are statements about small $\varepsilon$. At the defaults ($10^{-4}$ to $10^{-2}$) the slopes are
      close to 1, and the composite controller's close to 2. Push the largest $\varepsilon$ to 0.1: the points
      bend away from their lines, the composite slope drops to about 1.6 and its interval widens.
    * Add seeds: the learned gain's points scatter around their line; the scatter is the data's, the slope the
      theorem's.
    * Why is the composite controller's slope 2? Its fast correction removes the $O(\varepsilon)$ term of the
      cost.
    """)
    return


@app.cell
def _(mo, result):
    if mo.app_meta().mode == "script":  # (python FILE: say what was computed)
        print("slopes: " + ", ".join(f"{k} {v.slope:.3f}" for k, v in result.slopes.items() if v.slope is not None))
    return


if __name__ == "__main__":
    app.run()
