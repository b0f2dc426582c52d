"""Bad input across the toolbox, in one table: malformed model files, data files and network specs.

Every case is run twice:

- through the CLI (``sptoolbox.cli.main`` in-process, ``--json``): exit status 2, exactly one stderr line starting
  ``error: `` that matches the case's pattern (which names the key, matrix or agent and what was expected),
  no traceback, nothing on stdout;
- through the Python API (``load_model`` and the reference summary, ``run_learning``, or ``Trajectory.load`` and
  ``learn_from_data``): the toolbox's own exception type from ``sptoolbox.errors``, with a one-line message that
  matches the same pattern.

Bad files are written to ``tmp_path``. Command-line options (not files) are covered in tests/cli.
"""

from __future__ import annotations

import copy
import functools
import json
import re
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from sptoolbox.cli import main
from sptoolbox.errors import AssumptionError, DataError, DimensionError, ModelError, ModelFileError, SptoolboxError
from sptoolbox.models import CATALOGUE, load_model
from sptoolbox.models._files import dumps_toml
from sptoolbox.sim import Trajectory

CK: dict[str, Any] = copy.deepcopy(CATALOGUE["chow-kokotovic"])
DESIGN = CK["design"]
# Two clusters of two scalar agents, coupled by one weak edge.
NET: dict[str, Any] = {
    "kind": "clustered_network",
    "clusters": [[0, 1], [2, 3]],
    "edges": [[0, 1, 1.0], [2, 3, 1.0], [1, 2, 0.1]],
}
# x1' = x2, x2' = z, eps z' = -z + u: K0 = [1, sqrt(3)] stabilizes the slow model but has eps* = sqrt(3)
# (docs/theory/certificates.md#eps-star, Routh), so at eps = 2.5 the behaviour policy u = -K0 y + e(t) is unstable on
# the full plant.
ROUTH: dict[str, Any] = {
    "kind": "singularly_perturbed", "eps": 2.5, "A11": [[0.0, 1.0], [0.0, 0.0]], "A12": [[0.0], [1.0]],
    "A21": [[0.0, 0.0]], "A22": [[-1.0]], "B1": [[0.0], [0.0]], "B2": [[1.0]],
    "design": {"Q": 1.0, "R": 1.0, "x0": [1.0, 0.0, 0.0], "K0": [[1.0, 1.7320508]]},
}


def sp(**change: Any) -> dict[str, Any]:
    """The Section 7.1 plant with some keys replaced (value None: key removed)."""
    data = {**copy.deepcopy(CK), **change}
    return {k: v for k, v in data.items() if v is not None}


def design(**change: Any) -> dict[str, Any]:
    return sp(design={**DESIGN, **change})


def net(**change: Any) -> dict[str, Any]:
    data = {**copy.deepcopy(NET), **change}
    return {k: v for k, v in data.items() if v is not None}


# --------------------------------------------------------------------------- how each kind of file is written
Writer = Callable[[Path], Path]


def model(data: Any, suffix: str = ".json") -> Writer:
    def write(folder: Path) -> Path:
        path = folder / f"plant{suffix}"
        path.write_text(json.dumps(data) if suffix == ".json" else dumps_toml(data), encoding="utf-8")
        return path

    return write


def text(content: str | bytes, name: str) -> Writer:
    def write(folder: Path) -> Path:
        path = folder / name
        if isinstance(content, bytes):
            path.write_bytes(content)
        else:
            path.write_text(content, encoding="utf-8")
        return path

    return write


def nothing(name: str) -> Writer:
    return lambda folder: folder / name


def directory(name: str) -> Writer:
    def write(folder: Path) -> Path:
        (folder / name).mkdir()
        return folder / name

    return write


@functools.cache
def _recording() -> dict[str, np.ndarray]:
    """A valid exploration record of the Section 7.1 plant: 300 intervals of 0.01 s after the boundary layer."""
    from sptoolbox.workflow import LearningSettings, simulate_experiment

    traj, *_ = simulate_experiment(load_model("chow-kokotovic"), "slow", LearningSettings(n_intervals=300))
    return {"t": traj.t, "y": traj.y, "x": traj.x, "u": traj.u}


def csv(change: Callable[[list[str], np.ndarray], tuple[list[str], np.ndarray]] | None = None,
        cut: int | None = None) -> Writer:
    """The recording as CSV (``t,y1,y2,u1``), changed by ``change(header, table)``, optionally cut after ``cut``
    characters (a truncated file)."""

    def write(folder: Path) -> Path:
        rec = _recording()
        header, table = ["t", "y1", "y2", "u1"], np.column_stack([rec["t"], rec["y"], rec["u"]])
        if change is not None:
            header, table = change(header, table.copy())
        lines = [",".join(header)] + [",".join(f"{v:.17g}" for v in row) for row in table]
        body = "\n".join(lines) + "\n"
        path = folder / "data.csv"
        path.write_text(body[:cut] if cut else body, encoding="utf-8")
        return path

    return write


