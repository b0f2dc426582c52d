"""The paper reproduction report behind ``sptoolbox reproduce``: Section 7 rerun, "paper vs sptoolbox" tables.

:func:`run_section_7` reruns the experiments through :mod:`sptoolbox.paper` (``section_7_1``, ``table_1``,
``section_7_2`` and ``table_2`` when that function exists), :func:`comparison_rows` sets every published number
beside ours with the difference and, where the paper's inputs are unpublished, why they differ, and
:func:`write_report` writes ``report.md``, ``report.html`` and the figures into a new directory atomically.
"""

from __future__ import annotations

import dataclasses
import html
import json
import math
import os
import platform
import re
import shutil
import tempfile
import time
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from ..errors import DataError, SptoolboxError, WriteError
from ._output_rows import output_rows
from ._report_figures import Figure, draw_figures
from ._rows import Row, _fmt, _gap, _get, _network_slow_eigenvalues, _ratio, _rel, _spread

__all__ = ["Row", "Section7", "run_section_7", "comparison_rows", "write_report", "check_output_dir",
           "REPORT_FILES"]

#: Files every report directory holds (a directory with one of them counts as a previous report).
REPORT_FILES = ("report.md", "report.html")
#: The list of the files a report consists of, written with it: ``--force`` replaces a folder only when it holds
#: nothing else (a report from before the manifest: only the two pages and ``figures/*.png``).
MANIFEST = ".sptoolbox-report.json"
_PROGRESS = Callable[[str], None]


@dataclasses.dataclass
class Section7:
    """Numbers and learning runs of one rerun of Section 7 (what :func:`run_section_7` returns).

    Attributes
    ----------
    numbers : dict
        Per experiment (``"7.1"``, ``"7.1_eps0.001"``, ``"table_1"``, ``"7.2"``, ``"7.2_default"``,
        ``"table_2"``), the dict returned by the :mod:`sptoolbox.paper` function; missing when not run.
    runs : dict
        :class:`~sptoolbox.experiment.LearningRun` objects the figures are drawn from.
    quick : bool
    seconds : dict
        Wall-clock seconds per experiment.
    skipped : dict
        Experiment -> why it was not run.
    """

    numbers: dict[str, Any]
    runs: dict[str, Any]
    quick: bool
    seconds: dict[str, float]
    skipped: dict[str, str]


