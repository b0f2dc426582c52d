"""Notebook 2: Algorithm 1, the slow-state learner, and where it fails.

A marimo notebook: ``sptoolbox teach 02`` serves it as a web app; ``python 02_algorithm1.py`` runs it as a script
with the default settings (``SPTOOLBOX_QUICK=1`` changes nothing here: one learning run takes well under a second).
"""

import marimo

__generated_with = "0.26.0"
app = marimo.App(width="medium", app_title="2. Algorithm 1: learning the slow gain from data")


@app.cell
def _():
    import marimo as mo
    import matplotlib

    matplotlib.use("Agg")  # (figures are drawn off screen and shown as images, in the app and as a script)
    import matplotlib.pyplot as plt
    import numpy as np

    from sptoolbox.experiment import LearningSettings
    from sptoolbox.models import load_model
    from sptoolbox.study import atlas_floor, classify_run

    return LearningSettings, atlas_floor, classify_run, load_model, mo, np, plt


@app.cell
def _(mo):
    mo.md(r"""
    # 2. Algorithm 1: learning the slow gain from data

    The learner never sees the model. It drives the plant with $u = -K_0 y + e(t)$, where $e$ is a sum of
    sinusoids (the *exploration*), records the slow state $y$ and the input over a number of intervals, drops the
    first part of the record (the *discard*: the fast states' boundary layer), and runs the Kleinman iteration
    $P_k, K_k$ on those data alone. If the exploration stays well below the fast modes and the record is long
    enough, $K_k$ converges to the ideal slow gain $\bar K$, up to an $O(\varepsilon)$ floor.

    Every run below is classified as the failure-mode atlas does (`sptoolbox atlas`): **accurate** (within the
    $O(\varepsilon)$ floor of $\bar K$), **biased** (learned and stabilizing, but further off), **rank_deficient**
    (the data do not determine the unknowns), **not_converged** (the iteration broke down) or **destabilizing**
    (the learned gain does not stabilize the full plant).
    """)
    return


@app.cell
def _(mo):
    eps = mo.ui.slider(steps=[0.001, 0.003, 0.01, 0.03, 0.1, 0.2], value=0.01, label="eps", show_value=True)
    # The learner's default band on this plant ends at 2.325 rad/s (0.05 of the fast bandwidth at eps = 0.01)
    band_top = mo.ui.slider(steps=[0.5, 1.0, 2.325, 5.0, 10.0, 20.0, 50.0, 100.0], value=2.325,
                            label="band top [rad/s]", show_value=True)
    intervals = mo.ui.slider(steps=[20, 50, 100, 200, 500, 1000, 2000, 4000], value=2000,
                             label="record length (intervals of 0.01 s)", show_value=True)
    discard = mo.ui.dropdown(options=["auto", "0", "0.05", "0.2", "0.5"], value="auto", label="discard [s]")
    seed = mo.ui.slider(0, 19, value=0, label="exploration seed", show_value=True)
    mo.vstack([mo.hstack([eps, band_top], justify="start"), mo.hstack([intervals, discard, seed], justify="start")])
    return band_top, discard, eps, intervals, seed


@app.cell
def _(LearningSettings, atlas_floor, band_top, classify_run, discard, eps, intervals, load_model, seed):
    plant = load_model("chow-kokotovic").with_eps(eps.value)
    s = plant.system
    floor = atlas_floor(plant)
    Kbar = floor.Kbar
    top = float(band_top.value)
    settings = LearningSettings(n_intervals=intervals.value, band=(top / 10, top), seed=int(seed.value),
                                discard=None if discard.value == "auto" else float(discard.value),
                                uncertainty_blocks=None)
    outcome = classify_run(plant, settings, Kbar=Kbar, tolerance=floor.tolerance)
    run = outcome["run"]
    return Kbar, floor, outcome, run, s, top


