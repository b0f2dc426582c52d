"""Linearized classical model of the Kundur two-area, four-machine system -> ``kundur_two_area.json``.

Data source: P. Kundur, *Power System Stability and Control*, McGraw-Hill, 1994, Example 12.6 (pp. 813-814),
the system of M. Klein, G. J. Rogers and P. Kundur, "A fundamental study of inter-area oscillations in power
systems", IEEE Trans. Power Systems 6(3), 914-921, 1991. Published values used here:

* 11 buses, 20/230 kV, 60 Hz; system base 100 MVA. G1, G2 (buses 1, 2; HV buses 5, 6) in area 1, G3, G4
  (buses 3, 4; HV buses 11, 10) in area 2.
* Generators 900 MVA: x'_d = 0.3 pu on the machine base (0.3/9 on 100 MVA), H = 6.5 s (G1, G2), 6.175 s (G3,
  G4); armature resistance neglected (classical model).
* Step-up transformers 1-5, 2-6, 3-11, 4-10: j0.15 pu on 900 MVA (j0.15/9 on 100 MVA).
* Lines (pu/km on 100 MVA, 230 kV): r = 0.0001, x = 0.001, b_C = 0.00175 (total charging, half at each end;
  the published value, included here): 5-6 25 km, 6-7 10 km, 7-8 2 x 110 km, 8-9 2 x 110 km, 9-10 10 km,
  10-11 25 km.
* Loads: bus 7 967 MW + 100 Mvar with a 200 Mvar capacitor, bus 9 1767 MW + 100 Mvar with a 350 Mvar capacitor.
* Dispatch: G1, G2, G4 700 MW at |V| = 1.03, 1.01, 1.01 pu; G3 (bus 3) is the slack at 1.03 pu, -6.8 deg
  (the book's G3 output is 719 MW; this script's flow gives it back, see the printout).

Model (documented in ``_classical.py``): classical machines, loads as constant impedances at the solved voltages,
Kron reduction to the four internal buses, swing equations linearized at the power-flow point:

    x = [delta_1..delta_4 (rad), omega_1..omega_4 (speed deviation, electrical rad/s)]
    u = [Pm_1..Pm_4] (mechanical power deviation, pu on 100 MVA), entering omega_i' as 1/M_i,
    M_i = 2 H_i S_i / (omega_s S_base) = 2 H_i * 9 / (2 pi 60) pu s^2/rad.

Damping: D_i = 0.5 M_i (the book's K_D = 0 leaves the swing modes undamped). With D proportional to M every
oscillatory mode decays at D/(2M) = 0.25 1/s (the rate in the issue), the inter-area mode at about 7 %
damping ratio, the local modes at about 3-4 %; the common-rotation pair is {0, -0.5}.

Slow state y = T x: COI angle area 1, COI angle area 2, COI speed area 1, COI speed area 2 (inertia-weighted).
Design: Q = I4 (on y), R = I4. K0 (4 x 4, on y): a hand-picked decentralized COI feedback, each machine feeding
back its own area's COI angle and COI speed, u_i = -(1.0 ybar_angle + 1.0 ybar_speed) (pu per rad, pu per
rad/s); it is checked to stabilize the slow model and the full plant (A - B K0 T Hurwitz). No LQR is used for
K0, so learning does not start at the answer.

Run: ``python examples/plants/make_kundur.py [--force]`` (writes next to this script).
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
OUT = HERE / "kundur_two_area.json"

F0 = 60.0
WS = 2 * np.pi * F0
SBASE = 100.0
SGEN = 900.0
H = np.array([6.5, 6.5, 6.175, 6.175])
XD = np.full(4, 0.3 * SBASE / SGEN)
XT = 0.15 * SBASE / SGEN
Z_KM = 0.0001 + 0.001j
B_KM = 0.00175
D_OVER_M = 0.5
K0_ANGLE, K0_SPEED = 1.0, 1.0

# Buses 1..11 (0-based below). Transformers and lines (from, to, km); the tie has two circuits per segment.
TRANSFORMERS = [(1, 5), (2, 6), (3, 11), (4, 10)]
LINES = [(5, 6, 25), (6, 7, 10), (7, 8, 110), (7, 8, 110), (8, 9, 110), (8, 9, 110), (9, 10, 10), (10, 11, 25)]
SHUNT_B = {7: 2.00, 9: 3.50}                    # capacitors, pu on 100 MVA at 1 pu voltage
LOADS = {7: (9.67, 1.00), 9: (17.67, 1.00)}     # P, Q in pu on 100 MVA
GEN_BUSES = [1, 2, 3, 4]
PUBLISHED = {  # Kundur Table (Example 12.6): P MW, Q Mvar, |V|, angle deg
    1: (700, 185, 1.03, 20.2), 2: (700, 235, 1.01, 10.5), 3: (719, 176, 1.03, -6.8), 4: (700, 202, 1.01, -17.0),
}


def bus_admittance():
    N = 11
    Y = np.zeros((N, N), dtype=complex)

    def branch(a, b, z, bsh=0.0):
        i, j = a - 1, b - 1
        y = 1 / z
        Y[i, i] += y + 0.5j * bsh
        Y[j, j] += y + 0.5j * bsh
        Y[i, j] -= y
        Y[j, i] -= y

    for a, b in TRANSFORMERS:
        branch(a, b, 1j * XT)
    for a, b, km in LINES:
        branch(a, b, Z_KM * km, B_KM * km)
    for bus, bsh in SHUNT_B.items():
        Y[bus - 1, bus - 1] += 1j * bsh
    return Y


def build():
    Y = bus_admittance()
    N = Y.shape[0]
    types = ["pq"] * N
    V0 = np.ones(N)
    th0 = np.zeros(N)
    P = np.zeros(N)
    Q = np.zeros(N)
    for bus in GEN_BUSES:
        types[bus - 1] = "pv"
        V0[bus - 1] = PUBLISHED[bus][2]
        P[bus - 1] = PUBLISHED[bus][0] / SBASE
    types[3 - 1] = "slack"
    th0[:] = np.deg2rad(PUBLISHED[3][3])
    for bus, (pl, ql) in LOADS.items():
        P[bus - 1] -= pl
        Q[bus - 1] -= ql
    V, th, Pn, Qn, its = newton_raphson(Y, types, V0, th0, P, Q)
    gb = [b - 1 for b in GEN_BUSES]
    load_P = np.zeros(N)
    load_Q = np.zeros(N)
    for bus, (pl, ql) in LOADS.items():
        load_P[bus - 1], load_Q[bus - 1] = pl, ql
    # Generator output = net injection + local load (no load at generator buses here).
    Pg, Qg = Pn + load_P, Qn + load_Q
    E = internal_emfs(V, th, Pg, Qg, gb, XD)
    Yred = reduced_admittance(Y, V, load_P, load_Q, gb, XD)
    Pe = electrical_power(E, Yred)
    M = 2 * H * (SGEN / SBASE) / WS
    D = D_OVER_M * M
    K, A, B = linearize(E, Yred, M, D)
    return dict(Y=Y, V=V, th=th, Pg=Pg, Qg=Qg, its=its, E=E, Yred=Yred, Pe=Pe, M=M, D=D, K=K, A=A, B=B, gb=gb)


def main(argv=None):
    args = script_arguments(__doc__, OUT, argv)
    if args is None:
        return 2

    s = build()
    print(f"power flow: Newton-Raphson converged in {s['its']} iterations")
    print("  gen  bus   P MW (book)     Q Mvar (book)   |V| (book)   angle deg (book)")
    for k, bus in enumerate(GEN_BUSES):
        i = bus - 1
        pb = PUBLISHED[bus]
        print(f"  G{k + 1}   {bus:3d}  {100 * s['Pg'][i]:7.1f} ({pb[0]})   {100 * s['Qg'][i]:7.1f} ({pb[1]})"
              f"   {s['V'][i]:.3f} ({pb[2]})   {np.rad2deg(s['th'][i]):7.2f} ({pb[3]})")
    print("  load buses: " + ", ".join(f"bus {b} |V| = {s['V'][b - 1]:.4f} angle {np.rad2deg(s['th'][b - 1]):.2f} deg"
                                       for b in (7, 8, 9)))
    E = s["E"]
    print("internal EMFs |E| = " + np.array2string(np.abs(E), precision=4)
          + ", angle deg = " + np.array2string(np.rad2deg(np.angle(E)), precision=2))
    print(f"check Pe(delta0) - Pg = {np.max(np.abs(s['Pe'] - s['Pg'][s['gb']])):.2e} pu")
    Kn = numeric_K(E, s["Yred"])
    print(f"check K analytic vs finite difference: {np.max(np.abs(Kn - s['K'])):.2e}")
    print("synchronizing matrix K = dPe/ddelta (pu/rad):\n" + np.array2string(s["K"], precision=3))
    print("M = 2 H S/(ws Sb) = " + np.array2string(s["M"], precision=5) + " pu s^2/rad;  D = 0.5 M = "
          + np.array2string(s["D"], precision=5) + " pu s/rad")

    A, B = s["A"], s["B"]
    M = s["M"]
    T = coi_map(M, [[0, 1], [2, 3]])
    K0 = coi_feedback([0, 0, 1, 1], 2, K0_ANGLE, K0_SPEED)
    print_modes(A)
    print(f"K0 (hand-picked COI feedback): max Re eig(A - B K0 T) = {check_k0(A, B, T, K0):.4f}")

    state_names = [f"delta_G{i}" for i in range(1, 5)] + [f"omega_G{i}" for i in range(1, 5)]
    input_names = [f"Pm_G{i}" for i in range(1, 5)]
    slow = ["delta_COI_area1", "delta_COI_area2", "omega_COI_area1", "omega_COI_area2"]
    desc = ("Kundur two-area four-machine system (Kundur 1994 Ex. 12.6; Klein, Rogers & Kundur 1991), classical "
            "machines, constant-impedance loads, linearized. x = [" + ", ".join(state_names) + "] (rad, rad/s); "
            "u = [" + ", ".join(input_names) + "] (pu on 100 MVA); y = T x = [" + ", ".join(slow) + "]; "
            "M_i = 2H_i*9/(2 pi 60), D_i = 0.5 M_i. Made by examples/plants/make_kundur.py.")
    write_model(args.out, name="kundur-two-area", description=desc, A=A, B=B, T=T, K0=K0,
                state_names=state_names, input_names=input_names, slow_names=slow)
    print(f"wrote {args.out}")

    print_split(A, B, T, K0, slow_eigenvalues=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