# ------------------------------------------------------------------------------------------------ computing
def run_section_7(*, quick: bool = False, seed: int = 0, progress: _PROGRESS | None = None) -> Section7:
    """Rerun the paper's Section 7 through :mod:`sptoolbox.paper`.

    Parameters
    ----------
    quick : bool
        Less data and no full-state 25-agent design (about ten times faster; for tests): Section 7.1 learns from
        300 intervals instead of 2,000, Table 1 runs the reduced design only, Section 7.2 only with the paper's
        0.2 s of exploration.
    seed : int
        Seed of every exploration design.
    progress : callable, optional
        Called with a short message before each experiment.

    Returns
    -------
    Section7
    """
    from .. import paper  # the package, not _section7: tests and users patch its public functions
    from ..experiment import LearningSettings, run_network_learning
    from ..models import load_model

    say = progress or (lambda _msg: None)
    numbers: dict[str, Any] = {}
    runs: dict[str, Any] = {}
    seconds: dict[str, float] = {}
    skipped: dict[str, str] = {}
    n71 = 300 if quick else 2000

    def timed(key: str, what: str, func: Callable[[], Any]) -> Any:
        say(what)
        t0 = time.perf_counter()
        value = func()
        seconds[key] = time.perf_counter() - t0
        return value

    numbers["7.1"], r = timed("7.1", "Section 7.1: Chow-Kokotovic plant, eps = 0.01",
                              lambda: paper.section_7_1(seed=seed, n_intervals=n71, return_runs=True))
    runs["7.1"] = r["slow"]
    numbers["7.1_eps0.001"], r = timed("7.1_eps0.001", "Section 7.1: the same plant at eps = 0.001",
                                       lambda: paper.section_7_1(eps=0.001, seed=seed, n_intervals=n71,
                                                                 return_runs=True))
    runs["7.1_eps0.001"] = r["slow"]
    designs = ("reduced",) if quick else ("full", "reduced")
    if quick:
        skipped["table_1_full"] = "--quick skips the full-state 25-agent design (950 unknowns, about 10 s)"
    numbers["table_1"], r = timed("table_1", "Table 1: network25, full-state vs reduced design",
                                  lambda: paper.table_1(seed=seed, designs=designs, return_runs=True))
    runs.update({f"table_1_{k}": v for k, v in r.items()})

    def network_q_runs() -> list[Any]:
        plant = load_model("network25")
        out = []
        for q in (10.0, 1000.0):
            design = dataclasses.replace(plant.design, Q=q * np.eye(plant.network.n_clusters))
            out.append(run_network_learning(dataclasses.replace(plant, design=design), "central",
                                            LearningSettings(seed=seed, n_intervals=1900)))
        return out

    runs["network_Q10"], runs["network_Q1000"] = timed("network_Q", "Section 7.1: network25 with Q = 10 I, 1000 I",
                                                       network_q_runs)
    # The paper explores for 0.2 s (20 intervals of 0.01 s); the toolbox default is 2,000 intervals.
    numbers["7.2"], r = timed("7.2", "Section 7.2: decentralized design, 0.2 s of exploration",
                              lambda: paper.section_7_2(seed=seed, n_intervals=20, return_runs=True))
    runs["7.2_actual"], runs["7.2_decoupled"] = r["actual"], r["decoupled"]
    if quick:
        skipped["7.2_default"] = "--quick runs Section 7.2 with the paper's 0.2 s of exploration only"
    else:
        numbers["7.2_default"] = timed("7.2_default", "Section 7.2: decentralized design, 20 s of exploration",
                                       lambda: paper.section_7_2(seed=seed))

        def varying_q() -> Any:
            plant = load_model("network25")
            q = tuple(np.array([[v]]) for v in (1.0, 10.0, 100.0, 1000.0, 10000.0))
            design = dataclasses.replace(plant.design, Q_cluster=q)
            return run_network_learning(dataclasses.replace(plant, design=design), "decentral",
                                        LearningSettings(seed=seed, n_intervals=20))

        runs["7.2_varying_Q"] = timed("7.2_varying_Q", "Section 7.2: decentralized design, Q^alpha = 1 ... 1e4",
                                      varying_q)
    numbers["7.3"], r = timed("7.3", "Section 7.3: output feedback on the Chow-Kokotovic plant, observer in the loop",
                              lambda: paper.section_7_3(seed=seed, return_runs=True))
    runs["7.3"] = r["output"]
    table_2 = getattr(paper, "table_2", None)
    if quick and table_2 is not None:
        skipped["table_2_full_shaped"] = ("--quick skips Table 2's full design with shaped exploration (240 s of "
                                          "exploration observed, about a minute)")
    if table_2 is None:
        skipped["table_2"] = "sptoolbox.paper has no table_2 in this build (it needs the output-feedback module)"
    else:
        t2 = timed("table_2", "Table 2: output feedback, full vs reduced", _call_table_2(table_2, quick, seed))
        if isinstance(t2, tuple):
            t2, t2_runs = t2
            runs.update({f"table_2_{k}": v for k, v in t2_runs.items()})
        numbers["table_2"] = t2
    return Section7(numbers=numbers, runs=runs, quick=quick, seconds=seconds, skipped=skipped)


def _call_table_2(func: Callable[..., Any], quick: bool, seed: int) -> Callable[[], Any]:
    """``paper.table_2`` with the keywords it accepts (its signature belongs to the output-feedback module)."""
    import inspect

    params = inspect.signature(func).parameters
    kwargs: dict[str, Any] = {}
    if "seed" in params:
        kwargs["seed"] = seed
    if "quick" in params:
        kwargs["quick"] = quick
    if "return_runs" in params:
        kwargs["return_runs"] = True
    return lambda: func(**kwargs)