@app.cell
def _(Kbar, floor, mo, np, outcome, run, s, top):
    _colour = {"accurate": "#1a7f37", "biased": "#b08800"}.get(outcome["class"], "#cf222e")
    _head = (f"<span style='color:{_colour}; font-weight:bold'>{outcome['class']}</span>"
             f" &nbsp; band {top / 10:.3g} to {top:.3g} rad/s, top {top / s.fast_bandwidth:.3g} x the fast "
             f"bandwidth {s.fast_bandwidth:.3g} rad/s")
    if run is None:
        _body = f"Nothing learned: {outcome['error']}"
    else:
        _K = np.asarray(run.learner.K_)
        _body = (f"learned K = `{np.array2string(_K, precision=4)}` &nbsp; Kbar = "
                 f"`{np.array2string(Kbar, precision=4)}`<br>"
                 f"||K - Kbar|| / ||Kbar|| = **{outcome['K_rel']:.3%}** (floor {floor.tolerance:.3%}); "
                 f"{run.learner.n_iter_} iterations; discard {run.discard:.3g} s; stabilizes the full plant: "
                 f"{'yes' if run.stable else 'no'}; J on the full plant {run.J_on_full:.4g}")
    gain_text = mo.md(f"{_head}<br>{_body}")
    return (gain_text,)


@app.cell
def _(Kbar, gain_text, mo, np, plt, run, s):
    fig, ax = plt.subplots(1, 3, figsize=(13, 3.5))
    if run is None:
        for _a in ax:
            _a.text(0.5, 0.5, "no gain learned", ha="center", va="center", transform=_a.transAxes)
    else:
        _hist = run.learner.history_
        _k = np.arange(len(_hist))
        _Ks = np.array([np.ravel(h.K) for h in _hist])
        _Ps = np.array([np.ravel(h.P) for h in _hist])
        for _j in range(_Ks.shape[1]):
            ax[0].plot(_k, _Ks[:, _j], "o-", ms=3, label=f"K[{_j}]")
            ax[0].axhline(np.ravel(Kbar)[_j], color="k", ls=":", lw=1)
        ax[0].set(title="K_k (dotted: Kbar)", xlabel="iteration k")
        ax[0].legend(fontsize=8)
        for _j in range(_Ps.shape[1]):
            ax[1].plot(_k, _Ps[:, _j], "o-", ms=3)
        ax[1].set(title="entries of P_k (symmetric)", xlabel="iteration k")
        _tr = run.trajectory
        ax[2].plot(_tr.t, _tr.x[:, : s.n_slow], lw=0.8)
        ax[2].axvspan(0, run.discard, color="0.85", label="discarded")
        ax[2].set(title="the record: slow states y(t)", xlabel="t [s]")
        ax[2].legend(fontsize=8, loc="upper right")
    fig.tight_layout()
    # The verdict and its figure in one output, so that they change together
    mo.vstack([gain_text, fig])
    return (fig,)


@app.cell
def _(mo):
    mo.md(r"""
    ### Try

    * **Band bias.** At $\varepsilon = 0.01$ raise the band top to 10, 20, 50 rad/s: the exploration reaches
      towards the fast modes (46.5 rad/s), the slow state no longer follows the slow model, and the learned gain
      is *biased*: about 1 %, 9 %, 17 % from $\bar K$.
    * **The bias is $O(\varepsilon\omega)$.** Keep the band top at 20 rad/s and set $\varepsilon = 0.001$: the
      fast modes move ten times further away and the bias drops to a quarter of a per cent. At
      $\varepsilon = 0.1$ a top of 10 rad/s already breaks the iteration (*not_converged*).
    * **Too short a record.** At 200 intervals (2 s) or fewer the record is shorter than the slowest exploration
      period: biased, about 6.5 %. At 500 the gain is accurate again.
    * **The boundary layer.** At 100 intervals set the discard to 0: the fast transient at the start stays in the
      data, and the learned gain is 144 % off and *destabilizes* the full plant.
    * **Seeds.** At $\varepsilon = 0.1$ try seeds 0-19: 19 are accurate, one is not.
    * **The floor moves with $\varepsilon$.** "Accurate" means within twice this plant's $O(\varepsilon)$ gap
      between $K(\varepsilon)$ and $\bar K$: 0.9 % at $\varepsilon = 0.01$, 35 % at 0.2. A run 5 % off is
      accurate at 0.2 and biased at 0.01: the question is whether the data beat the model's own error.
    """)
    return


@app.cell
def _(mo, outcome, top):
    if mo.app_meta().mode == "script":  # (python FILE: say what was computed)
        _rel = "" if outcome.get("K_rel") is None else f", {outcome['K_rel']:.3%} from Kbar"
        print(f"band top {top:g} rad/s: {outcome['class']}{_rel}"
              + (f" ({outcome['error']})" if outcome.get("error") else ""))
    return


if __name__ == "__main__":
    app.run()