def set_entry(row: int, col: int, value: float) -> Callable[[list[str], np.ndarray], tuple[list[str], np.ndarray]]:
    def change(header: list[str], table: np.ndarray) -> tuple[list[str], np.ndarray]:
        table[row, col] = value
        return header, table

    return change


def npz(change: Callable[[dict[str, Any]], dict[str, Any]] | None = None) -> Writer:
    def write(folder: Path) -> Path:
        rec = _recording()
        arrays: dict[str, Any] = {"t": rec["t"], "y": rec["y"], "u": rec["u"], "interval": np.array(0.01)}
        if change is not None:
            arrays = change(arrays)
        path = folder / "data.npz"
        np.savez(path, **arrays)
        return path

    return write


def truncated_npz(folder: Path) -> Path:
    path = npz()(folder)
    path.write_bytes(path.read_bytes()[:400])
    return path


# --------------------------------------------------------------------------- what the Python API is asked to do
def api_reference(path: Path) -> Any:
    """What `sptoolbox reference FILE` does."""
    from sptoolbox.models import NetworkPlant
    from sptoolbox.reference import network_reference_summary, reference_summary

    plant = load_model(path)
    return network_reference_summary(plant) if isinstance(plant, NetworkPlant) else reference_summary(plant)


def api_learn(path: Path) -> Any:
    """What `sptoolbox learn FILE` does (a short experiment)."""
    from sptoolbox.workflow import LearningSettings, run_learning

    return run_learning(load_model(path), "slow", LearningSettings(n_intervals=300))


def api_learn_data(learner: str = "slow") -> Callable[[Path], Any]:
    """What `sptoolbox learn chow-kokotovic --data FILE --interval 0.01` does."""

    def call(path: Path) -> Any:
        from sptoolbox.workflow import LearningSettings, learn_from_data

        plant = load_model("chow-kokotovic")
        return learn_from_data(Trajectory.load(path), plant, learner, plant=plant, interval=0.01,
                               discard=0.2, settings=LearningSettings())

    return call


def api_design(path: Path) -> Any:
    """What `sptoolbox learn chow-kokotovic --data DATA --design FILE` does."""
    from sptoolbox.workflow import learn_from_data

    rec = _recording()
    traj = Trajectory(t=rec["t"], u=rec["u"], y=rec["y"], interval=0.01)
    return learn_from_data(traj, load_model(path), "slow", plant=load_model("chow-kokotovic"))


REFERENCE = ("reference", "{file}")
LEARN = ("learn", "{file}", "--samples", "300")
LEARN_DATA = ("learn", "chow-kokotovic", "--data", "{file}", "--interval", "0.01", "--discard", "0.2")


@dataclass(frozen=True)
class Case:
    """One bad input. ``match`` is a regular expression both messages must contain; ``names_file``: the CLI
    message also names the file."""

    id: str
    write: Writer
    match: str
    error: type[SptoolboxError]
    command: tuple[str, ...] = REFERENCE
    api: Callable[[Path], Any] = api_reference
    names_file: bool = True


def M(id: str, data: Any, match: str, error: type[SptoolboxError] = ModelFileError, suffix: str = ".json",
      **kw: Any) -> Case:
    return Case(id, model(data, suffix), match, error, **kw)


def D(id: str, write: Writer, match: str, error: type[SptoolboxError] = DataError, **kw: Any) -> Case:
    kw.setdefault("command", LEARN_DATA)
    kw.setdefault("api", api_learn_data())
    return Case(id, write, match, error, **kw)


