"""MkDocs hook: the pages' TeX formulas turned into MathML when the site is built.

``pymdownx.arithmatex`` (generic mode) marks each formula, ``\\(…\\)`` inline and ``\\[…\\]``
displayed; this hook converts them with ``latex2mathml``, so that browsers render them without
a script or a network connection. A formula that does not convert stops the build.
"""

from __future__ import annotations

import html
import re
from typing import Any

from latex2mathml.converter import convert

_INLINE = re.compile(r'<span class="arithmatex">\\\((?P<tex>.*?)\\\)</span>', re.S)
_BLOCK = re.compile(r'<div class="arithmatex">\\\[(?P<tex>.*?)\\\]</div>', re.S)


def _mathml(tex: str, display: str, page: Any) -> str:
    try:
        return convert(html.unescape(tex), display=display)
    except Exception as e:  # latex2mathml raises several kinds
        raise ValueError(f"{page.file.src_path}: formula {tex[:60]!r}: {e}") from e


def on_page_content(content: str, page: Any, **kwargs: Any) -> str:
    """Every arithmatex formula of a page as MathML."""
    content = _BLOCK.sub(lambda m: '<div class="arithmatex">'
                         + _mathml(m["tex"], "block", page) + "</div>", content)
    return _INLINE.sub(lambda m: _mathml(m["tex"], "inline", page), content)
