"""ANDES import: the linearization is ANDES's own, Kundur's areas are the textbook ones, bad cases are refused.

Skipped, saying why, where the ``power`` extra (ANDES) is not installed. One loaded case per test module: the
first ``andes.load`` on a machine generates ANDES's model code (about 35 s); later loads take 1-4 s.
"""

from __future__ import annotations

import json
import warnings

import numpy as np
import pytest

from sptoolbox.errors import AssumptionError, MissingExtraError, ModelError, WeakSeparationWarning
from sptoolbox.models import parse_model

andes = pytest.importorskip("andes", reason="the power extra (ANDES) is not installed: pip install 'sptoolbox[power]'")

from sptoolbox.power import from_andes, linearize_andes  # noqa: E402


def _andes_state_matrix(case: str, add: str | None = None) -> np.ndarray:
    andes.config_logger(stream_level=50)
    kw = {"addfile": andes.get_case(add)} if add else {}
    ss = andes.load(andes.get_case(case), setup=True, no_output=True, default_config=True, **kw)
    ss.PFlow.run()
    ss.EIG.run()
    return np.array(ss.EIG.As)


@pytest.fixture(scope="module")
def kundur():
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return from_andes("kundur")


def _sorted_eigs(A):
    lam = np.linalg.eigvals(A)
    return lam[np.lexsort((lam.imag, np.round(lam.real, 9)))]


def test_full_linearization_is_andes_own():
    lin = linearize_andes("kundur", machines="full")
    As = _andes_state_matrix("kundur/kundur_full.xlsx")
    np.testing.assert_array_equal(lin.A, As)
    assert lin.A.shape == (52, 52)
    assert lin.machine_names == ("GENROU_1", "GENROU_2", "GENROU_3", "GENROU_4")
    np.testing.assert_allclose(lin.M, [117, 117, 111.15, 111.15])


def test_kundur_areas_are_the_textbook_grouping(kundur):
    assert kundur.areas.same_partition([["GENROU_1", "GENROU_2"], ["GENROU_3", "GENROU_4"]])
    assert kundur.areas.coherency < 0.2


def test_kundur_file_passes_the_split_and_k0_stabilizes(kundur):
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        plant = parse_model(json.loads(json.dumps(kundur.to_dict())), source="kundur.json")
    # Kundur's inter-area mode (0.63 Hz) over its local modes (1.2 Hz): eps 0.54, warned as weak, not refused.
    assert 0.5 < plant.system.eps < 0.6
    assert any(issubclass(w.category, WeakSeparationWarning) for w in caught)
    assert np.max(np.linalg.eigvals(kundur.closed_loop(kundur.K0)).real) < 0
    # The classical model's swing is ANDES's: the inter-area mode at 0.63 Hz.
    lam = np.linalg.eigvals(kundur.A)
    inter = lam[(lam.imag > 1) & (lam.imag < 5)]
    assert inter.size == 1 and inter[0].imag / (2 * np.pi) == pytest.approx(0.63, abs=0.01)


def test_governor_inputs_reduce_like_andes():
    lin = linearize_andes("kundur", machines="full", inputs="governor")
    assert lin.machine_B.shape == (52, 4) and lin.input_machines == (0, 1, 2, 3)
    # paux enters each TGOV1 lag state only: one non-zero row per machine.
    assert (np.count_nonzero(np.abs(lin.machine_B) > 1e-12, axis=0) == 1).all()


def test_full_machines_refused_with_the_reason(kundur):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        full = from_andes("kundur", machines="full", areas=kundur.areas.names)
        with pytest.raises(ModelError, match="inverts the time scales"):
            parse_model(full.to_dict(), source="kundur-full.json")


