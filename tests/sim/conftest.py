"""Fixtures for the simulation tests: the paper's Section 7.1 plant at any eps."""

from __future__ import annotations

from collections.abc import Callable

import pytest
from paper_plants import PAPER_71

from sptoolbox.models import SingularlyPerturbedSystem


@pytest.fixture
def paper_plant() -> Callable[[float], SingularlyPerturbedSystem]:
    """Factory ``eps -> SingularlyPerturbedSystem`` for the paper's Section 7.1 plant."""

    def make(eps: float) -> SingularlyPerturbedSystem:
        return SingularlyPerturbedSystem(**PAPER_71, eps=eps)

    return make
