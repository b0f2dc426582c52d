"""Notebook 5: clustered networks, the centralized reduced design and the cluster-wise decentralized one.

A marimo notebook: ``sptoolbox teach 05`` serves it as a web app; ``python 05_networks.py`` runs it as a script
(``SPTOOLBOX_QUICK=1``: a shorter response in the figure, the same cells).
"""

import marimo

__generated_with = "0.26.0"
app = marimo.App(width="medium", app_title="5. Clustered networks: central and decentralized learning")


@app.cell
def _():
    import tempfile
    from pathlib import Path

    import marimo as mo
    import matplotlib

    matplotlib.use("Agg")  # (figures are drawn off screen and shown as images, in the app and as a script)
    import numpy as np

    from sptoolbox.errors import SptoolboxError
    from sptoolbox.experiment import LearningSettings, run_network_learning
    from sptoolbox.models import load_model
    from sptoolbox.report import figure_network_response, quick_mode

    quick = quick_mode()
    return (LearningSettings, Path, SptoolboxError, figure_network_response, load_model, mo, np, quick,
            run_network_learning, tempfile)


@app.cell
def _(mo):
    mo.md(r"""
    # 5. Clustered networks

    The paper's 25-agent network has five clusters (coherent areas, in a power grid): agents are tightly coupled
    inside a cluster and weakly, by $\varepsilon$, between clusters. After a fast transient the agents of a
    cluster move together, so the slow state is one average per cluster: **5 numbers instead of 25**.

    * The **centralized reduced** learner (`central`) learns one $5 \times 5$ gain on the cluster averages:
      40 unknowns instead of the full design's 950.
    * The **decentralized** learner (`decentral`, Algorithm 3) runs one scalar Kleinman iteration per cluster on
      that cluster's own average: a block-diagonal gain, no communication between areas.

    Both are judged on the whole 25-agent network, each against the model-based gain of its own structure: the
    aggregate slow model's $\bar K$ for `central`, each cluster's decoupled $\bar K^\alpha$ for `decentral`
    (whose data carry the coupling the decoupled design leaves out: an $O(\varepsilon)$ difference).
    """)
    return


@app.cell
def _(mo):
    learner = mo.ui.dropdown(options=["central", "decentral"], value="decentral", label="learner")
    coupling = mo.ui.slider(steps=[0.01, 0.02, 0.048, 0.1, 0.2, 0.4], value=0.048,
                            label="inter-cluster coupling eps", show_value=True)
    intervals = mo.ui.slider(steps=[50, 100, 200, 500, 1000, 2000], value=2000,
                             label="record length (intervals)", show_value=True)
    mo.hstack([learner, coupling, intervals], justify="start")
    return coupling, intervals, learner


@app.cell
def _(LearningSettings, SptoolboxError, coupling, intervals, learner, load_model, run_network_learning):
    plant = load_model("network25").with_eps(coupling.value)
    try:
        run, failure = run_network_learning(plant, learner.value, LearningSettings(
            n_intervals=intervals.value, uncertainty_blocks=None)), None
    except SptoolboxError as exc:  # (a failed run is a result to show: the rank condition, an indefinite P_0)
        run, failure = None, f"{type(exc).__name__}: {str(exc).splitlines()[0]}"
    return failure, plant, run


@app.cell
def _(failure, learner, mo, np, run):
    if run is None:
        summary = mo.md(f"<span style='color:#cf222e; font-weight:bold'>nothing learned</span> "
                        f"({learner.value}): {failure}")
        mo.stop(True, summary)
    _K = np.asarray(run.learner.K_)
    _ref = np.asarray(run.reference_K)
    if learner.value == "decentral":
        _rows = "\n".join(f"| {a + 1} | {_K[a, a]:.4f} | {_ref[a, a]:.4f} |" for a in range(_K.shape[0]))
        _table = "| cluster | learned K^a | reference |\n| --- | --- | --- |\n" + _rows
    else:
        _table = (f"learned 5 x 5 gain, diagonal `{np.array2string(np.diag(_K), precision=4)}`; reference "
                  f"diagonal `{np.array2string(np.diag(_ref), precision=4)}`")
    summary = mo.md(
        f"**{learner.value}**: ||K - K_ref|| / ||K_ref|| = **{run.K_rel_gap:.3%}**; stabilizes the 25-agent "
        f"network: {'yes' if run.stable else 'no'}; J on the network {run.J_on_full:.4g} against the "
        f"reference's {run.J_reference:.4g}.\n\n" + _table)
    summary
    return (summary,)


@app.cell
def _(Path, figure_network_response, mo, quick, run, tempfile):
    mo.stop(run is None)
    with tempfile.TemporaryDirectory() as _tmp:
        _path = figure_network_response([run], Path(_tmp) / "response.png", labels=[run.learner_kind],
                                        t_end=1.5 if quick else 2.5)
        figure = mo.image(src=Path(_path).read_bytes())
    figure
    return (figure,)


@app.cell
def _(mo):
    mo.md(r"""
    ### Try

    * Raise the coupling: the clusters are no longer weakly coupled, and the decentralized design, which ignores
      the coupling, loses more against the reference than the centralized one.
    * Shorten the record: how few intervals does each learner need? (Count the unknowns: the decentralized
      learner has 2 per cluster, the centralized one 40; below 500 intervals the centralized data fail the rank
      condition.)
    * Raise the coupling to 0.4 with the full record: the decentralized iteration breaks down in one cluster (an
      indefinite $P_0$). With 1,000 intervals it learns, but a third away from the decoupled gain: the coupling it
      leaves out is no longer small.
    """)
    return


@app.cell
def _(failure, learner, mo, run):
    if mo.app_meta().mode == "script":  # (python FILE: say what was computed)
        print(f"{learner.value}: " + (f"nothing learned ({failure})" if run is None else
                                      f"{run.K_rel_gap:.3%} from its reference, stable {run.stable}"))
    return


if __name__ == "__main__":
    app.run()