CASES: list[Case] = [
    # ---- model files: the file itself
    Case("model-missing-file", nothing("nope.toml"), r"nope\.toml: no such file or built-in example.*chow-kokotovic",
         ModelFileError),
    Case("model-directory", directory("plant.toml"), r"is a directory; expected a \.toml or \.json model file",
         ModelFileError),
    Case("model-empty-json", text("", "p.json"), r"the file is empty", ModelFileError),
    Case("model-empty-toml", text("  \n", "p.toml"), r"the file is empty", ModelFileError),
    # An empty file of another kind is refused for its kind, not as an "empty .csv model".
    Case("model-empty-csv", text("", "p.csv"), r"unknown model-file extension '\.csv'; expected \.toml or \.json",
         ModelFileError),
    Case("model-truncated-json", text(json.dumps(CK)[:120], "p.json"), r"not valid JSON \(.* at line 1, column",
         ModelFileError),
    Case("model-truncated-toml", text(dumps_toml(CK)[:60], "p.toml"), r"not valid TOML", ModelFileError),
    Case("model-not-utf8", text(b"\xff\xfe kind", "p.toml"), r"p\.toml: not UTF-8 text", ModelFileError),
    Case("model-unknown-extension", text("x", "p.yaml"), r"unknown model-file extension '\.yaml'; expected \.toml or",
         ModelFileError),
    M("model-top-level-list", [1, 2], r"must hold a table/object at the top level"),
    # ---- model files: kind and keys
    M("kind-unknown", sp(kind="nonsense"), r"unknown kind 'nonsense'; expected one of 'singularly_perturbed'"),
    M("kind-not-a-string", sp(kind=["lti"]), r"unknown kind \['lti'\]; expected one of"),  # was a TypeError
    M("kind-missing", sp(kind=None), r"missing key 'kind'; expected one of"),
    M("key-missing", sp(A22=None), r"missing key\(s\) \['A22'\] for kind 'singularly_perturbed'"),
    M("key-missing-lti", {"kind": "lti"}, r"missing key\(s\) \['A', 'B'\] for kind 'lti'"),
    M("key-unknown", sp(A33=[[1.0]]), r"unknown key\(s\) \['A33'\] for kind 'singularly_perturbed'; allowed:"),
    M("name-not-a-string", sp(name=3), r"name must be a string; found int"),
    M("design-not-a-table", sp(design=3), r"design must be a table of Q, R"),
    M("design-key-unknown", design(Qfull=1.0), r"unknown design key\(s\) \['Qfull'\]; expected some of"),
    # ---- eps
    M("eps-not-a-number", sp(eps="small"), r"eps must be a number > 0; found 'small'"),
    M("eps-bool", sp(eps=True), r"eps must be a number > 0; found True of type bool"),
    M("eps-negative", sp(eps=-0.1), r"eps must be a finite number > 0; found -0\.1"),
    M("eps-zero", sp(eps=0), r"eps must be a finite number > 0; found 0\.0"),
    M("eps-nan-toml", sp(eps=float("nan")), r"eps must be a finite number > 0; found nan", suffix=".toml"),
    M("eps-inf-toml", sp(eps=float("inf")), r"eps must be a finite number > 0; found inf", suffix=".toml"),
    # ---- matrices: shapes and values
    M("shape-A12", sp(A12=[[0.0], [0.345]]), r"Incompatible dimensions of A12; expected \(2, 2\) but found \(2, 1\)"),
    M("shape-B1", sp(B1=[[1.0]]), r"Incompatible dimensions of B1; expected \(2, 1\) but found \(1, 1\)"),
    M("shape-B2-columns", sp(B2=[[1.0, 1.0], [1.0, 1.0]]), r"B2; expected \(2, 1\) but found \(2, 2\)"),
    M("shape-C", sp(C=[[1.0, 0.0]]), r"Incompatible dimensions of C; expected \(1, 4\) but found \(1, 2\)"),
    M("shape-A11-3d", sp(A11=[[[0.0]]]), r"A11 must be a 2-D matrix; found an array with 3 dimension"),
    M("ragged-A11", sp(A11=[[0.0, 0.4], [0.0]]), r"A11 must be a numeric matrix; could not read it as one"),
    M("text-A11", sp(A11="abc"), r"A11 must be a numeric matrix; found the string 'abc'"),
    M("quoted-number-A21", sp(A21=[["0.0", "-0.524"], [0.0, 0.0]]),  # was silently read as numbers
      r"A21 must be a numeric matrix; found the string '0\.0' in it"),
    M("nan-A11", sp(A11=[[float("nan"), 0.4], [0.0, 0.0]]), r"A11 has a non-finite entry \(NaN or inf\) at index"),
    M("inf-B2-toml", sp(B2=[[float("inf")], [1.0]]), r"B2 has a non-finite entry \(NaN or inf\) at index \(0, 0\)",
      suffix=".toml"),
    M("A22-not-hurwitz", sp(A22=[[0.465, 0.262], [0.0, -1.0]]), r"A22 is not Hurwitz .*Assumption 2 fails"),
    M("A22-not-hurwitz-lti", {"kind": "lti", "A": [[-1.0, 0.0], [0.0, 100.0]], "B": [[1.0], [1.0]], "n_slow": 1},
      r"A22 is not Hurwitz .*Assumption 2 fails"),
    M("unstabilizable-slow-model",
      sp(A11=[[1.0, 0.0], [0.0, 0.0]], A12=[[0.0, 0.0], [0.0, 0.0]], B1=[[0.0], [1.0]], B2=[[0.0], [0.0]]),
      r"the slow model \(As, Bs\) is not stabilizable: the mode 1\+0j cannot be moved", AssumptionError,
      names_file=False),
    # ---- generic LTI files
    M("lti-no-eigenvalue-gap", {"kind": "lti", "A": [[-1.0, 0.0], [0.0, -1.2]], "B": [[1.0], [1.0]], "n_slow": 1},
      r"no eigenvalue gap"),
    M("lti-needs-n_slow-or-T", {"kind": "lti", "A": [[-1.0]], "B": [[1.0]]}, r"exactly one of n_slow"),
    M("lti-n_slow-not-integer", {"kind": "lti", "A": [[-1.0, 0.0], [0.0, -100.0]], "B": [[1.0], [1.0]],
                                 "n_slow": 1.5}, r"n_slow must be an integer; found 1\.5"),
    M("lti-n_slow-out-of-range", {"kind": "lti", "A": [[-1.0, 0.0], [0.0, -100.0]], "B": [[1.0], [1.0]],
                                  "n_slow": 5}, r"n_slow must be between 1 and n - 1 = 1; found 5"),
    M("lti-T-shape", {"kind": "lti", "A": [[-1.0, 0.0], [0.0, -100.0]], "B": [[1.0], [1.0]], "T": [[1.0, 0.0, 0.0]]},
      r"Incompatible dimensions of T; expected \(1, 2\) but found \(1, 3\)"),
    # ---- design table
    M("Q-not-symmetric", design(Q=[[1.0, 2.0], [0.0, 1.0]]), r"Q must be symmetric; found an asymmetry of 2"),
    M("Q-indefinite", design(Q=[[-1.0, 0.0], [0.0, 1.0]]), r"Q must be positive semi-definite; its smallest "
      r"eigenvalue is -1"),
    M("Q-text", design(Q="ten"), r"Q must be a number or a matrix; found 'ten'"),
    M("Q-quoted-number", design(Q="10"), r"Q must be a number or a matrix; found '10'"),  # was read as 10
    M("Q-shape", design(Q=[[1.0]]), r"Incompatible dimensions of Q; expected \(2, 2\) but found \(1, 1\)"),
    M("Q_full-indefinite", design(Q_full=-1.0), r"Q_full must be positive semi-definite"),
    M("R-zero", design(R=[[0.0]]), r"R must be positive definite; its smallest eigenvalue is 0"),
    M("R-negative", design(R=-1.0), r"R must be positive definite; its smallest eigenvalue is -1"),
    M("R_full-shape", design(R_full=[[1.0, 0.0], [0.0, 1.0]]), r"Incompatible dimensions of R_full; expected "
      r"\(1, 1\) but found \(2, 2\)"),
    M("x0-size", design(x0=[1.0, 2.0]), r"Incompatible dimensions of x0; expected \(4,\) but found \(2,\)"),
    M("x0-matrix", design(x0=[[1.0, 2.0], [1.0, 0.0]]), r"x0 must be a vector; found an array of shape \(2, 2\)"),
    M("x0-nan", design(x0=[1.0, float("nan"), 1.0, 0.0]), r"x0 has a non-finite entry \(NaN or inf\) at index 1"),
    M("K0-size", design(K0=[[1.0, 2.0, 3.0]]), r"Incompatible dimensions of K0; expected \(1, 2\) but found \(1, 3\)"),
    M("K0_full-size", design(K0_full=[[1.0, 0.0]]), r"K0_full; expected \(1, 4\) but found \(1, 2\)"),
    M("K0-does-not-stabilize", design(K0=[[-5.0, 0.0]]), r"K0 does not stabilize the slow model \(As, Bs\) \(max Re "
      r"eig of the closed loop", AssumptionError, command=LEARN, api=api_learn, names_file=False),
    M("K0-no-K0-marginal-plant", design(K0=None), r"the slow model \(As, Bs\) is not Hurwitz .* has no K0: give a "
      r"stabilizing initial gain K0 of shape \(1, 2\)", AssumptionError, command=LEARN, api=api_learn,
      names_file=False),
    M("K0-stabilizes-slow-not-full", ROUTH, r"K0 stabilizes the slow model but not the full plant at eps = 2\.5",
      AssumptionError, command=LEARN, api=api_learn, names_file=False),  # was an exit-1 ConvergenceError
    M("design-file-is-a-network", net(), r"clustered[_ ]network", ModelError,  # was an AttributeError traceback
      command=("learn", "chow-kokotovic", "--data", "{data}", "--design", "{file}"), api=api_design),
    # ---- data files for `learn SYSTEM --data FILE`
    D("data-missing-file", nothing("data.csv"), r"data\.csv: no such file"),
    D("data-unknown-extension", text("t,y1\n", "data.txt"), r"extension '\.txt'; use \.csv or \.npz"),
    D("data-empty", text("", "data.csv"), r"data\.csv: the file is empty"),
    D("data-header-only", text("t,y1,y2,u1\n", "data.csv"), r"data\.csv: the file has a header but no data rows"),
    D("data-wrong-header", csv(lambda h, tab: (["time", *h[1:]], tab)), r"line 1: unknown column 'time' \(column "
      r"1\); expected t, y1\.\., x1\.\., u1\.\."),
    D("data-no-input-column", csv(lambda h, tab: (h[:3], tab[:, :3])), r"line 1: no input columns u1\.\.um"),
    D("data-gap-in-numbering", csv(lambda h, tab: (["t", "y1", "y3", "u1"], tab)), r"columns y1\.\.y3 are not "
      r"numbered contiguously \(y2 is missing\)"),
    D("data-nan", csv(set_entry(5, 1, np.nan)), r"data\.csv: y has a non-finite value at row 5, column 0"),
    D("data-inf-input", csv(set_entry(9, 3, np.inf)), r"data\.csv: u has a non-finite value at row 9, column 0"),
    D("data-text-cell", text("t,y1,y2,u1\n0,1,2,0\n0.001,1,abc,0\n", "data.csv"), r"line 3: column 'y2' is not "
      r"a number: 'abc'"),
    D("data-non-increasing-time", csv(lambda h, tab: (h, tab[[*range(10), 11, 10, *range(12, len(tab))]])),
      r"t must be strictly increasing; t\[11\] = 0\.01 follows t\[10\] = 0\.011"),
    D("data-repeated-time", csv(lambda h, tab: (h, tab[[*range(11), 10, *range(11, len(tab))]])),
      r"t must be strictly increasing; t\[11\] = 0\.01 follows t\[10\] = 0\.01"),
    D("data-dropped-samples", csv(lambda h, tab: (h, np.delete(tab, range(1000, 1010), axis=0))),
      r"time stamps are unevenly spaced: .*the worst step is 0\.011 s from t\[999\] = 0\.999 to t\[1000\] = 1\.01 s"),
    D("data-short-row", text("t,y1,y2,u1\n0,1,2,0\n0.001,1,2\n0.002,1,2,0\n", "data.csv"), r"line 3: 3 fields; the "
      r"header has 4"),
    D("data-long-row", text("t,y1,y2,u1\n0,1,2,0\n0.001,1,2,0,7\n", "data.csv"), r"line 3: 5 fields; the header "
      r"has 4"),
    D("data-truncated", csv(cut=50_000), r"line \d+: the file does not end with a newline, so its last line may "
      r"have been cut short"),  # was read, with its last number cut short
    D("data-truncated-mid-row", text("t,y1,y2,u1\n0,1,2,0\n0.001,1,2,0\n0.002,1", "data.csv"),
      r"line 4: the file does not end with a newline"),
    D("data-one-row", text("t,y1,y2,u1\n0,1,2,0\n", "data.csv"), r"a trajectory needs at least 2 time stamps; got 1"),
    D("data-not-utf8", text(b"\xff\xfe\x00garbage", "data.csv"), r"data\.csv: not UTF-8 text"),
    D("data-too-few-y-columns", csv(lambda h, tab: (["t", "y1", "u1"], tab[:, [0, 1, 3]])),  # was "Q has shape"
      r"the data have 1 y column\(s\) \(y1\.\.y1\) but the design has 2 slow states \(Q is 2 x 2\): expected "
      r"columns y1\.\.y2"),
    D("data-too-many-u-columns", csv(lambda h, tab: ([*h, "u2"], np.column_stack([tab, tab[:, 3]]))),
      r"the data have 2 input column\(s\) \(u1\.\.u2\) but the design has 1 input\(s\) \(R is 1 x 1\)"),
    D("data-full-learner-without-x", csv(), r"the full-state learner needs the state x \(columns x1\.\.xn\); the data "
      r"have none", command=(*LEARN_DATA, "--learner", "full"), api=api_learn_data("full"), names_file=False),
    D("data-discard-leaves-nothing", csv(lambda h, tab: (h, tab[:20])), r"discard window of 0\.2 s leaves no "
      r"data: the record spans 0 \.\. "),
    D("npz-no-input", npz(lambda a: {k: v for k, v in a.items() if k != "u"}), r"data\.npz: no array 'u' in the "
      r"archive"),
    D("npz-unknown-array", npz(lambda a: {**a, "z": a["y"]}), r"unknown array 'z'; expected t, u, y and/or x"),
    D("npz-row-mismatch", npz(lambda a: {**a, "y": a["y"][:-3]}), r"y has \d+ rows; expected \d+ \(one per time "
      r"stamp\)"),
    D("npz-nan", npz(lambda a: {**a, "y": np.where(np.arange(a["y"].size).reshape(a["y"].shape) == 7, np.nan,
                                                    a["y"])}), r"y has a non-finite value at row 3, column 1"),
    D("npz-2d-time", npz(lambda a: {**a, "t": a["t"][:, None]}), r"t must be 1-D of shape \(n_samples,\); got shape"),
    D("npz-interval-not-scalar", npz(lambda a: {**a, "interval": np.array([0.01, 0.02])}), r"interval must be a "
      r"scalar; got shape \(2,\)"),
    D("npz-interval-negative", npz(lambda a: {**a, "interval": np.array(-1.0)}), r"interval must be a positive "
      r"finite number; got -1\.0"),
    D("npz-too-many-y-columns", npz(lambda a: {**a, "y": np.column_stack([a["y"], a["y"][:, 0]])}),
      r"the data have 3 y column\(s\) \(y1\.\.y3\) but the design has 2 slow states"),
    D("npz-truncated", truncated_npz, r"cannot read .*data\.npz as an NPZ archive"),
    # ---- network specifications (kind = "clustered_network")
    M("net-overlapping-clusters", net(clusters=[[0, 1], [1, 2, 3]]), r"agent 1 is in cluster 0 and in cluster 1; "
      r"clusters must not overlap"),
    M("net-agent-twice", net(clusters=[[0, 1, 1], [2, 3]]), r"agent 1 is twice in cluster 0"),
    M("net-missing-agent", net(clusters=[[0, 1], [3]]), r"cluster 1 names agent 3, but the clusters hold 3 agents, "
      r"so agents are 0\.\.2: agent\(s\) \[2\] are in no cluster"),
    M("net-negative-agent", net(clusters=[[0, 1], [-1, 2]]), r"cluster 1 names agent -1; agent indices start at 0"),
    M("net-empty-cluster", net(clusters=[[0, 1, 2, 3], []]), r"cluster 1 is empty"),
    M("net-quoted-agent", net(clusters=[["0", "1"], [2, 3]]), r"cluster 0 must be integer agent indices; found the "
      r"string '0'"),  # was read as agents 0 and 1
    M("net-disconnected-cluster", net(edges=[[0, 1, 1.0], [1, 2, 0.1], [1, 3, 0.1]]), r"cluster 1 \(agents \[2, 3\]\) "
      r"is not internally connected: A22 would not be Hurwitz \(it splits into \[2\] \| \[3\]\)"),
    M("net-zero-weight", net(edges=[[0, 1, 0.0], [2, 3, 1.0], [1, 2, 0.1]]), r"edge 0 \[0, 1, 0\] has weight 0; "
      r"coupling weights a_ij must be > 0"),
    M("net-negative-weight", net(edges=[[0, 1, 1.0], [2, 3, -2.0], [1, 2, 0.1]]), r"edge 1 \[2, 3, -2\] has weight "
      r"-2; coupling weights a_ij must be > 0"),
    M("net-edge-out-of-range", net(edges=[[0, 1, 1.0], [2, 3, 1.0], [1, 7, 0.1]]), r"edge 2 \[1, 7, 0\.1\] names "
      r"agent 7, but there are 4 agents \(0\.\.3\)"),
    M("net-edge-negative-index", net(edges=[[0, 1, 1.0], [2, 3, 1.0], [-1, 2, 0.1]]), r"edge 2 \[-1, 2, 0\.1\] names "
      r"agent -1, but there are 4 agents"),
    M("net-self-loop", net(edges=[[0, 1, 1.0], [2, 3, 1.0], [2, 2, 0.1]]), r"edge 2 \[2, 2, 0\.1\] is a self-loop on "
      r"agent 2"),
    M("net-duplicate-edge", net(edges=[[0, 1, 1.0], [2, 3, 1.0], [1, 2, 0.1], [1, 0, 2.0]]), r"edge 3 \[1, 0, 2\] "
      r"duplicates edge 0 \[0, 1, 1\]"),
    M("net-edge-not-a-triple", net(edges=[[0, 1], [2, 3]]), r"edges must be a list of \[i, j, weight\] triples; found "
      r"an array of shape \(2, 2\)"),
    M("net-no-inter-cluster-edge", net(edges=[[0, 1, 1.0], [2, 3, 1.0]]), r"no inter-cluster edges: .*eps = \.\.\. in "
      r"a model file", ModelError, names_file=False),
    M("net-B-shape", net(B=[[1.0, 0.0]]), r"Incompatible dimensions of B; expected \(4, 4\) but found \(1, 2\)"),
    M("net-B-nan", net(B=[[1.0, 0, 0, 0], [0, 1.0, 0, 0], [0, 0, float("nan"), 0], [0, 0, 0, 1.0]]),
      r"B has a non-finite entry \(NaN or inf\) at index \(2, 2\)"),
    M("net-F-unstable", net(F=[[0.1]]), r"F has an eigenvalue 0\.1\+0j with positive real part: Assumption 3"),
    M("net-eps-negative", net(eps=-1.0), r"eps must be a finite number > 0; found -1\.0"),
    M("net-unknown-key", net(A=[[0.0]]), r"unknown key\(s\) \['A'\] for kind 'clustered_network'; allowed:"),
    M("net-missing-clusters", net(clusters=None), r"missing key\(s\) \['clusters'\] for kind 'clustered_network'"),
    M("net-Q_cluster-count", net(design={"Q_cluster": [1.0, 1.0, 1.0]}), r"Q_cluster has 3 entries; expected one per "
      r"cluster \(2\)"),
    M("net-R_cluster-count", net(design={"R_cluster": [1.0]}), r"R_cluster has 1 entries; expected one per cluster "
      r"\(2\)"),
    M("net-Q_cluster-shape", net(design={"Q_cluster": [1.0, np.eye(2).tolist()]}), r"Incompatible dimensions of "
      r"Q_cluster\[1\] \(cluster 1\); expected \(1, 1\) but found \(2, 2\)"),
    M("net-R_cluster-not-definite", net(design={"R_cluster": [1.0, -1.0]}), r"R_cluster\[1\] \(cluster 1\) must be "
      r"positive definite"),
    M("net-Q_cluster-text", net(design={"Q_cluster": "ten"}), r"Q_cluster must be a list with one weight per cluster "
      r"\(2\); found 'ten'"),
    M("net-R-shape", net(design={"R": [[1.0]]}), r"Incompatible dimensions of R; expected \(2, 2\) but found "
      r"\(1, 1\)"),
    M("net-K0-shape", net(design={"K0": [[1.0]]}), r"Incompatible dimensions of K0; expected \(2, 2\) but found "
      r"\(1, 1\)"),
    M("net-x0-size", net(design={"x0": [1.0]}), r"Incompatible dimensions of x0; expected \(4,\) but found \(1,\)"),
    M("net-design-not-a-table", net(design=3), r"design must be a table of Q, R, Q_cluster"),
]