# ------------------------------------------------------------------------------------------------ comparison
def comparison_rows(result: Section7) -> list[Row]:
    """Every published number of Section 7 beside ours (docs/theory/index.md#paper-numbers lists them).

    Parameters
    ----------
    result : Section7

    Returns
    -------
    list of Row
    """
    from ._constants import PAPER

    rows: list[Row] = []
    n = result.numbers
    s71 = n["7.1"]
    p71 = PAPER["7.1"]
    rows += [
        Row("7.1", "ideal reduced gain Kbar", _fmt(p71["Kbar"], 5), _fmt(s71["Kbar"], 5),
            _rel(s71["Kbar"], p71["Kbar"]),
            "Same plant and weights (Chow & Kokotovic 1976, Q = 10 I2, R = 1): the slow ARE is reproduced to the "
            "printed digits."),
        Row("7.1", "ideal cost Jbar = y0' Pbar y0", _fmt(p71["Jbar"], 5), _fmt(s71["Jbar"], 5),
            _rel(s71["Jbar"], p71["Jbar"]), "Same as above, y0 = [1, 2]."),
        Row("7.1", "learned slow gain K (eps = 0.01)", _fmt(p71["K"]), _fmt(s71["K_learned"]),
            _rel(s71["K_learned"], p71["K"]),
            f"The paper's exploration signal and K0 are unpublished. Ours is a sum of sinusoids well below the fast "
            f"bandwidth (docs/theory/algorithm-1.md#exploration-band) with the boundary layer discarded "
            f"(docs/theory/algorithm-1.md#boundary-layer), {s71['K_rel_gap'] * 100:.2g} % from Kbar; the paper's gain "
            f"is {100 * _gap(p71['K'], s71['Kbar']):.1f} % from Kbar. Theorem 2 bounds the gap only as O(eps); "
            "on this plant a band reaching toward the fast modes biases K by tens of percent, and so does keeping "
            "the initial boundary layer in a short record (measured in docs/theory/algorithm-1.md#exploration-band "
            "and #boundary-layer), the likely causes of the paper's error."),
        Row("7.1", "cost J of the learned gain", _fmt(p71["J"]), _fmt(s71["J_learned_on_full"]),
            _rel(s71["J_learned_on_full"], p71["J"]),
            f"Ours is the exact cost on the full eps-plant from x0 = [1, 2, 1, 0] (Lyapunov equation). The paper does "
            f"not say how it computed 7.72: its own K costs {s71['J_paper_K_on_full']:.4f} on the full plant, and "
            f"Kbar costs {s71['J_Kbar_on_full']:.4f}."),
    ]
    t1 = n["table_1"]
    net_eigs = _network_slow_eigenvalues()
    rows += [
        Row("7.1", "network slow eigenvalues", _fmt(p71["network_slow_eigenvalues"]), _fmt(net_eigs),
            _rel(net_eigs, p71["network_slow_eigenvalues"]),
            "The coupling weights are unpublished: network25 (25 agents, 5 clusters of 5, F = 0) was fitted to "
            "these eigenvalues, so this agreement holds by construction and checks the fit only."),
        Row("7.1", "closed-loop slow poles, Q = 10 I5", _fmt(p71["network_slow_poles_Q10"], 3),
            _fmt(sorted(t1["slow_poles_Q10"]), 3),
            _rel(sorted(t1["slow_poles_Q10"]), sorted(p71["network_slow_poles_Q10"])),
            "Poles of As - Bs Kbar of the aggregate slow model on network25 (compared sorted; the paper lists "
            f"them in its own order); the learned centralized gain is {_fmt(_get(t1, 'reduced', 'K_rel_gap'), 2)} "
            "from that Kbar. Both lie near -sqrt(10) = -3.162: the paper's within "
            f"{_spread(p71['network_slow_poles_Q10'])}, ours within {_spread(t1['slow_poles_Q10'])}; the spread "
            "comes from the inter-cluster couplings, "
            "which differ."),
    ]
    pt1 = PAPER["table_1"]
    full, red = t1.get("full"), t1.get("reduced")
    not_run = "not run (--quick)"
    rows += [
        Row("Table 1", "ideal min. learning time, full state (T = 0.01 s)", f"{pt1['min_learning_time_s']['full']} s",
            f"{full['min_learning_time_s']:.2f} s" if full else not_run,
            _rel(full["min_learning_time_s"], pt1["min_learning_time_s"]["full"]) if full else "-",
            "The fewest intervals the rank condition allows, times T. The paper counts 3 n^2 = 1,875 unknowns "
            "(r^2 + 2 r^2); with P symmetric there are n(n+1)/2 + n m = 950. A definition, not a measurement."),
        Row("Table 1", "ideal min. learning time, reduced (T = 0.01 s)",
            f"{pt1['min_learning_time_s']['reduced']} s", f"{red['min_learning_time_s']:.2f} s",
            _rel(red["min_learning_time_s"], pt1["min_learning_time_s"]["reduced"]),
            "75 unknowns in the paper's count, 40 in ours (r(r+1)/2 + r m with r = m = 5)."),
        Row("Table 1", "CPU time, full-state design", f"{pt1['cpu_s']['full']} s",
            f"{full['cpu_s']:.2f} s" if full else not_run, "-",
            "Different machines and languages (the paper's MATLAB vs this toolbox's numpy): only the ratio "
            f"compares. Ours: simulate + learn on {t1['n_intervals']} intervals, one run, process CPU time."),
        Row("Table 1", "CPU time, reduced design", f"{pt1['cpu_s']['reduced']} s", f"{red['cpu_s']:.3f} s", "-",
            "As above, same data length as the full-state design."),
        Row("Table 1", "CPU ratio full / reduced", _ratio(pt1["cpu_s"]["full"], pt1["cpu_s"]["reduced"]),
            _ratio(full["cpu_s"], red["cpu_s"]) if full else not_run, "-",
            "The reduction pays in both. CPU time on a shared machine varies from run to run (the reduced "
            "design's fraction of a second most), so the ratio is a rough one; benchmarks/ measures it properly."),
    ]
    s72 = n["7.2"]
    p72 = s72["paper"]
    rows += [
        Row("7.2", "decoupled Kbar^alpha (every cluster)", _fmt(p72["Kbar_alpha"], 5),
            _fmt(s72["K_alpha_decoupled"], 5), _rel(s72["K_alpha_decoupled"], [p72["Kbar_alpha"]] * 5),
            "Learned on network25 with its inter-cluster links removed (the paper's ideal decoupled clusters): "
            "sqrt(10), as the paper says."),
        Row("7.2", "learned K^alpha on the actual network", _fmt(p72["K_alpha"], 4), _fmt(s72["K_alpha"], 4),
            _rel(s72["K_alpha"], p72["K_alpha"]),
            f"Different networks (weights unpublished). Ours are {100 * _gap(s72['K_alpha'], [math.sqrt(10)] * 5):.1f} "
            f"% from sqrt(10) (the paper's {100 * _gap(p72['K_alpha'], [math.sqrt(10)] * 5):.1f} %) and "
            f"{100 * s72['K_rel_gap_structured']:.1f} % from the best block-diagonal gain for the full network cost "
            f"{_fmt(s72['K_alpha_structured'], 4)} (CasADi + IPOPT), which is what Algorithm 3 approaches: each "
            "cluster also sees its neighbours through the couplings (Theorem 6: K^alpha = Kbar^alpha + O(eps)). "
            "network25 matches the paper's slow eigenvalues, not its weights; its couplings shift the gains more."),
        Row("7.2", "exploration time", f"{p72['exploration_s']} s", f"{s72['exploration_s']:.2g} s", "exact",
            "We use the paper's 0.2 s (20 intervals); two unknowns per cluster need only two."),
    ]
    if "7.2_default" in n:
        d = n["7.2_default"]
        rows.append(Row("7.2", "learned K^alpha with 20 s of exploration", _fmt(p72["K_alpha"], 4),
                        _fmt(d["K_alpha"], 4), _rel(d["K_alpha"], p72["K_alpha"]),
                        f"The toolbox default (2,000 intervals): {100 * d['K_rel_gap_structured']:.2f} % from the "
                        "best block-diagonal gain; more data moves the gains little."))
    rows += [
        Row("7.2", "Jbar^alpha, decoupled clusters", _fmt(p72["Jbar_alpha"], 4),
            _fmt(math.sqrt(10) * np.square(s72["y0_alpha_inferred"]), 4), "by construction",
            "The initial state is unpublished. With y' = u_tilde per decoupled cluster, Jbar^alpha = sqrt(10) "
            f"(y0^alpha)^2 gives the cluster averages y0 = {_fmt(s72['y0_alpha_inferred'], 3)} (signs taken "
            "positive, every agent at its cluster's average): this row only checks that inversion."),
        Row("7.2", "J^alpha of the learned gains, actual network", _fmt(p72["J_alpha"], 4),
            _fmt(s72["J_alpha_inferred_x0"], 4), _rel(s72["J_alpha_inferred_x0"], p72["J_alpha"]),
            "Per-cluster cost on the coupled network (Lyapunov equation) from the inferred initial state; our "
            "network and the unknown signs and intra-cluster spread of x0 account for the difference."),
    ]
    rows += output_rows(result)
    return rows


