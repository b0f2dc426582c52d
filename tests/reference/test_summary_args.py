"""Arguments of reference_summary and certify that no computation can use: the toolbox's own errors."""

from __future__ import annotations

import pytest

from sptoolbox.certify import certify
from sptoolbox.errors import ModelError
from sptoolbox.models import load_model
from sptoolbox.reference import reference_summary


@pytest.mark.parametrize(("value", "match"), [(None, "got NoneType$"),
                                              ("chow-kokotovic", r"load_model\('chow-kokotovic'\)"),
                                              (load_model("network25"), "network_reference_summary")])
def test_reference_summary_takes_a_plant(value, match):
    with pytest.raises(ModelError, match=match):
        reference_summary(value)


@pytest.mark.parametrize("limit", [0, float("nan"), 2.5, True])
def test_reference_summary_refuses_a_bad_limit(limit):
    with pytest.raises(ModelError, match="max_full_states must be a positive integer or None"):
        reference_summary(load_model("chow-kokotovic"), max_full_states=limit)


@pytest.mark.parametrize(("setting", "match"), [
    ({"eps_bar_max": -5}, "eps_bar_max must be a finite number > 0; found -5"),
    ({"margin": float("nan")}, "margin must be a finite number > 0; found nan"),
    ({"rtol": -1}, "rtol must be a finite number > 0 and < 1"),
    ({"rtol": 1.5}, "rtol must be a finite number > 0 and < 1"),
    ({"max_pieces": 0}, "max_pieces must be an integer >= 1; found 0"),
    ({"time_limit": -1}, "time_limit must be a finite number > 0"),
    ({"max_lmi_states": -1}, "max_lmi_states must be an integer >= 1"),
    ({"max_pencil_states": 2.5}, "max_pencil_states must be an integer >= 1"),
])
def test_certify_refuses_settings_no_search_can_use(setting, match):
    # (cvxpy's "Parameter value must be nonnegative" for eps_bar_max < 0; a NaN margin gave "no verdict")
    with pytest.raises(ModelError, match=match):
        certify(load_model("chow-kokotovic"), [[3.16, 2.0]], **setting)
