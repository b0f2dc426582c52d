"""MkDocs hooks of the documentation site (not a page: excluded in mkdocs.yml).

The numpydoc docstrings use Sphinx roles (``:class:`~sptoolbox.learn.OffPolicyADP```), which mkdocstrings renders
literally as ``:class:<code>~sptoolbox.learn.OffPolicyADP</code>``. Show the name as code instead; a leading
``~`` means "last component only", as in Sphinx.
"""

from __future__ import annotations

import re
from typing import Any

_ROLE = re.compile(r":(?:py:)?(?:class|func|meth|attr|mod|exc|data|obj|const):<code>(~?)([^<]*)</code>")


def _name(match: re.Match[str]) -> str:
    tilde, target = match.group(1), match.group(2)
    return f"<code>{target.rsplit('.', 1)[-1] if tilde else target}</code>"


def on_page_content(html: str, **_: Any) -> str:
    """Replace rendered Sphinx roles by their names in code style."""
    return _ROLE.sub(_name, html)
