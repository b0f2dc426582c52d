"""The shared checks of sptoolbox._core._checks: the one Hurwitz test, lengths, partitions into clusters."""

import numpy as np
import pytest

from sptoolbox._core._checks import (
    HURWITZ_RTOL,
    check_partition,
    format_agents,
    hurwitz_margin,
    is_hurwitz,
    is_hurwitz_eigenvalues,
)
from sptoolbox.errors import ModelError


def test_hurwitz_margin_is_the_largest_real_part():
    assert hurwitz_margin(np.diag([-1.0, -3.0])) == -1.0
    assert hurwitz_margin(np.zeros((0, 0))) == -np.inf


def test_stable_unstable_and_marginal():
    assert is_hurwitz(np.diag([-1.0, -2.0]))
    assert not is_hurwitz(np.diag([-1.0, 0.5]))
    # A numerically zero eigenvalue is marginal, not stable.
    assert not is_hurwitz(np.diag([-1.0, -1e-15]))
    assert is_hurwitz(np.zeros((0, 0)))


def test_the_verdict_does_not_depend_on_how_far_the_fast_modes_lie():
    # Before: a slow eigenvalue within 1e-9 ||A|| of the axis was "marginal", so a stiff loop (fast modes at
    # -1e12) with a slow mode at -500 was unstable. Now each eigenvalue is judged by its own accuracy.
    assert is_hurwitz(np.diag([-1e12, -2 * HURWITZ_RTOL * 1e12]))
    assert is_hurwitz(np.diag([-1e12, -0.5 * HURWITZ_RTOL * 1e12]))
    assert is_hurwitz(np.diag([-1e12, -0.5]))
    # ... but what round-off of a matrix of that size could produce is still not stable
    assert not is_hurwitz(np.diag([-1e12, -1e-6]))
    assert not is_hurwitz(np.diag([-1e9, 0.0])) and not is_hurwitz(np.diag([-1e9, 1e-12]))
    oscillator = np.zeros((3, 3))
    oscillator[:2, :2] = [[0.0, 1.0], [-1.0, 0.0]]
    oscillator[2, 2] = -1e9
    assert not is_hurwitz(oscillator)  # an undamped pair beside a fast mode
    assert not is_hurwitz(np.array([[0.0, 1.0], [0.0, 0.0]]))  # a Jordan block at 0
    assert not is_hurwitz(np.array([[np.inf, 0.0], [0.0, -1.0]]))


@pytest.mark.parametrize("eps", [1e-2, 1e-6, 1e-8, 1e-10])
def test_the_paper_plant_under_Kbar_is_stable_at_every_small_eps(chow_kokotovic, eps):
    from sptoolbox.reference import closed_loop, slow_lqr, slow_to_full_gain

    s, d = chow_kokotovic.system.with_eps(eps), chow_kokotovic.design
    A = closed_loop(s, slow_to_full_gain(s, slow_lqr(s, d.Q, d.R).K))
    assert np.max(np.linalg.eigvals(A).real) == pytest.approx(-0.5346, abs=3e-3)  # -0.5368 at eps = 0.01
    assert is_hurwitz(A)


def test_eigenvalues_use_the_same_rule():
    assert is_hurwitz_eigenvalues(np.array([-1.0, -2.0 + 1j])) == (True, -1.0)
    stable, margin = is_hurwitz_eigenvalues(np.array([-1.0, -1e-15]))
    assert not stable and margin == -1e-15


def test_check_length():
    import pytest

    from sptoolbox._core._checks import check_length
    from sptoolbox.errors import DimensionError

    check_length(np.zeros(3), 3)
    with pytest.raises(DimensionError, match=r"^Incompatible dimensions of x0; expected \(4,\) but found \(2,\)$"):
        check_length(np.zeros(2), 4)
    with pytest.raises(DimensionError, match=r"of z; expected \(2,\) but found \(2, 1\)"):
        check_length(np.zeros((2, 1)), 2, "z")


def test_check_partition_returns_the_cluster_of_every_agent():
    cluster_of = check_partition([np.array([2, 0]), np.array([1, 3])])
    assert cluster_of.tolist() == [0, 1, 0, 1]
    assert not cluster_of.flags.writeable


@pytest.mark.parametrize(
    "groups, match",
    [
        ([[0, 1], [1, 2]], r"^agent 1 is in cluster 0 and in cluster 1; clusters must not overlap$"),
        ([[0, 1, 1], [2]], r"^agent 1 is twice in cluster 0; clusters must not overlap$"),
        ([[0, 1], [-1]], r"^cluster 1 names agent -1; agent indices start at 0$"),
        ([[0, 1], [3]], r"^cluster 1 names agent 3, but the clusters hold 3 agents, so agents are 0\.\.2: "
                        r"agent\(s\) \[2\] are in no cluster$"),
    ],
)
def test_check_partition_refuses_overlaps_gaps_and_negative_agents(groups, match):
    with pytest.raises(ModelError, match=match):
        check_partition([np.array(g) for g in groups])