# ------------------------------------------------------------------------------------------------ documents
def _blocks(result: Section7, rows: Sequence[Row], figures: Sequence[Figure]) -> list[tuple[Any, ...]]:
    import sptoolbox

    total = sum(result.seconds.values())
    blocks: list[tuple[Any, ...]] = [
        ("h1", "sptoolbox: the paper's Section 7, rerun"),
        ("p", "Mukherjee, Bai & Chakrabortty, \"Reduced-Dimensional Reinforcement Learning Control using Singular "
              "Perturbation Approximations\", Section 7, rerun by `sptoolbox reproduce` through `sptoolbox.paper`. "
              "Every published number is set beside ours; where the paper's inputs (exploration signals, "
              "initial gains, network weights, initial states) are unpublished the last column says what we used "
              "instead and what the comparison means."),
        ("p", f"sptoolbox {sptoolbox.__version__}, Python {platform.python_version()}, numpy {np.__version__}, "
              f"{os.cpu_count()} CPU(s); " + ("**quick mode** (less data, no full-state 25-agent design); "
                                               if result.quick else "") +
              f"{total:.1f} s of computation, " + time.strftime("%Y-%m-%d %H:%M:%S %Z") + "."),
    ]
    if result.skipped:
        blocks.append(("ul", [f"not run: {k}: {v}" for k, v in result.skipped.items()]))
    headers = ("quantity", "paper", "sptoolbox", "difference", "why")
    groups = {"7.1": "Section 7.1: centralized state feedback (Chow-Kokotovic plant and network25)",
              "Table 1": "Table 1: full-state vs reduced-dimensional design, 25 agents",
              "7.2": "Section 7.2: cluster-wise decentralized design (Algorithm 3)",
              "7.3": "Section 7.3: output feedback on the Chow-Kokotovic plant (Algorithm 2)",
              "Table 2": "Table 2: output feedback, 25 agents"}
    fig_of = {"7.1": ["7.1", "7.1 network"], "Table 1": ["Table 1"], "7.2": ["7.2"], "7.3": ["7.3"],
              "Table 2": ["Table 2"]}
    for key, title in groups.items():
        blocks.append(("h2", title))
        blocks.append(("table", headers, [(r.quantity, r.paper, r.ours, r.difference, r.why)
                                          for r in rows if r.section == key]))
        for section, name, caption in figures:
            if section in fig_of.get(key, []):
                # A figure whose experiment did not run is said so where it would stand, not dropped.
                blocks.append(("figure", f"figures/{name}", caption) if name else ("p", f"*{caption}*"))
    blocks.append(("h2", "Run times"))
    blocks.append(("table", ("experiment", "seconds"), [(k, f"{v:.2f}") for k, v in result.seconds.items()]
                   + [("total", f"{total:.2f}")]))
    return blocks