@pytest.mark.parametrize(
    ("kwargs", "error", "match"),
    [
        ({"case": "nosuch"}, ModelError, "unknown ANDES case 'nosuch'"),
        ({"case": "no/such/file.xlsx"}, ModelError, "no such ANDES case file"),
        ({"case": "kundur", "areas": 5}, ModelError, "only 4 machines"),
        ({"case": "kundur", "inputs": "governor"}, ModelError, "classical model drops"),
        ({"case": "kundur", "inputs": "pss"}, ModelError, "unknown input kind"),
        ({"case": "kundur", "areas": [["GENROU_1", "G9"], ["GENROU_3"]]}, ModelError, "unknown machine 'G9'"),
        ({"case": "kundur", "areas": [["GENROU_1", "GENROU_2"], ["GENROU_3"]]}, ModelError,
         "in no area: GENROU_4"),
        ({"case": "kundur", "areas": [["GENROU_1", "GENROU_2"], ["GENROU_2", "GENROU_3", "GENROU_4"]]}, ModelError,
         "in two areas: GENROU_2"),
        ({"case": "kundur", "areas": 4}, ModelError, "every machine its own area"),
        ({"case": "kundur", "K0": [[-1.0, 0, 0, 0], [0, 0, -1.0, 0]]}, AssumptionError,
         "the given K0 does not stabilize"),
    ],
)
def test_bad_cases(kwargs, error, match):
    case = kwargs.pop("case")
    with pytest.raises(error, match=match):
        from_andes(case, **kwargs)


def test_machine_names_label_the_states(kundur):
    # The file's state names use the machine names that --areas and the areas table use.
    assert kundur.state_names[:2] == ("delta GENROU_1", "delta GENROU_2")
    assert "omega GENROU_4" in kundur.state_names


def test_own_k0_is_used(kundur):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        mine = from_andes("kundur", K0=2 * kundur.K0)
    np.testing.assert_allclose(mine.K0, 2 * kundur.K0)


def test_k0_refusal_names_the_mode_and_only_applicable_advice():
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        with pytest.raises(AssumptionError) as info:
            from_andes("kundur", machines="full", inputs="exciter")
    text = str(info.value)
    assert "mostly in omega GENROU_1" in text
    # Only the combination that works is suggested, not the input kinds that fail on this case too.
    assert "--machines classical --inputs power" in text and "--inputs governor" not in text


def test_a_raw_case_without_its_dyr_says_so():
    with pytest.raises(ModelError, match=r"give its dynamic data with --addfile"):
        from_andes(andes.get_case("kundur/kundur.raw"))


def test_unreadable_case_file(tmp_path):
    bad = tmp_path / "broken.xlsx"
    bad.write_bytes(b"not a spreadsheet")
    with pytest.raises(ModelError, match="ANDES could not read case"):
        from_andes(str(bad))


def test_power_flow_that_does_not_converge(tmp_path):
    andes.config_logger(stream_level=50)
    ss = andes.load(andes.get_case("kundur/kundur_full.xlsx"), setup=False, no_output=True, default_config=True)
    data = {name: [{k: (v.item() if isinstance(v, np.generic) else v) for k, v in row.items() if k != "uid"}
                   for row in (dict(zip(m.as_dict(vin=True), vals, strict=True))
                               for vals in zip(*m.as_dict(vin=True).values(), strict=True))]
            for name, m in ss.models.items() if m.n}
    for load in data["PQ"]:
        load["p0"] *= 40.0  # forty times the load: no operating point
    path = tmp_path / "overloaded.json"
    path.write_text(json.dumps(data))
    with pytest.raises(AssumptionError, match="power flow .* did not converge"):
        from_andes(str(path))


def test_missing_extra_is_one_clear_error(monkeypatch):
    import builtins

    real_import = builtins.__import__

    def no_andes(name, *args, **kwargs):
        if name == "andes":
            raise ImportError("No module named 'andes'")
        return real_import(name, *args, **kwargs)

    monkeypatch.setattr(builtins, "__import__", no_andes)
    with pytest.raises(MissingExtraError, match=r"pip install 'sptoolbox\[power\]'"):
        linearize_andes("kundur")
