"""Shared helpers for the classical-machine plant scripts in this folder (numpy/scipy only).

A *classical* machine is a constant voltage E_i behind its transient reactance x'_d,i with swing equation

    delta_i' = omega_i
    M_i omega_i' = Pm_i - Pe_i(delta) - D_i omega_i

delta_i in rad, omega_i the speed deviation in electrical rad/s, powers in per unit on the system base S_base,
M_i = 2 H_i S_i / (omega_s S_base) (H_i in s on the machine rating S_i, omega_s = 2 pi f0 rad/s).

The steps a script takes:

1. ``newton_raphson``: AC power flow (polar Newton-Raphson) for the published dispatch and voltages;
2. ``internal_emfs``: E_i = V_i + j x'_d,i I_i from the solved terminal conditions;
3. ``reduced_admittance``: loads to constant admittances, the internal buses added, every network bus
   eliminated (Kron reduction);
4. ``linearize``: the synchronizing-power matrix K = dPe/ddelta and the state-space pair (A, B);
5. ``write_model``: the sptoolbox ``kind = "lti"`` model file (JSON).

The ``kind = "lti"`` file format accepts kind, name, description, A, B, C, T (or n_slow), G, eps, min_gap, the
names ``state_names``, ``input_names`` and ``slow_names`` (one per row of T), and a [design] table (Q, R, x0, K0,
Q_full, R_full, K0_full); anything else is refused. The names label the tables of ``sptoolbox reference``. M and D
are not stored: B = [0; M^-1] and the omega block of A is -M^-1 D give them back.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np


def newton_raphson(Y, types, V0, th0, P_spec, Q_spec, tol=1e-10, max_iter=30):
    """Polar Newton-Raphson power flow.

    Parameters
    ----------
    Y : (N, N) complex bus admittance matrix (per unit).
    types : length-N sequence of "slack", "pv" or "pq".
    V0, th0 : initial magnitudes (pu) and angles (rad); the slack's and the PV buses' magnitudes are held.
    P_spec, Q_spec : specified net injections (generation - load), per unit; Q_spec is used on PQ buses only.

    Returns
    -------
    V, th, P, Q, iterations : solved magnitudes, angles and net injections.
    """
    V = np.array(V0, dtype=float)
    th = np.array(th0, dtype=float)
    types = list(types)
    pv_pq = [i for i, t in enumerate(types) if t != "slack"]
    pq = [i for i, t in enumerate(types) if t == "pq"]
    for it in range(1, max_iter + 1):
        Vc = V * np.exp(1j * th)
        S = Vc * np.conj(Y @ Vc)
        mis = np.concatenate([P_spec[pv_pq] - S.real[pv_pq], Q_spec[pq] - S.imag[pq]])
        if np.max(np.abs(mis)) < tol:
            return V, th, S.real, S.imag, it - 1
        # Jacobian via complex derivatives: dS/dth = j diag(Vc) conj(diag(I) - Y diag(Vc)), dS/d|V| (polar).
        I = Y @ Vc
        dS_dth = 1j * np.diag(Vc) @ np.conj(np.diag(I) - Y @ np.diag(Vc))
        dS_dV = np.diag(Vc) @ np.conj(Y @ np.diag(Vc / V)) + np.diag(Vc / V) @ np.diag(np.conj(I))
        J = np.block([
            [dS_dth.real[np.ix_(pv_pq, pv_pq)], dS_dV.real[np.ix_(pv_pq, pq)]],
            [dS_dth.imag[np.ix_(pq, pv_pq)], dS_dV.imag[np.ix_(pq, pq)]],
        ])
        dx = np.linalg.solve(J, mis)
        th[pv_pq] += dx[: len(pv_pq)]
        V[pq] += dx[len(pv_pq):]
    raise RuntimeError(f"power flow did not converge in {max_iter} iterations (mismatch {np.max(np.abs(mis)):.3g})")


def internal_emfs(V, th, P, Q, gen_buses, xd):
    """Internal voltages E_i = V_i + j x'_d,i conj(S_i / V_i) of the generators (system-base reactances)."""
    Vc = V[gen_buses] * np.exp(1j * th[gen_buses])
    I = np.conj((P[gen_buses] + 1j * Q[gen_buses]) / Vc)
    return Vc + 1j * np.asarray(xd) * I