def _md_cell(text: str) -> str:
    return str(text).replace("|", "\\|").replace("\n", " ")


def render_markdown(blocks: Sequence[tuple[Any, ...]]) -> str:
    """Markdown of the report blocks (``h1``, ``h2``, ``p``, ``ul``, ``table``, ``figure``)."""
    out: list[str] = []
    for block in blocks:
        kind = block[0]
        if kind == "h1":
            out.append(f"# {block[1]}\n")
        elif kind == "h2":
            out.append(f"## {block[1]}\n")
        elif kind == "p":
            out.append(f"{block[1]}\n")
        elif kind == "ul":
            out.append("\n".join(f"- {item}" for item in block[1]) + "\n")
        elif kind == "table":
            headers, body = block[1], block[2]
            lines = ["| " + " | ".join(headers) + " |", "|" + "---|" * len(headers)]
            lines += ["| " + " | ".join(_md_cell(c) for c in row) + " |" for row in body]
            out.append("\n".join(lines) + "\n")
        elif kind == "figure":
            out.append(f"![{_md_cell(block[2])}]({block[1]})\n\n*{block[2]}*\n")
    return "\n".join(out)


def _inline_html(text: str) -> str:
    escaped = html.escape(str(text), quote=False)
    escaped = re.sub(r"\*\*(.+?)\*\*", r"<strong>\1</strong>", escaped)
    return re.sub(r"`([^`]+)`", r"<code>\1</code>", escaped)


