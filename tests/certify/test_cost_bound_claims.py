"""The guaranteed-cost claims say exactly where they hold (a campaign found the bound at eps printed as uniform).

``J_bound`` is ``x0' E_eps P_eps x0`` at the plant's eps: a bound there only, since the certificate's bound changes
with eps'. The uniform claim is the sup over the eps_bar cover. Checked against the exact cost (a Lyapunov solve)
on an eps' grid, on random plants.
"""

from __future__ import annotations

import warnings

import numpy as np
import pytest

from sptoolbox.certify import certify
from sptoolbox.reference import slow_gain_cost, slow_lqr
from tests.conftest import random_sp_system


def _certified(seed: int):
    rng = np.random.default_rng(seed)
    s = random_sp_system(rng, 2, 2, 1, float(rng.choice([0.01, 0.03, 0.1])))
    K = slow_lqr(s, np.eye(2), np.eye(1)).K
    x0 = rng.normal(size=4)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return s, K, x0, certify(s, K, Q=np.eye(2), R=np.eye(1), x0=x0)


@pytest.fixture(scope="module")
def plants():
    out = []
    for seed in range(14):
        s, K, x0, c = _certified(seed)
        if c.J_bound is not None and c.J_bound_uniform is not None:
            out.append((seed, s, K, x0, c))
    assert len(out) >= 10
    return out


def _J(s, K, x0, eps):
    return slow_gain_cost(s.with_eps(eps), K, np.eye(2), np.eye(1), x0=x0)


def test_the_bound_at_eps_and_the_uniform_bound_hold_where_they_say(plants):
    for seed, s, K, x0, c in plants:
        assert _J(s, K, x0, s.eps) <= c.J_bound * (1 + 1e-9), seed
        grid = np.geomspace(1e-6, min(c.eps_bar_result.value, 1e3), 20)
        worst = max(_J(s, K, x0, e) for e in grid)
        assert worst <= c.J_bound_uniform * (1 + 1e-6), (seed, worst, c.J_bound_uniform)


def test_the_bound_at_eps_is_not_uniform_so_it_is_not_printed_as_if_it_were(plants):
    # On some of these plants a smaller eps' costs more than J_bound: the old wording was false there.
    counter = [seed for seed, s, K, x0, c in plants
               if max(_J(s, K, x0, e) for e in np.geomspace(1e-6, s.eps, 12)) > c.J_bound * (1 + 1e-9)]
    assert counter, "expected at least one plant where the bound at eps is exceeded at a smaller eps'"
    for _seed, s, _K, _x0, c in plants:
        line = next(ln for ln in str(c).splitlines() if ln.strip().startswith("J on full plant"))
        assert f"at eps = {s.eps:g}" in line and "for every eps' in (0, " in line, line
        d = c.to_dict()
        assert d["J_bound_eps"] == s.eps and d["J_bound_sup_on_eps_bar"] == c.J_bound_uniform
        assert d["J_bound_interval"] == d["J_bound_certificate_interval"]  # the old name, kept for a release
        uniform = [p for p in c.proven if p["method"] == "lmi-guaranteed-cost-sup"]
        assert uniform and uniform[0]["eps_range"] == [0.0, c.eps_bar_result.value]
