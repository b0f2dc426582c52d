"""The paper's Section 7 experiments (sptoolbox.paper): each published number beside ours, with the section."""

from __future__ import annotations

import numpy as np
from numpy.testing import assert_allclose

from sptoolbox.paper import PAPER, section_7_1, section_7_2, table_1


def test_section_7_1():
    r = section_7_1()
    # Section 7.1: Kbar = [3.1623, 1.9962], Jbar = 7.2950
    assert_allclose(r["Kbar"], PAPER["7.1"]["Kbar"], atol=5e-5)
    assert_allclose(r["Jbar"], PAPER["7.1"]["Jbar"], atol=5e-5)
    # The learned gain is within 1 % of Kbar (the paper's is 23.7 % off) and costs less than the paper's K
    assert r["K_rel_gap"] < 0.01
    assert r["J_learned_on_full"] < r["J_paper_K_on_full"]


def test_table_1_counts_and_designs():
    r = table_1()
    # Section 7.1 / Table 1: 25 agents, 5 clusters; unknowns n(n+1)/2 + nm = 950 (full) vs 40 (reduced)
    assert (r["full"]["unknowns"], r["reduced"]["unknowns"]) == (950, 40)
    assert_allclose([r["full"]["min_learning_time_s"], r["reduced"]["min_learning_time_s"]], [9.5, 0.4])
    assert r["full"]["stable"] and r["reduced"]["stable"]
    assert r["reduced"]["learn_s"] < r["full"]["learn_s"]  # same machine, same run: the reduction pays
    # Section 7.1: closed-loop slow poles with Q = 10 I5 are -3.14 ... -3.18
    assert_allclose(sorted(r["slow_poles_Q10"]), sorted(PAPER["7.1"]["network_slow_poles_Q10"]), atol=0.03)


def test_section_7_2_decentralized():
    r = section_7_2()
    # "Ideal decoupled clusters" (Section 7.2): the learner recovers Kbar^alpha = sqrt(10) = 3.1623
    assert_allclose(r["K_alpha_decoupled"], np.sqrt(10), rtol=1e-6)
    # On the coupled network the learned gains track the best block-diagonal gain for the full cost
    assert r["K_rel_gap_structured"] < 0.03
    assert r["J_structured"] <= r["J_learned"] <= r["J_Kbar_alpha"]