_CSS = """body{font-family:system-ui,sans-serif;max-width:72rem;margin:2rem auto;padding:0 1rem;line-height:1.45}
table{border-collapse:collapse;margin:1rem 0;font-size:.9rem}th,td{border:1px solid #bbb;padding:.3rem .5rem;
vertical-align:top;text-align:left}th{background:#eef}td:nth-child(2),td:nth-child(3),td:nth-child(4){
white-space:nowrap}figure{margin:1.5rem 0}img{max-width:100%;height:auto}figcaption{font-size:.9rem;color:#333}
code{background:#f4f4f4;padding:0 .2rem}"""


def render_html(blocks: Sequence[tuple[Any, ...]]) -> str:
    """A self-contained HTML page of the report blocks (figures referenced by relative path)."""
    title = next((b[1] for b in blocks if b[0] == "h1"), "sptoolbox report")
    body: list[str] = []
    for block in blocks:
        kind = block[0]
        if kind in ("h1", "h2"):
            body.append(f"<{kind}>{_inline_html(block[1])}</{kind}>")
        elif kind == "p":
            body.append(f"<p>{_inline_html(block[1])}</p>")
        elif kind == "ul":
            body.append("<ul>" + "".join(f"<li>{_inline_html(i)}</li>" for i in block[1]) + "</ul>")
        elif kind == "table":
            head = "".join(f"<th>{_inline_html(h)}</th>" for h in block[1])
            rows = "".join("<tr>" + "".join(f"<td>{_inline_html(c)}</td>" for c in row) + "</tr>" for row in block[2])
            body.append(f"<table><thead><tr>{head}</tr></thead><tbody>{rows}</tbody></table>")
        elif kind == "figure":
            src = html.escape(block[1])
            body.append(f'<figure><img src="{src}" alt="{html.escape(block[2])}">'
                        f"<figcaption>{_inline_html(block[2])}</figcaption></figure>")
    return (f"<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n<title>{html.escape(title)}"
            f"</title>\n<style>{_CSS}</style>\n</head>\n<body>\n" + "\n".join(body) + "\n</body>\n</html>\n")


# ------------------------------------------------------------------------------------------------ writing
def check_output_dir(out: str | os.PathLike[str], *, force: bool) -> Path:
    """Refuse an output directory that would lose something: call before computing (and again when writing).

    A missing or empty directory is fine. An existing report (a directory holding ``report.md`` or
    ``report.html``, the manifest ``.sptoolbox-report.json`` the toolbox writes beside them, and nothing but the
    files it lists) is replaced only with ``force``. Anything else (a file, a directory of other files, a
    report.md without the manifest, a report with other files beside it) is refused even with ``force``, so
    ``--force`` never deletes what the toolbox did not write.

    Raises
    ------
    DataError
        The directory cannot be used (a bad-input error: exit status 2 on the command line).
    """
    path = Path(out)
    if path.is_symlink():
        raise DataError(f"{path} is a symbolic link; give the folder it points to, or another --out")
    if path.exists() and not path.is_dir():
        raise DataError(f"{path} exists and is not a directory; choose another --out")
    cwd = Path.cwd().resolve()
    if path.exists() and (path.resolve() == cwd or path.resolve() in cwd.parents):
        raise DataError(f"{path} is the current folder (or holds it), which cannot be replaced; give a subfolder "
                        "as --out")
    if path.is_dir() and any(path.iterdir()):
        if not any((path / f).exists() for f in REPORT_FILES):
            raise DataError(f"{path} is a non-empty directory without a report (report.md); refusing to replace it "
                            "even with --force: choose another --out")
        # Only a folder the toolbox wrote is replaced: its manifest lists the report's files. A report.md without
        # one may be the user's own (a campaign lost a thesis chapter named report.md to --force).
        listed = _manifest(path)
        if listed is None:
            raise DataError(f"{path} holds {', '.join(f for f in REPORT_FILES if (path / f).exists())} but no "
                            f"{MANIFEST} (the list of files `sptoolbox reproduce` writes): it may not be a report "
                            "of this toolbox, so it is not replaced even with --force; remove it yourself or choose "
                            "another --out")
        # The whole folder is replaced, so it may hold nothing but what the report wrote.
        others = _not_report_files(path, listed)
        if others:
            raise DataError(f"{path} holds a report and other files ({', '.join(others[:3])}"
                            f"{', ...' if len(others) > 3 else ''}); refusing to replace it even with --force: "
                            "move them or choose another --out")
        if not force:
            raise DataError(f"{path} already holds a report; use --force to replace it")
    parent = path.resolve().parent
    if not parent.is_dir():
        raise DataError(f"the parent folder of {path} does not exist")
    if not os.access(parent, os.W_OK | os.X_OK):
        raise DataError(f"cannot write in {parent} (the folder that will hold {path.name}); choose another --out")
    return path


