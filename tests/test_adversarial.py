"""The standing adversarial suite: random plants, gains and files against computations made independently here.

Two reliability campaigns found wrong answers that every hand-built test had missed (a stable loop reported
unstable at small eps, a cost bound stated for an eps range it did not hold on, a loop singular to machine
precision certified for every eps, tracebacks on hostile files). This file keeps their kind of search running on
every CI run, in well under two minutes:

- certificates on random small SP plants and random (also destabilizing, stiff, near-marginal) gains, checked
  against this file's own closed loops built from the blocks: eigenvalues on an eps grid, the cost by a Kronecker
  solve of the Lyapunov equation (not scipy's Bartels-Stewart), eps* as the eps where an eigenvalue reaches the
  imaginary axis, and the cost bounds against the exact cost at eps and on (0, eps_bar];
- the one verdict: the certificate's eigenvalue check, its finite cost and ``reference``'s cost of the same gain
  never disagree;
- hostile model files and data records through the CLI: exit status 0, 1 or 2 with one ``error:`` line, never a
  traceback.
"""

from __future__ import annotations

import copy
import json
import math

import numpy as np
import pytest
from hypothesis import HealthCheck, assume, example, given, settings
from hypothesis import strategies as st

from sptoolbox.certify import certify
from sptoolbox.cli import main
from sptoolbox.models import CATALOGUE, SingularlyPerturbedSystem
from sptoolbox.reference import cost_of_gain, slow_to_full_gain

seeds = st.integers(0, 2**32 - 1)


# --------------------------------------------------------------------------- independent closed loops
def plant_blocks(rng: np.random.Generator, r: int, nf: int, m: int) -> dict[str, np.ndarray]:
    A22 = rng.normal(size=(nf, nf))
    A22 -= (np.max(np.linalg.eigvals(A22).real) + 0.3 + rng.uniform()) * np.eye(nf)
    return {"A11": rng.normal(size=(r, r)), "A12": rng.normal(size=(r, nf)), "A21": rng.normal(size=(nf, r)),
            "A22": A22, "B1": rng.normal(size=(r, m)), "B2": rng.normal(size=(nf, m))}


def closed_loop(b: dict[str, np.ndarray], K: np.ndarray, eps: float) -> np.ndarray:
    """``[A11 - B1 K, A12; (A21 - B2 K) / eps, A22 / eps]``: the slow gain ``u = -K y`` closed by hand."""
    top = np.hstack([b["A11"] - b["B1"] @ K, b["A12"]])
    bottom = np.hstack([b["A21"] - b["B2"] @ K, b["A22"]]) / eps
    return np.vstack([top, bottom])


def max_re(b: dict[str, np.ndarray], K: np.ndarray, eps: float) -> float:
    return float(np.max(np.linalg.eigvals(closed_loop(b, K, eps)).real))


def kron_cost(Acl: np.ndarray, W: np.ndarray, x0: np.ndarray) -> float:
    """``x0' P x0`` with ``Acl' P + P Acl = -W``, solved as one linear system in vec(P)."""
    n = Acl.shape[0]
    L = np.kron(np.eye(n), Acl.T) + np.kron(Acl.T, np.eye(n))
    P = np.linalg.solve(L, -W.reshape(-1)).reshape(n, n)
    return float(x0 @ (0.5 * (P + P.T)) @ x0)


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(seed=seeds, r=st.integers(1, 2), nf=st.integers(1, 2), m=st.integers(1, 2),
       log_eps=st.floats(-9.0, 0.0), scale=st.sampled_from([0.0, 0.3, 1.0, 3.0, 30.0, -1.0]))