def reduced_admittance(Y, V, load_P, load_Q, gen_buses, xd):
    """Kron-reduce the network to the generators' internal buses.

    Loads become constant admittances y = (P - jQ) / |V|^2 at the solved voltages (shunt capacitors are already
    in Y as susceptances). The internal buses are joined to the terminals through 1 / (j x'_d).
    """
    N = Y.shape[0]
    ng = len(gen_buses)
    Yb = Y.astype(complex).copy()
    Yb += np.diag((load_P - 1j * load_Q) / V**2)
    yg = 1.0 / (1j * np.asarray(xd))
    Ynn = Yb.copy()
    Ynn[gen_buses, gen_buses] += yg
    Yen = np.zeros((ng, N), dtype=complex)
    Yen[np.arange(ng), gen_buses] = -yg
    Yee = np.diag(yg)
    return Yee - Yen @ np.linalg.solve(Ynn, Yen.T)


def electrical_power(E, Yred):
    """Pe_i = Re(E_i conj(sum_j Yred_ij E_j)) for complex internal voltages E."""
    return (E * np.conj(Yred @ E)).real


def linearize(E, Yred, M, D):
    """Synchronizing matrix K_ij = dPe_i/ddelta_j at the operating point and the pair (A, B).

    State x = [delta_1..delta_n, omega_1..omega_n], input u = Pm (per unit on the system base), so
    A = [[0, I], [-M^-1 K, -M^-1 D]], B = [[0], [M^-1]].
    """
    Em = np.abs(E)
    d = np.angle(E)
    G, Bm = Yred.real, Yred.imag
    n = len(E)
    K = np.zeros((n, n))
    for i in range(n):
        for j in range(n):
            if i != j:
                dij = d[i] - d[j]
                K[i, j] = -Em[i] * Em[j] * (-G[i, j] * np.sin(dij) + Bm[i, j] * np.cos(dij))
        K[i, i] = -K[i].sum()
    Minv = np.diag(1.0 / np.asarray(M))
    A = np.block([[np.zeros((n, n)), np.eye(n)], [-Minv @ K, -Minv @ np.diag(D)]])
    B = np.vstack([np.zeros((n, n)), Minv])
    return K, A, B


def numeric_K(E, Yred, h=1e-7):
    """Finite-difference check of dPe/ddelta."""
    n = len(E)
    K = np.zeros((n, n))
    for j in range(n):
        Ep = E.copy()
        Em_ = E.copy()
        Ep[j] *= np.exp(1j * h)
        Em_[j] *= np.exp(-1j * h)
        K[:, j] = (electrical_power(Ep, Yred) - electrical_power(Em_, Yred)) / (2 * h)
    return K


def coi_map(M, areas):
    """T rows: inertia-weighted COI angle of each area, then COI speed of each area (x = [delta; omega])."""
    n = len(M)
    na = len(areas)
    T = np.zeros((2 * na, 2 * n))
    for a, members in enumerate(areas):
        w = np.asarray(M)[members] / np.sum(np.asarray(M)[members])
        T[a, members] = w
        T[na + a, n + np.asarray(members)] = w
    return T


def modes(A):
    """Eigenvalues sorted by modulus, with damping ratio and frequency for each."""
    lam = np.linalg.eigvals(A)
    lam = lam[np.lexsort((lam.imag, np.abs(lam)))]
    rows = []
    for l in lam:
        w = abs(l)
        zeta = -l.real / w if w > 1e-9 else float("nan")
        rows.append((l, w, zeta, abs(l.imag) / (2 * np.pi)))
    return rows