def test_check_partition_words_the_unassigned_agents_as_asked():
    with pytest.raises(ModelError, match=r"agent\(s\) \[2\] are missing$"):
        check_partition([np.array([0, 1]), np.array([3])], unassigned="are missing")


def test_format_agents_shortens_long_lists():
    assert format_agents([5, 9, 11]) == "[5, 9, 11]"
    assert format_agents(range(12), limit=3) == "[0, 1, 2, ... (12 agents)]"


# --- unstable_modes: the modes that fail the Hurwitz test, in words --------------------------------------------
def test_unstable_modes_names_the_imaginary_axis_and_the_unstable():
    from sptoolbox._core._checks import unstable_modes

    assert unstable_modes([-1.0, -2.0 + 3.0j, -2.0 - 3.0j]) == ""
    text = unstable_modes([1e-24 + 7.2j, 1e-24 - 7.2j, -1.0])
    assert text == "2 eigenvalue(s) on the imaginary axis (+-7.2j): undamped or integrating modes"
    assert unstable_modes([0.0, 0.5 + 2.0j, 0.5 - 2.0j, -3.0]) == (
        "1 eigenvalue(s) on the imaginary axis (0): undamped or integrating modes; "
        "2 unstable eigenvalue(s) (0.5 +- 2j)")


def test_check_time_grid():
    import numpy as np
    import pytest

    from sptoolbox._core._checks import check_time_grid
    from sptoolbox.errors import DataError

    t = np.arange(11) * 0.1
    assert check_time_grid(t, uniform=True) == pytest.approx(0.1)
    with pytest.raises(DataError, match=r"^t must be strictly increasing; t\[3\] = 0\.2 follows t\[2\] = 0\.2"):
        check_time_grid(np.array([0.0, 0.1, 0.2, 0.2]))
    gap = np.delete(t, 5)
    assert check_time_grid(gap) > 0  # uneven is fine unless uniform is asked for
    with pytest.raises(DataError, match=r"unevenly spaced: .*the worst step is 0\.2 s from t\[4\] = 0\.4"):
        check_time_grid(gap, uniform=True)
    with pytest.raises(DataError, match=r"at least 2 time stamps; got 1"):
        check_time_grid(np.zeros(1))


# --------------------------------------------------------------------------- the verdict and its reason
@pytest.mark.parametrize(("A", "status", "reason"), [
    (np.diag([-1.0, -2.0]), "stable", ""),
    (np.diag([-1.0, 0.5]), "unstable", "1 unstable eigenvalue(s) (0.5)"),
    (np.zeros((2, 2)), "marginal", "2 eigenvalue(s) on the imaginary axis (0)"),
    (np.array([[0.0, 1.0], [-49.0, 0.0]]), "marginal", "2 eigenvalue(s) on the imaginary axis (+-7j)"),
    (np.diag([-1.0, -1e-15]), "marginal", "1 eigenvalue(s) on the imaginary axis"),
    # stable in exact arithmetic, but -1e-6 is inside its error bound 1000 u 1e12 = 0.2: not decidable
    (np.diag([-1e12, -1e-6]), "unresolved", "1 eigenvalue(s) (-1e-06) within round-off of the imaginary axis"),
    # a true zero beside a fast mode: not stable either way, and the reason says both readings
    (np.diag([-1e9, 0.0]), "unresolved", "1 eigenvalue(s) (0) within round-off of the imaginary axis"),
    (np.array([[1.0, np.inf], [0.0, -1.0]]), "unresolved", "the matrix has a non-finite entry"),
])
def test_stability_names_its_status_and_reason(A, status, reason):
    from sptoolbox._core._checks import stability

    v = stability(A)
    assert v.status == status and v.stable == (status == "stable") and bool(v) == v.stable
    assert v.reason.startswith(reason) and (v.reason == "") == (status == "stable")
    assert v.stable == is_hurwitz(A)


def test_a_huge_entry_does_not_overflow_the_eigenvectors():
    # A 1e154 gain: squares of the entries overflow; the slow eigenvalue -1.163 must still be the one named.
    from sptoolbox._core._checks import stability

    A = np.array([[-1e154, 0.4], [-1.93632258e154, -0.388774194]])
    v = stability(A)
    assert v.status == "unresolved" and "(-1.163)" in v.reason


def test_a_matrix_formed_by_cancellation_is_judged_at_the_scale_of_its_terms():
    # -0.9 + 0.3 * 0.9 / 0.3 is a zero that computes as -1.1e-16: alone it is a resolved negative number,
    # but as a Schur complement of terms of size 0.9 it is a zero.
    from sptoolbox._core._checks import stability

    F0 = np.array([[-0.9]]) - np.array([[0.3]]) @ np.linalg.solve(np.array([[-0.3]]), np.array([[0.9]]))
    assert 0 > F0[0, 0] > -1e-15
    assert stability(F0).stable
    assert stability(F0, scale=1.8).status == "marginal"