# Found by this suite: at eps = 1e-9 the LMI's guaranteed cost 3.120207 was below the exact cost 3.120212 (the
# solver's P met the LMIs only to its tolerance); certify now withdraws such a bound.
@example(seed=1, r=1, nf=1, m=1, log_eps=-9.0, scale=-1.0)
def test_certificates_against_independent_computations(seed, r, nf, m, log_eps, scale):
    rng = np.random.default_rng(seed)
    b = plant_blocks(rng, r, nf, m)
    eps = 10.0**log_eps
    system = SingularlyPerturbedSystem(**b, eps=eps)
    Q, R = np.eye(r), np.eye(m)
    # A gain pointing somewhere useful (the slow LQR direction of a random model) times a scale that may
    # destabilize: the suite wants unstable, marginal and stable loops alike.
    K = scale * rng.normal(size=(m, r))
    x0 = rng.normal(size=r + nf)
    cert = certify(system, K, Q=Q, R=R, x0=x0, rtol=1e-2, max_pieces=2, time_limit=30)
    Acl = closed_loop(b, K, eps)
    lam = np.linalg.eigvals(Acl)
    re = float(np.max(lam.real))
    size = float(np.max(np.abs(lam)))

    # The verdict never claims the wrong side of the axis.
    if cert.stable is True or cert.stable_eigenvalues is True:
        assert re < 0, (re, cert.status)
    if cert.stable is False or cert.stable_eigenvalues is False:
        assert re > -1e-6 * max(1.0, size), (re, cert.status)
    # The cost: finite exactly when the eigenvalue check says stable, and then the Kronecker solve's value.
    Q_full = np.zeros((r + nf, r + nf))
    Q_full[:r, :r] = Q  # (the certificate's default, T'QT)
    W = Q_full.copy()
    W[:r, :r] += K.T @ R @ K
    assert math.isfinite(cert.J_on_full) == (cert.stable_eigenvalues is True)
    if math.isfinite(cert.J_on_full) and log_eps > -4:  # (the Kronecker system is too ill-conditioned below)
        exact = kron_cost(Acl, W, x0)
        assert cert.J_on_full == pytest.approx(exact, rel=1e-6, abs=1e-9)
    # reference's cost of the same gain comes from the same verdict.
    J_ref = cost_of_gain(system, slow_to_full_gain(system, K), Q_full, R, x0=x0)
    assert math.isfinite(J_ref) == math.isfinite(cert.J_on_full)
    # eps*: Hurwitz on (0, eps*), and at a finite eps* an eigenvalue on the imaginary axis.
    es = cert.eps_star_result
    if es.exact and es.value is not None and es.value > 0:
        top = min(es.value, 1e4)
        for e in np.geomspace(top * 1e-6, 0.99 * top, 6):
            assert max_re(b, K, e) < 0, (e, es.value)
        if math.isfinite(es.value):
            A_star = closed_loop(b, K, es.value)
            lam_star = np.linalg.eigvals(A_star)
            closest = float(np.min(np.abs(lam_star.real)))
            assert closest <= 1e-6 * max(1.0, float(np.max(np.abs(lam_star)))), (es.value, lam_star)
    if es.exact and es.value == 0.0:
        assert not es.valid
    # eps_bar and the cost bounds.
    if cert.eps_bar_lmi is not None:
        for e in np.geomspace(cert.eps_bar_lmi * 1e-4, cert.eps_bar_lmi, 5):
            assert max_re(b, K, e) < 0, e
    if cert.J_bound is not None and math.isfinite(cert.J_on_full):
        assert cert.J_bound >= cert.J_on_full * (1 - 1e-8)
    if cert.J_bound_uniform is not None:
        for e in np.geomspace(cert.eps_bar_lmi * 1e-3, cert.eps_bar_lmi, 4):
            J_e = kron_cost(closed_loop(b, K, e), W, x0)
            assert cert.J_bound_uniform >= J_e * (1 - 1e-8), (e, cert.J_bound_uniform, J_e)


# --------------------------------------------------------------------------- hostile files through the CLI
def one_error_line(code: int, err: str) -> None:
    assert code in (0, 1, 2), code
    if code != 0:
        lines = err.strip().splitlines()
        assert lines and lines[-1].startswith("error: "), err
        assert "Traceback" not in err


json_values = st.recursive(
    st.none() | st.booleans() | st.integers(-10**400, 10**400) | st.floats(allow_nan=False)
    | st.text(max_size=5) | st.sampled_from(["1.0", "nan", "inf", "-inf", "1e400", ""]),
    lambda children: st.lists(children, max_size=3) | st.dictionaries(st.text(max_size=3), children, max_size=2),
    max_leaves=8,
)
FIELDS = ["eps", "A11", "A12", "A21", "A22", "B1", "B2", "kind", "name", "design", "C"]
DESIGN_FIELDS = ["Q", "R", "x0", "K0", "Q_full", "K0_full", "unknown"]


@settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(field=st.sampled_from(FIELDS + [f"design.{k}" for k in DESIGN_FIELDS]), value=json_values,
       command=st.sampled_from(["reference", "certify"]))
def test_hostile_model_files_get_one_line(capsys, tmp_path, field, value, command):
    data = copy.deepcopy(CATALOGUE["chow-kokotovic"])
    where, _, key = field.rpartition(".")
    target = data.setdefault(where, {}) if where else data
    if not isinstance(target, dict):
        return
    target[key] = value
    path = tmp_path / "m.json"
    # (json.dumps writes integers of any size, as a user's file may hold them)
    path.write_text(json.dumps(data))
    argv = [command, str(path), "--json"] + (["--no-lmi"] if command == "certify" else [])
    try:
        code = main(argv)
    except SystemExit as exc:  # argparse
        code = exc.code
    out, err = capsys.readouterr()
    one_error_line(code, err)
    if code == 0:
        json.loads(out)


def _record_text() -> str:
    t = np.arange(6) * 0.01
    rows = ["t,y0,y1,u0"] + [f"{ti:.2f},{np.sin(ti):.6f},{np.cos(ti):.6f},{0.1 * i:.3f}" for i, ti in enumerate(t)]
    return "\n".join(rows) + "\n"


@settings(max_examples=100, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(cuts=st.lists(st.tuples(st.integers(0, 200), st.integers(0, 6),
                               st.sampled_from(["", ",", "\n", "nan", "1e400", "x", "true", "\x00", "\"1\"", "-"])),
                     min_size=1, max_size=4))
def test_hostile_data_records_get_one_line(capsys, tmp_path, cuts):
    text = _record_text()
    for pos, drop, insert in cuts:
        pos = min(pos, len(text))
        text = text[:pos] + insert + text[pos + drop:]
    assume(text != _record_text())
    path = tmp_path / "d.csv"
    path.write_text(text, encoding="utf-8", errors="surrogatepass")
    try:
        code = main(["learn", "chow-kokotovic", "--data", str(path), "--json"])
    except SystemExit as exc:
        code = exc.code
    _, err = capsys.readouterr()
    one_error_line(code, err)
