"""Linearized classical model of a made-up three-area, six-machine system -> ``three_area.json``.

This plant is invented (no published source): a test case of the same kind as ``make_kundur.py`` (Kundur 1994,
Example 12.6) but different in every respect that matters for a two-time-scale design: three areas in a ring
of weak tie lines (so two inter-area modes, not one), unequal machine ratings and inertias (H = 3.5 ... 8 s),
unequal dispatch, and damping that is NOT proportional to inertia (so the modes decay at different rates).
Per-km line data, transformer and transient reactances are Kundur's (r = 0.0001, x = 0.001, b_C = 0.00175 pu/km
on 100 MVA, 230 kV; transformer 0.15 pu and x'_d = 0.3 pu on the machine rating).

Buses (1-based):

* generator terminals 1..6 (G1, G2 area A; G3, G4 area B; G5, G6 area C), step-up transformers to the HV
  buses 7..12 (G_i -> 6 + i);
* area load buses 13 (A), 14 (B), 15 (C);
* intra-area lines: 7-8 20 km, 8-13 10 km, 7-13 15 km; 9-10 30 km, 10-14 15 km; 11-12 25 km, 12-15 10 km,
  11-15 20 km;
* tie lines (single circuit, weaker than any intra-area path): 13-14 180 km, 14-15 150 km, 13-15 250 km.

Machines (MVA, H s on the rating, damping D in pu power / pu speed on the rating, dispatch MW, |V| pu):

    G1 900 8.0 2.0 700 1.03   G2 600 5.0 2.0 450 1.02     (area A)
    G3 700 3.5 2.0 500 1.02   G4 700 6.0 2.0 550 1.01     (area B)
    G5 800 7.0 2.0 slack 1.03 (0 deg)   G6 500 4.0 2.0 350 1.02   (area C)

Loads (constant impedance in the dynamic model): bus 13 1000 MW + 100 Mvar, capacitor 200 Mvar; bus 14
1100 MW + 120 Mvar, capacitor 250 Mvar; bus 15 1050 MW + 100 Mvar, capacitor 200 Mvar.

State, input, units and slow map as in ``make_kundur.py``: x = [delta_1..6 (rad), omega_1..6 (rad/s)],
u = Pm_1..6 (pu on 100 MVA) entering as 1/M_i, M_i = 2 H_i S_i / (omega_s S_base), D_i (system base, pu s/rad)
= D_pu S_i / (omega_s S_base), i.e. D_i / M_i = D_pu / (2 H_i). y = T x = [COI angle A, B, C, COI speed A, B,
C] (inertia-weighted). Design Q = I6, R = I6, K0 = the same hand-picked decentralized COI feedback
(u_i = -(1.0 ybar_angle + 1.0 ybar_speed) of machine i's own area), checked to stabilize the full plant.

Run: ``python examples/plants/make_three_area.py [--force]`` (writes next to this script).
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from _classical import (  # noqa: E402
    check_k0,
    coi_feedback,
    coi_map,
    electrical_power,
    internal_emfs,
    linearize,
    newton_raphson,
    numeric_K,
    print_modes,
    print_split,
    reduced_admittance,
    script_arguments,
    write_model,
)

HERE = Path(__file__).resolve().parent
OUT = HERE / "three_area.json"

WS = 2 * np.pi * 60.0
SBASE = 100.0
Z_KM = 0.0001 + 0.001j
B_KM = 0.00175
# name, MVA, H, D_pu, P MW (None: slack), |V|, area
MACHINES = [
    ("G1", 900, 8.0, 2.0, 700, 1.03, 0), ("G2", 600, 5.0, 2.0, 450, 1.02, 0),
    ("G3", 700, 3.5, 2.0, 500, 1.02, 1), ("G4", 700, 6.0, 2.0, 550, 1.01, 1),
    ("G5", 800, 7.0, 2.0, None, 1.03, 2), ("G6", 500, 4.0, 2.0, 350, 1.02, 2),
]
AREAS = ["A", "B", "C"]
LINES = [(7, 8, 20), (8, 13, 10), (7, 13, 15), (9, 10, 30), (10, 14, 15), (11, 12, 25), (12, 15, 10), (11, 15, 20),
         (13, 14, 180), (14, 15, 150), (13, 15, 250)]
TIES = {(13, 14), (14, 15), (13, 15)}
SHUNT_B = {13: 2.0, 14: 2.5, 15: 2.0}
LOADS = {13: (10.0, 1.0), 14: (11.0, 1.2), 15: (10.5, 1.0)}
K0_ANGLE, K0_SPEED = 1.0, 1.0
NBUS = 15


def bus_admittance():
    Y = np.zeros((NBUS, NBUS), dtype=complex)

    def branch(a, b, z, bsh=0.0):
        i, j = a - 1, b - 1
        y = 1 / z
        Y[i, i] += y + 0.5j * bsh
        Y[j, j] += y + 0.5j * bsh
        Y[i, j] -= y
        Y[j, i] -= y

    for k, (_, mva, *_rest) in enumerate(MACHINES):
        branch(k + 1, k + 7, 1j * 0.15 * SBASE / mva)
    for a, b, km in LINES:
        branch(a, b, Z_KM * km, B_KM * km)
    for bus, bsh in SHUNT_B.items():
        Y[bus - 1, bus - 1] += 1j * bsh
    return Y


def build():
    Y = bus_admittance()
    types = ["pq"] * NBUS
    V0, th0 = np.ones(NBUS), np.zeros(NBUS)
    P, Q = np.zeros(NBUS), np.zeros(NBUS)
    for k, (_, _mva, _H, _D, pmw, v, _a) in enumerate(MACHINES):
        types[k] = "slack" if pmw is None else "pv"
        V0[k] = v
        P[k] = 0.0 if pmw is None else pmw / SBASE
    load_P, load_Q = np.zeros(NBUS), np.zeros(NBUS)
    for bus, (pl, ql) in LOADS.items():
        load_P[bus - 1], load_Q[bus - 1] = pl, ql
    V, th, Pn, Qn, its = newton_raphson(Y, types, V0, th0, P - load_P, Q - load_Q)
    Pg, Qg = Pn + load_P, Qn + load_Q
    gb = list(range(6))
    S = np.array([m[1] for m in MACHINES], float)
    H = np.array([m[2] for m in MACHINES], float)
    Dpu = np.array([m[3] for m in MACHINES], float)
    xd = 0.3 * SBASE / S
    E = internal_emfs(V, th, Pg, Qg, gb, xd)
    Yred = reduced_admittance(Y, V, load_P, load_Q, gb, xd)
    M = 2 * H * S / (WS * SBASE)
    D = Dpu * S / (WS * SBASE)
    K, A, B = linearize(E, Yred, M, D)
    return dict(V=V, th=th, Pg=Pg, Qg=Qg, its=its, E=E, Yred=Yred, Pe=electrical_power(E, Yred), M=M, D=D, K=K,
                A=A, B=B, gb=gb, Y=Y)


def main(argv=None):
    args = script_arguments(__doc__, OUT, argv)
    if args is None:
        return 2

    s = build()
    print(f"power flow: Newton-Raphson converged in {s['its']} iterations")
    for k, m in enumerate(MACHINES):
        print(f"  {m[0]} (area {AREAS[m[6]]}): P = {100 * s['Pg'][k]:7.1f} MW, Q = {100 * s['Qg'][k]:6.1f} Mvar, "
              f"|V| = {s['V'][k]:.3f}, angle = {np.rad2deg(s['th'][k]):7.2f} deg")
    print("  load buses: " + ", ".join(f"bus {b} |V| = {s['V'][b - 1]:.4f} angle {np.rad2deg(s['th'][b - 1]):.2f}"
                                       for b in (13, 14, 15)))
    Vc = s["V"] * np.exp(1j * s["th"])
    for a, b in sorted(TIES):
        i, j = a - 1, b - 1
        Iij = (Vc[i] - Vc[j]) * (-s["Y"][i, j])  # series current (charging excluded)
        print(f"  tie {a}-{b}: {100 * (Vc[i] * np.conj(Iij)).real:7.1f} MW")
    E = s["E"]
    print(f"check Pe(delta0) - Pg = {np.max(np.abs(s['Pe'] - s['Pg'][:6])):.2e} pu; "
          f"K analytic vs finite difference: {np.max(np.abs(numeric_K(E, s['Yred']) - s['K'])):.2e}")
    print("M = " + np.array2string(s["M"], precision=5) + ", D = " + np.array2string(s["D"], precision=5)
          + ", D/M = " + np.array2string(s["D"] / s["M"], precision=4))

    A, B, M = s["A"], s["B"], s["M"]
    areas = [[k for k, m in enumerate(MACHINES) if m[6] == a] for a in range(3)]
    T = coi_map(M, areas)
    K0 = coi_feedback([m[6] for m in MACHINES], 3, K0_ANGLE, K0_SPEED)
    print_modes(A)
    print(f"K0 (hand-picked COI feedback): max Re eig(A - B K0 T) = {check_k0(A, B, T, K0):.4f}")

    state_names = [f"delta_{m[0]}" for m in MACHINES] + [f"omega_{m[0]}" for m in MACHINES]
    input_names = [f"Pm_{m[0]}" for m in MACHINES]
    slow = [f"delta_COI_{a}" for a in AREAS] + [f"omega_COI_{a}" for a in AREAS]
    desc = ("Made-up three-area six-machine system (ring of weak ties), classical machines, constant-impedance "
            "loads, linearized. x = [" + ", ".join(state_names) + "] (rad, rad/s); u = [" + ", ".join(input_names)
            + "] (pu on 100 MVA); y = T x = [" + ", ".join(slow) + "]. Made by examples/plants/make_three_area.py.")
    write_model(args.out, name="three-area", description=desc, A=A, B=B, T=T, K0=K0, state_names=state_names,
                input_names=input_names, slow_names=slow)
    print(f"wrote {args.out}")

    print_split(A, B, T, K0)
    return 0


if __name__ == "__main__":
    sys.exit(main())