def _manifest(path: Path) -> set[str] | None:
    """The files listed in ``path``'s manifest, or None without a readable one."""
    try:
        data = json.loads((path / MANIFEST).read_text(encoding="utf-8"))
        files = data["files"]
        if data.get("written_by") != "sptoolbox reproduce" or not all(isinstance(f, str) for f in files):
            return None
        return set(files)
    except (OSError, ValueError, KeyError, TypeError, AttributeError):
        return None


def _not_report_files(path: Path, listed: set[str]) -> list[str]:
    """What ``path`` holds beyond the files its manifest ``listed`` (relative paths; folders end with ``/``)."""
    others = []
    for p in sorted(path.rglob("*")):
        rel = p.relative_to(path).as_posix()
        if rel == MANIFEST or (p.is_dir() and not p.is_symlink() and rel == "figures"):
            continue
        if p.is_symlink() or not (p.is_file() or p.is_dir()):
            others.append(rel)
        elif p.is_dir():
            others.append(rel + "/")
        elif rel not in listed:
            others.append(rel)
    return others


def write_report(result: Section7, out: str | os.PathLike[str], *, force: bool = False) -> dict[str, Any]:
    """Write ``report.md``, ``report.html`` and ``figures/`` into ``out``, atomically.

    Everything is written into a temporary directory next to ``out``, which is then renamed into place (an
    existing report is moved aside first and removed only after the rename succeeded), so ``out`` never holds
    a half-written report.

    Parameters
    ----------
    result : Section7
    out : str or path
        The report directory.
    force : bool
        Replace an existing report (see :func:`check_output_dir`).

    Returns
    -------
    dict
        ``out``, ``files`` (relative paths), ``rows`` (list of dicts of :class:`Row`), ``skipped``, ``quick``,
        ``seconds``.
    """
    path = check_output_dir(out, force=force)
    parent = path.resolve().parent
    tmp = Path(tempfile.mkdtemp(prefix=f".{path.name}-tmp-", dir=parent))
    umask = os.umask(0)
    os.umask(umask)
    tmp.chmod(0o777 & ~umask)  # mkdtemp makes it 0700; the report folder gets the usual permissions
    try:
        (tmp / "figures").mkdir()
        figures = draw_figures(result, tmp / "figures")
        rows = comparison_rows(result)
        blocks = _blocks(result, rows, figures)
        (tmp / "report.md").write_text(render_markdown(blocks), encoding="utf-8")
        (tmp / "report.html").write_text(render_html(blocks), encoding="utf-8")
        written = sorted(p.relative_to(tmp).as_posix() for p in tmp.rglob("*") if p.is_file())
        (tmp / MANIFEST).write_text(json.dumps({"written_by": "sptoolbox reproduce", "files": written}, indent=1)
                                    + "\n", encoding="utf-8")
        check_output_dir(path, force=force)  # nothing appeared meanwhile that we would clobber
        _move_into_place(tmp, path)
    except BaseException as exc:
        shutil.rmtree(tmp, ignore_errors=True)
        failure = exc.__cause__ if isinstance(exc, WriteError) else exc
        if isinstance(failure, OSError) and not isinstance(failure, SptoolboxError) and failure.errno is not None:
            # (named after the user's folder: the temporary one it names is gone)
            raise WriteError(f"cannot write the report {path}: {failure.strerror}; nothing was written") from exc
        raise
    files = sorted(str(p.relative_to(path)) for p in path.rglob("*") if p.is_file() and p.name != MANIFEST)
    return {"out": str(path), "files": files, "rows": [dataclasses.asdict(r) for r in rows],
            "skipped": dict(result.skipped), "quick": result.quick,
            "seconds": {k: float(v) for k, v in result.seconds.items()}}


def _move_into_place(tmp: Path, path: Path) -> None:
    if path.is_dir() and not any(path.iterdir()):
        path.rmdir()
    if not path.exists():
        os.rename(tmp, path)
        return
    old = Path(tempfile.mkdtemp(prefix=f".{path.name}-old-", dir=path.resolve().parent))
    old.rmdir()
    os.rename(path, old)
    try:
        os.rename(tmp, path)
    except BaseException:
        os.rename(old, path)  # put the previous report back
        raise
    shutil.rmtree(old, ignore_errors=True)
