"""The report's rows for Section 7.3 and Table 2 (output feedback): every published number, and each design's status.

The paper publishes settings and figures for its output-feedback experiments, and Table 2's times; a design of
ours that failed is a row of its own with the reason and the measured diagnosis, never a time without a result.
"""

from __future__ import annotations

from typing import Any

from ._constants import PAPER
from ._rows import Row, _fmt, _get, _network_slow_eigenvalues, _rel

__all__ = ["output_rows"]

_DESIGNS = ("full", "reduced")


def output_rows(result: Any) -> list[Row]:
    """Rows of Section 7.3 (SP plant) and Table 2 (network25) for a :class:`~sptoolbox.paper._reproduce.Section7`."""
    return _section_7_3_rows(result) + _table_2_rows(result)


def _loop_text(loop: dict[str, Any] | None) -> str:
    if loop is None:
        return "not simulated"
    verdict = "stable" if loop["stable"] else "NOT stable"
    J, J_sf = loop["J"], loop["J_state_feedback"]
    return f"{verdict}; J {_fmt(J)} vs {_fmt(J_sf)} with the true state"


def _section_7_3_rows(result: Any) -> list[Row]:
    p73 = PAPER["7.3"]
    s73 = result.numbers.get("7.3")
    if s73 is None:
        why = result.skipped.get("7.3", "not run")
        return [Row("7.3", "data gathered for learning", f"{p73['exploration_s']:g} s", "not run", "-", why)]
    loop = s73["closed_loop"]
    rel = None if loop is None or loop["J_rel_gap"] == "inf" else loop["J_rel_gap"]
    return [
        Row("7.3", "data gathered for learning", f"{p73['exploration_s']:g} s", f"{s73['exploration_time_s']:.3g} s",
            _rel(s73["exploration_time_s"], p73["exploration_s"]),
            "Ours: the learner's record rule (enough for the band to resolve the unknowns, at least 2,000 intervals); "
            "the paper's 0.7 s also learns here (tests/test_paper.py), less accurately. The learning interval is "
            f"the paper's {p73['interval_s']:g} s."),
        Row("7.3", "learned gain from the estimate (Fig. 9)", "not published", _fmt(s73["K_learned"]),
            f"{100 * s73['K_rel_gap']:.2g} % from Kbar",
            f"Observer prior: {s73['prior']}. The paper shows the convergence only; Kbar = {_fmt(s73['Kbar'], 5)}."),
        Row("7.3", "estimation error (Figs. 10-11)", "\"small\"",
            f"RMS slow {_fmt(s73['rms_error_slow'], 3)}, fast {_fmt(s73['rms_error_fast'], 3)}", "-",
            "Over the learning window, after the observer's transient is dropped (docs/output.md)."),
        Row("7.3", "closed loop with the observer in it (Fig. 12)", "stable (Theorem 4)", _loop_text(loop),
            "-" if rel is None else f"J {100 * rel:+.2g} %",
            "u = -K T x_hat with the observer online (CasADi CVODES), from x0 = (1, 2, 1, 0) with the observer "
            "started from zero, against the same gain on the true slow state"
            + ("" if loop is None else f"; horizon {loop['horizon']:g} s, slow-state RMS gap "
               f"{_fmt(loop['rms_gap'], 3)}") + "."),
    ]


#: Table 2's designs: (key in ``table_2()``, label, the paper's design whose numbers it is compared with).
_ROWS = (("full", "full output feedback", "full"),
         ("full_shaped", "full output feedback, shaped exploration", "full"),
         ("reduced", "reduced output feedback", "reduced"))


def _status_text(row: dict[str, Any] | None) -> str:
    if row is None:
        return "not run"
    if row.get("status") == "not run":
        return "not run (" + (row.get("error") or "") + ")"
    if row.get("status") == "failed":
        error = row.get("error") or ""
        if "is indefinite" in error:
            return "FAILED: P_0 indefinite (the first policy evaluation, on the estimate)"
        return "FAILED: " + error.split(": ", 1)[-1][:120]
    stable = "stabilizes the plant" if row.get("stable") else "does NOT stabilize the plant"
    ratio, gap = row.get("J_ratio"), row.get("K_rel_gap")
    cost = "" if ratio is None else f", cost {ratio:.3f} x the reference's"
    k = "K" if gap is None else f"K {100 * gap:.2g} %"
    text = f"learns: {k} from the reference{cost}, {stable}"
    unc = row.get("uncertainty") or {}
    if row.get("trustworthy") is False:
        text += (f"; FRAGILE: refitted without one of its {unc.get('n_blocks')} blocks of data, it fails"
                 if unc.get("failed") else
                 f"; uncertain: jackknife spread {100 * float(unc.get('K_rel', 0)):.2g} % of K")
    return text


def _diagnosis_text(row: dict[str, Any]) -> str:
    d = row.get("diagnosis")
    if not d:
        return f"Learning failed: {row.get('error')}"
    cond = f"{d['true_state_condition']:.2g}"
    text = ("Measured on the same record: with the true state instead of the estimate the design learns "
            + ("" if d["true_state_K_rel_gap"] is None else f"(K {d['true_state_K_rel_gap']:.2g} from the full LQR) ")
            + f"from a data matrix of condition {cond}; the estimate is {100 * d['error_relative']:.2g} % off (RMS), "
            f"and the learner tolerates only {100 * d['tolerated_error_relative']:.2g} % of that kind of error "
            "(the observer's own error scaled down until the refit learns a stabilizing gain)")
    if d.get("P0_min_eig_estimate") is not None:
        text += (f"; from the estimate, P_0's smallest eigenvalue is {d['P0_min_eig_estimate']:.3g} against "
                 f"{d['P0_min_eig_true']:.3g} for the true P_0")
    return text + ". The estimation error, not the behaviour gain or the transient, is at fault (docs/output.md)."


