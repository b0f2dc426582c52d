"""Wide-area control from an ANDES case (docs/power.md): Kundur's two areas, then NPCC's 48 machines.

Needs the power extra (``pip install 'sptoolbox[power]'``). For each case: import it with ANDES (classical
machines, coherent areas, centre-of-inertia slow states), learn the reduced gain from data with the defaults,
and compare the inter-area oscillation before and after. Writes into the folder OUT (default ./power_grid):

* ``kundur.json``, ``npcc.json``, ``npcc_r001.json`` (input weight R = 0.01 I): the model files, as
  ``sptoolbox import-andes`` writes them;
* ``kundur_oscillation.png``: the areas' angle difference and the area inputs after an inter-area disturbance,
  open loop, under the initial gain K0 and under the learned gain; beside it the slow modes in the complex plane;
* ``npcc_areas.png``: NPCC's inter-area mode shape per machine, coloured by the area coherency put it in, and the
  same disturbance test on NPCC, with the gain learned under R = I and under R = 0.01 I.

    python examples/power_grid.py [OUT] [--force]       (SPTOOLBOX_QUICK=1: the same with a shorter horizon)
"""

from __future__ import annotations

import json
import sys
import warnings

import numpy as np
import scipy.linalg as sla

from sptoolbox.errors import MissingExtraError
from sptoolbox.experiment import run_learning
from sptoolbox.models import load_model
from sptoolbox.report import save_figure, script_arguments
from sptoolbox.report._figures import _pyplot  # the report package's matplotlib (Agg), as the other examples use

#: NPCC's slowest swing modes are weakly separated from the next (ratio 1.4): the split is accepted from 1.3.
NPCC_MIN_GAP = 1.3


def import_case(case, path, **kwargs):
    """``sptoolbox import-andes CASE --out PATH``, in Python: the plant, and the model file read back."""
    from sptoolbox.power import from_andes

    plant = from_andes(case, **kwargs)
    path.write_text(json.dumps(plant.to_dict(), indent=1) + "\n")
    return plant, load_model(str(path))


def damping_ratio(z):
    return float(-z.real / abs(z))


def mode_shape(plant):
    """The open loop's inter-area eigenvector."""
    lam, V = np.linalg.eig(plant.A)
    return V[:, int(np.argmin(np.abs(lam - plant.inter_area_mode())))]


def disturbance(plant):
    """A state along the open loop's inter-area mode, scaled to 10 degrees between the first two areas' angles."""
    x0 = np.real(mode_shape(plant))
    y = plant.T @ x0
    return x0 * (np.deg2rad(10.0) / (y[0] - y[2]))


def response(A, x0, t):
    """``x(t) = expm(A t) x0`` on the grid ``t`` (exact for the linear model), shape (len(t), n)."""
    step = sla.expm(A * (t[1] - t[0]))
    out = np.empty((t.size, x0.size))
    out[0] = x0
    for k in range(1, t.size):
        out[k] = step @ out[k - 1]
    return out


def loops(plant, K):
    return {"open loop": (plant.A, None), "initial gain $K_0$": (plant.closed_loop(plant.K0), plant.K0),
            "learned $K$": (plant.closed_loop(K), K)}


def figure_kundur(plant, K, path, horizon):
    plt = _pyplot()
    t = np.linspace(0.0, horizon, int(horizon * 50) + 1)
    x0 = disturbance(plant)
    fig, (ax, bx, cx) = plt.subplots(1, 3, figsize=(15, 4.6), constrained_layout=True)
    styles = {"open loop": dict(color="0.4", ls="--"), "initial gain $K_0$": dict(color="tab:orange"),
              "learned $K$": dict(color="tab:blue", lw=2)}
    for label, (Acl, gain) in loops(plant, K).items():
        x = response(Acl, x0, t)
        y = x @ plant.T.T
        z = plant.inter_area_mode(gain)
        ax.plot(t, np.rad2deg(y[:, 0] - y[:, 2]), label=f"{label}: inter-area damping ratio {damping_ratio(z):.3f}",
                **styles[label])
        if gain is not None:
            u = -(y @ np.asarray(gain).T) * 100.0  # per unit on 100 MVA -> MW
            bx.plot(t, u[:, 0], **styles[label], label=f"{label}: area 1")
            bx.plot(t, u[:, 1], **{**styles[label], "ls": ":"}, label=f"{label}: area 2")
        lam = np.linalg.eigvals(Acl)
        keep = np.abs(lam) < 12
        keep &= lam.imag >= -1e-9  # the upper half-plane: each oscillatory pair once
        cx.plot(lam[keep].real, lam[keep].imag, "o" if gain is not None else "x", ms=6, ls="none",
                color=styles[label]["color"], label=label)
    ax.set_xlabel("time (s)")
    ax.set_ylabel(r"$\delta_{coi,1} - \delta_{coi,2}$ (degrees)")
    ax.set_title(f"{plant.name}: inter-area swing after a 10 degree disturbance")
    ax.legend(fontsize="small", loc="upper right")
    bx.set_xlabel("time (s)")
    bx.set_ylabel("area input (MW)")
    bx.set_title("the areas' inputs, back-projected to their machines by inertia")
    bx.legend(fontsize="x-small", ncol=2)
    for zeta in (0.05, 0.1, 0.2):
        w = np.linspace(0, 11, 2)
        cx.plot(-zeta * w / np.sqrt(1 - zeta**2), w, color="0.8", lw=0.8)
        cx.annotate(f"$\\zeta$ = {zeta:g}", (-zeta * 10 / np.sqrt(1 - zeta**2), 10), fontsize="x-small", color="0.5")
    cx.axvline(0, color="0.5", lw=0.8)
    cx.set_ylim(-0.3, 11)
    cx.set_xlim(-2.5, 0.2)
    cx.set_xlabel(r"Re $\lambda$ (1/s)")
    cx.set_ylabel(r"Im $\lambda$ (rad/s)")
    cx.set_title("modes under 12 rad/s (upper half-plane)")
    cx.legend(fontsize="small", loc="lower left")
    for a in (ax, bx, cx):
        a.grid(True, alpha=0.3)
    return save_figure(fig, path)