def print_modes(A, title="eigenvalues of A"):
    print(f"{title} (sorted by |lambda|):")
    print("  lambda                        |lambda| rad/s  zeta      f Hz    decay 1/s")
    for l, w, z, f in modes(A):
        zs = "   -  " if np.isnan(z) else f"{z:7.4f}"
        print(f"  {l.real:+10.5f} {l.imag:+10.5f}j      {w:9.5f}   {zs}   {f:6.4f}   {-l.real:7.4f}")


def write_model(path, *, name, description, A, B, T, K0, state_names, input_names, slow_names):
    """Write a kind = "lti" JSON model file with Q = I (slow, r x r), R = I (m x m), K0 (m x r) and the names."""
    r, m = T.shape[0], B.shape[1]
    data = {
        "kind": "lti",
        "name": name,
        "description": description,
        "state_names": list(state_names),
        "input_names": list(input_names),
        "slow_names": list(slow_names),
        "A": A.tolist(),
        "B": B.tolist(),
        "T": T.tolist(),
        "design": {"Q": np.eye(r).tolist(), "R": np.eye(m).tolist(), "K0": np.asarray(K0).tolist()},
    }
    path = Path(path)
    path.write_text(json.dumps(data, indent=1) + "\n")
    return path


def check_k0(A, B, T, K0):
    """Largest real part of the full closed loop A - B K0 T (must be < 0)."""
    return float(np.max(np.linalg.eigvals(A - B @ K0 @ T).real))


def script_arguments(doc, out, argv=None):
    """``[--force] [--out FILE]`` of a plant script; ``None`` (after one ``error:`` line) when FILE exists."""
    import argparse
    import sys

    ap = argparse.ArgumentParser(description=doc.splitlines()[0])
    ap.add_argument("--force", action="store_true", help="overwrite an existing model file")
    ap.add_argument("--out", type=Path, default=out)
    args = ap.parse_args(argv)
    if args.out.exists() and not args.force:
        print(f"error: {args.out} exists; pass --force to overwrite", file=sys.stderr)
        return None
    return args


def coi_feedback(area_of, n_areas, angle, speed):
    """K0 (machines x 2 areas, on y = T x of ``coi_map``): each machine feeds back its own area's COI angle and
    speed with the gains ``angle`` and ``speed``."""
    K0 = np.zeros((len(area_of), 2 * n_areas))
    for i, a in enumerate(area_of):
        K0[i, a] = angle
        K0[i, n_areas + a] = speed
    return K0


def print_split(A, B, T, K0, *, slow_eigenvalues=False):
    """What sptoolbox's ``decompose(A, B, T=T)`` makes of the plant: eps, the fast and slow models' eigenvalues."""
    try:
        from sptoolbox.models import decompose
    except ImportError:  # pragma: no cover
        print("sptoolbox not importable: eps estimate skipped")
        return
    dec = decompose(A, B, T=T)
    print(f"sptoolbox decompose(A, B, T=T): eps_estimate = {dec.eps_estimate:.4f}, gap = {dec.gap:.3f}")
    if slow_eigenvalues:
        print("  slow eigenvalues (4 smallest |lambda|): " + ", ".join(f"{l:.4f}" for l in dec.slow_eigenvalues))
    sp = dec.system
    print("  eig(A22 / eps) = " + ", ".join(f"{l:.4f}" for l in np.linalg.eigvals(sp.A22 / sp.eps)))
    slow_sys = sp.slow()
    print("  eig(As) = " + ", ".join(f"{l:.4f}" for l in np.linalg.eigvals(slow_sys.A)))
    print("  eig(As - Bs K0) = " + ", ".join(f"{l:.4f}" for l in np.linalg.eigvals(slow_sys.A - slow_sys.B @ K0)))
