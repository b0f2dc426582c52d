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


def test_section_7_3_output_feedback_in_its_own_loop():
    from sptoolbox.paper import section_7_3

    r, runs = section_7_3(return_runs=True)
    # Section 7.3: the plant of 7.1 at eps = 0.01 with C = [1 1 0 0; 0 0 1 1], x0 = (1, 2, 1, 0)
    assert runs["output"].plant.design.x0.tolist() == PAPER["7.3"]["x0"]
    assert r["K_rel_gap"] < 0.02 and r["stable"]  # measured 0.5 % from Kbar
    loop = r["closed_loop"]
    # "the ADP controller using these estimates maintains closed-loop stability" (Section 7.3, Fig. 12)
    assert loop["stable"] and abs(loop["J_rel_gap"]) < 0.05 and loop["rms_gap"] < 0.05


def test_section_7_3_learns_from_the_papers_07_seconds():
    from sptoolbox.paper import section_7_3

    # Section 7.3: "Data is gathered for 0.7 s" at T = 0.01 s: 70 intervals are enough here too
    r = section_7_3(n_intervals=70)
    assert abs(r["exploration_time_s"] - PAPER["7.3"]["exploration_s"]) < 1e-9
    assert r["K_rel_gap"] < 0.05 and r["stable"] and r["closed_loop"]["stable"]  # measured 2.4 %