def figure_npcc(plant, K, path, horizon, cheap=None):
    plt = _pyplot()
    v = mode_shape(plant)
    n = plant.network.n_machines
    shape = np.real(v[plant.delta_index])  # the angles' part of the mode
    shape = shape / np.max(np.abs(shape))
    labels = np.empty(n, dtype=int)
    for a, members in enumerate(plant.area_machines):
        labels[list(members)] = a
    fig, (ax, bx) = plt.subplots(1, 2, figsize=(13, 4.6), constrained_layout=True)
    colors = ("tab:blue", "tab:red", "tab:green", "tab:purple", "tab:olive", "tab:cyan")
    for a in range(plant.n_areas):
        idx = np.flatnonzero(labels == a)
        ax.bar(idx, shape[idx], color=colors[a % len(colors)],
               label=f"area {a + 1}: {idx.size} machines, inertia {plant.M[idx].sum():.0f} s")
    ax.axhline(0, color="0.5", lw=0.8)
    ax.set_xlabel("machine (ANDES order)")
    ax.set_ylabel("angle part of the slowest inter-area mode (normalized)")
    ax.set_title(f"NPCC: the areas of slow coherency swing against each other ({n} machines)")
    ax.legend(fontsize="small")
    t = np.linspace(0.0, horizon, int(horizon * 20) + 1)
    x0 = disturbance(plant)
    # The open loop drawn last and dashed on top: with R = I the learned gain barely moves NPCC's inter-area mode.
    for label, (Acl, gain), style in zip(loops(plant, K), loops(plant, K).values(),
                                      (dict(color="0.2", ls="--", lw=1.5, zorder=3), dict(color="tab:orange"),
                                       dict(color="tab:blue", lw=3, alpha=0.7)), strict=True):
        y = response(Acl, x0, t) @ plant.T.T
        z = plant.inter_area_mode(gain)
        bx.plot(t, np.rad2deg(y[:, 0] - y[:, 2]), label=f"{label}: damping ratio {damping_ratio(z):.3f}", **style)
    if cheap is not None:  # the same learning with a cheaper input (R = 0.01 I): the weights set the damping
        y = response(plant.closed_loop(cheap), x0, t) @ plant.T.T
        z = plant.inter_area_mode(cheap)
        bx.plot(t, np.rad2deg(y[:, 0] - y[:, 2]), color="tab:green", lw=2,
                label=f"learned $K$ with R = 0.01 I: damping ratio {damping_ratio(z):.3f}")
    bx.set_xlabel("time (s)")
    bx.set_ylabel(r"$\delta_{coi,1} - \delta_{coi,2}$ (degrees)")
    bx.set_title("inter-area swing after a 10 degree disturbance")
    bx.legend(fontsize="small")
    for a in (ax, bx):
        a.grid(True, alpha=0.3)
    return save_figure(fig, path)


def main() -> None:
    args = script_arguments(__doc__, "power_grid")
    out = args.out
    out.mkdir(parents=True, exist_ok=True)
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")  # both splits are weak (eps >= 0.5): measured and shown below
            kundur, kundur_file = import_case("kundur", out / "kundur.json")
            npcc, npcc_file = import_case("npcc", out / "npcc.json", areas=2, min_gap=NPCC_MIN_GAP)
            _, cheap_file = import_case("npcc", out / "npcc_r001.json", areas=2, min_gap=NPCC_MIN_GAP,
                                        input_weight=0.01)
            runs = {"kundur": run_learning(kundur_file), "npcc": run_learning(npcc_file),
                    "npcc_r001": run_learning(cheap_file)}
    except MissingExtraError as exc:
        print(f"error: {exc}", file=sys.stderr)
        raise SystemExit(2) from None
    for name, plant in (("kundur", kundur), ("npcc", npcc)):
        run = runs[name]
        z_open, z_cl = plant.inter_area_mode(), plant.inter_area_mode(run.learner.K_)
        print(f"{name}: {plant.A.shape[0]} states, areas {[len(a) for a in plant.area_machines]} machines, "
              f"eps = {run.plant.system.eps:.3f}; learned K {100 * run.K_rel_gap:.2f} % from Kbar, stable "
              f"{run.stable}; inter-area mode {z_open.imag / (2 * np.pi):.3f} Hz, damping ratio "
              f"{damping_ratio(z_open):.3f} -> {damping_ratio(z_cl):.3f}")
    horizon = 10.0 if args.quick else 20.0
    print(f"figure: {figure_kundur(kundur, runs['kundur'].learner.K_, out / 'kundur_oscillation.png', horizon)}")
    figure = figure_npcc(npcc, runs["npcc"].learner.K_, out / "npcc_areas.png", 2 * horizon,
                         cheap=runs["npcc_r001"].learner.K_)
    print(f"figure: {figure}")


if __name__ == "__main__":
    main()
