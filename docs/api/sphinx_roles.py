"""A griffe extension for the API reference (mkdocs.yml): granjam's NumPy docstrings use
Sphinx's cross-reference roles (:func:`granjam.arches`, :class:`Packing`), which
Markdown would show as they are typed. Each becomes a code span of its target (the last
part only, for Sphinx's ``~`` prefix), so the pages read as the docstrings mean."""

from __future__ import annotations

import re
from typing import Any

import griffe

ROLE = re.compile(r":(?:py:)?(?:func|class|meth|attr|data|mod|obj|exc|const):`(~?)([^`]+)`")


def _plain(match: re.Match) -> str:
    tilde, target = match.groups()
    return f"`{target.rsplit('.', 1)[-1] if tilde else target}`"


class SphinxRoles(griffe.Extension):
    """Rewrites the roles in every docstring griffe loads."""

    def on_instance(self, *, obj: griffe.Object, **kwargs: Any) -> None:
        if obj.docstring is not None:
            obj.docstring.value = ROLE.sub(_plain, obj.docstring.value)