@pytest.fixture(params=CASES, ids=[c.id for c in CASES])
def case(request: pytest.FixtureRequest) -> Case:
    return request.param


def test_case_ids_are_unique() -> None:
    ids = [c.id for c in CASES]
    assert len(ids) == len(set(ids))


def test_cli_one_line_exit_2(case: Case, tmp_path: Path, capsys: pytest.CaptureFixture[str],
                             monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.chdir(tmp_path)  # nothing the command might write lands outside tmp_path
    path = case.write(tmp_path)
    data = tmp_path / "good.npz"
    if any("{data}" in a for a in case.command):
        rec = _recording()
        Trajectory(t=rec["t"], u=rec["u"], y=rec["y"], interval=0.01).save(data)
    argv = [a.replace("{file}", str(path)).replace("{data}", str(data)) for a in case.command] + ["--json"]
    try:
        code = main(argv)
    except SystemExit as exc:  # argparse usage errors exit through SystemExit
        code = exc.code
    out, err = capsys.readouterr()
    assert code == 2, err
    assert out == "", "nothing may be written to stdout with --json on bad input"
    assert err.startswith("error: ") and err.endswith("\n") and err.count("\n") == 1, err
    assert "Traceback" not in err
    assert re.search(case.match, err), err
    if case.names_file:
        assert str(path) in err, err


def test_python_api_raises_toolbox_error(case: Case, tmp_path: Path) -> None:
    path = case.write(tmp_path)
    with pytest.raises(case.error, match=case.match) as info:
        case.api(path)
    assert isinstance(info.value, SptoolboxError) and isinstance(info.value, ValueError)
    assert "\n" not in str(info.value)


@pytest.mark.parametrize("learner, argv", [
    ("slow", ["learn", "chow-kokotovic", "--design", "{file}"]),
    ("full", ["learn", "chow-kokotovic", "--learner", "full", "--design", "{file}"]),
    ("central", ["learn", "network25", "--design", "{file}"]),
])
def test_cli_design_file_must_fit_the_system(learner, argv, tmp_path, capsys):
    # --design takes the weights of another model file: it must describe a plant of the same kind and sizes
    # (CLI only: in Python the Design object is passed directly). These used to end in a numpy shape error.
    path = model(NET if learner == "central" else ROUTH)(tmp_path)
    code = main([a.replace("{file}", str(path)) for a in argv] + ["--json"])
    out, err = capsys.readouterr()
    assert code == 2 and out == "" and err.count("\n") == 1
    if learner == "central":
        assert re.search(r"--design .* is a clustered_network file .* do not fit|for a plant with 4 agents in 2 "
                         r"clusters, state dimension 1; network25 has 25 agents in 5 clusters", err), err
    else:
        assert re.search(r"--design .*plant\.json is for a plant with 2 slow and 1 fast states, 1 input\(s\); "
                         r"chow-kokotovic has 2 slow and 2 fast states, 1 input\(s\)", err), err


# --------------------------------------------------------------------------- Python-only entry points
def _short_record():
    rec = _recording()
    return Trajectory(t=rec["t"], u=rec["u"], y=rec["y"], interval=0.01)


def _api_cases() -> list[tuple[str, Callable[[], Any], type[SptoolboxError], str]]:
    from sptoolbox.certify import certify
    from sptoolbox.learn import SlowStateADP
    from sptoolbox.models import SingularlyPerturbedSystem
    from sptoolbox.reference import cost_of_gain, slow_gain_cost, slow_lqr
    from sptoolbox.sim import simulate

    plant = load_model("chow-kokotovic")
    s = plant.system

    def fit(**kw: Any) -> Any:
        return SlowStateADP(**{"Q": 10.0, "R": 1.0, "K0": [[1.0, 0.0]], "discard": 0.2, **kw}).fit(_short_record())

    return [
        ("slow_gain_cost-nan-gain", lambda: slow_gain_cost(s, [[np.nan, 1.0]], np.eye(2), 1.0), ModelError,
         r"K has a non-finite entry"),  # was a bare LinAlgError
        ("cost_of_gain-inf-gain", lambda: cost_of_gain(s, [[np.inf, 0, 0, 0]], np.eye(4), 1.0), ModelError,
         r"K_full has a non-finite entry"),
        ("slow_lqr-Q-shape", lambda: slow_lqr(s, np.eye(3), 1.0), DimensionError,
         r"Incompatible dimensions of Q; expected \(2, 2\) but found \(3, 3\)"),
        ("certify-gain-shape", lambda: certify(plant, [[1.0, 2.0, 3.0]]), ModelError,
         r"Incompatible dimensions of K; expected \(1, 2\) .* or \(1, 4\) .* but found \(1, 3\)"),
        ("certify-gain-text", lambda: certify(plant, "abc"), ModelError, r"K must be a numeric matrix"),
        ("simulate-K0-shape", lambda: simulate(s, None, n_intervals=10, interval=0.01, K0=[[1.0, 2.0, 3.0]]),
         ModelError, r"Incompatible dimensions of K0; expected \(1, 2\)"),
        ("simulate-negative-noise", lambda: simulate(s, None, n_intervals=10, interval=0.01, noise_std=-1.0),
         ModelError, r"noise_std must be non-negative and finite; got -1\.0"),
        ("sp-eps-text", lambda: SingularlyPerturbedSystem(A11=[[0.0]], A12=[[1.0]], A21=[[0.0]], A22=[[-1.0]],
                                                          B1=[[0.0]], B2=[[1.0]], eps="small"), ModelError,
         r"eps must be a number > 0; found 'small'"),
        ("load_model-eps-negative", lambda: load_model("chow-kokotovic", eps=-1.0), ModelError,
         r"eps must be a finite number > 0; found -1\.0"),
        ("learner-R-text", lambda: fit(R="one"), ModelError, r"R must be a number or a matrix; found 'one'"),
        ("learner-K0-text", lambda: fit(K0=[["a", "b"]]), ModelError, r"K0 must be a number or a matrix"),
        ("learner-interval-text", lambda: fit(interval="long"), DataError,  # these two were bare ValueErrors
         r"interval must be a positive number of seconds; got 'long'"),
        ("learner-discard-negative", lambda: fit(discard=-1.0), DataError,
         r"discard must be a non-negative number of seconds; got -1\.0"),
        ("learner-Q-shape", lambda: fit(Q=np.eye(3)), DimensionError,
         r"Incompatible dimensions of Q; expected \(2, 2\) but found \(3, 3\)"),
    ]


API_CASES = _api_cases()


@pytest.mark.parametrize("call, error, match", [c[1:] for c in API_CASES], ids=[c[0] for c in API_CASES])
def test_python_only_entry_points(call: Callable[[], Any], error: type[SptoolboxError], match: str) -> None:
    with pytest.raises(error, match=match) as info:
        call()
    assert isinstance(info.value, SptoolboxError) and "\n" not in str(info.value)