def _reference_text(key: str, row: dict[str, Any]) -> str:
    if key == "reduced":
        return "Reference: the aggregate slow model's Kbar."
    if key == "full":
        return "Reference: the full LQR."
    gain = row.get("within_cluster_gain")
    cond = row.get("condition")
    return ("Not in the paper: the full design with its exploration "
            + ("" if gain is None else f"{gain:g} times ")
            + "stronger within clusters than across (within_cluster_gain) and "
            + ("" if row.get("n_intervals") is None else f"{row['n_intervals']:,} ") + "intervals"
            + ("" if cond is None else f"; data matrix condition {cond:.2g}")
            + ". Reference: the full LQR (docs/output.md).")


def _table_2_rows(result: Any) -> list[Row]:
    published = PAPER["table_2"]
    t2 = result.numbers.get("table_2")
    if t2 is None:
        why = result.skipped.get("table_2", "not run")
        return [Row("Table 2", f"{label}, {design}", f"{published[key][design]:g} s", "not run", "-", why)
                for key, label in (("min_learning_time_s", "ideal min. learning time"), ("cpu_s", "CPU time"))
                for design in _DESIGNS]
    designs = [(key, label, paper_key) for key, label, paper_key in _ROWS if key in t2]
    rows = []
    for key, label, paper_key in designs:
        row = t2[key] or {}
        pub = (f"learns (Fig. {13 if paper_key == 'full' else 14})" if key != "full_shaped"
               else "- (not in the paper)")
        why = _diagnosis_text(row) if row.get("status") == "failed" else _reference_text(key, row)
        rows.append(Row("Table 2", f"status, {label}", pub, _status_text(row), "-", why))
    for metric, name in (("min_learning_time_s", "ideal min. learning time"), ("exploration_time_s", "learning time"),
                         ("cpu_s", "CPU time")):
        pub_metric = "exploration_s" if metric == "exploration_time_s" else metric
        for key, label, paper_key in designs:
            if key == "full_shaped" and metric == "min_learning_time_s":
                continue  # (the unshaped full design's count: the same number)
            row = t2.get(key) or {}
            ours = row.get(metric)
            # The paper has no shaped design: its full design's numbers are named in the why, not compared.
            pub = None if key == "full_shaped" else _get(published, pub_metric, paper_key)
            failed = row.get("status") == "failed"
            if ours is None:
                text = {"failed": "none (learning failed)", "not run": "not run"}.get(row.get("status"), "-")
            else:
                text = f"{ours:.3g} s" + (" until it failed" if failed and metric == "cpu_s" else "")
            if metric == "min_learning_time_s":
                why = "From sptoolbox.paper.table_2; our unknown count as in Table 1 (a count, not a measurement)."
            elif metric == "exploration_time_s":
                n = row.get("n_intervals")
                why = ("Exploration recorded after the discard window" + ("" if n is None else f": {n:,} intervals "
                       "of 0.01 s") + " (the paper explores about 20 s for the full design and 1 s for the reduced "
                       "one).")
            else:
                why = ("Simulate, observe, learn" + (" and fail" if failed else "") + "; one run, process CPU time, "
                       "the observer-in-the-loop run left out. Different machines and languages: compare ratios.")
            if key == "full_shaped":
                why += (" Not in the paper (its full design: "
                        f"{_fmt(_get(published, pub_metric, 'full'))} s).")
            rows.append(Row("Table 2", f"{name}, {label}", "-" if pub is None else f"{_fmt(pub)} s", text,
                            "-" if metric == "cpu_s" or ours is None or (failed and metric != "min_learning_time_s")
                            else _rel(ours, pub), why))
    for key, label, _ in designs:
        row = t2.get(key) or {}
        if row.get("status") != "ok":
            continue
        what = "u = -M K T x_hat" if key == "reduced" else "u = -K x_hat"
        truth = "the true cluster averages" if key == "reduced" else "the true state"
        rows.append(Row("Table 2", f"{label.replace('output feedback', 'design')} with the observer in the loop",
                        "stable (Theorem 4)", _loop_text(row.get("closed_loop")), "-",
                        f"{what} with the network observer online, against the same gain on {truth}. J is each "
                        "design's own cost over the loop's horizon (" + ("Q, R on the cluster averages and inputs"
                                                                         if key == "reduced" else
                                                                         "Q_full, R_full on all 25 agents and inputs")
                        + "): compare it with the line's own true-state J, not across designs (docs/output.md)."))
    p73 = PAPER["7.3"]["network_slow_eigenvalues"]
    ours = [v for v in _network_slow_eigenvalues() if abs(v) > 1e-9]
    rows.append(Row("Table 2", "network slow eigenvalues (nonzero)", _fmt(p73, 3), _fmt(ours, 3),
                    _rel(sorted(ours), sorted(p73)),
                    "Section 7.3 uses \"slightly different couplings\" than 7.1 without publishing them; we reuse "
                    "network25 (fitted to Section 7.1's eigenvalues)."))
    return rows
