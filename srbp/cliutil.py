"""Pieces the subcommands' argument parsers share: plain help text and spec options.

The subcommands document themselves in their module docstrings; :func:`plain` turns one into
what ``argparse`` prints: double-backquoted literals and ``:func:`` / ``:mod:`` roles lose their
markup, a trailing ``::`` becomes ``:``, and the layout (examples, paragraphs) is kept.

:func:`parse_spec` reads a ``--spec`` given as JSON, YAML or ``KEY=VALUE`` words;
:func:`pairs` options of ``NAME=VALUE`` words.
"""

from __future__ import annotations

import argparse
import re
from collections.abc import Sequence

from srbp.errors import ConfigError

_ROLE = re.compile(r":(?:func|mod|class|meth|attr|data|obj|exc):`~?([^`]+)`")
_LITERAL = re.compile(r"``([^`]+)``")


def plain(doc: str | None) -> str:
    """``doc`` without reStructuredText markup, dedented, surrounding blank lines removed."""
    import inspect  # not needed by `srbp --help`, which imports this module

    text = inspect.cleandoc(doc or "")
    text = _ROLE.sub(r"\1", text)
    text = _LITERAL.sub(r"\1", text)
    text = re.sub(r"(?m)(\S)::$", r"\1:", text)
    text = re.sub(r"(?m)^::$", "", text)
    return text.strip()


def subcommand(subparsers: argparse._SubParsersAction, name: str, help: str, doc: str | None,
               **kw: object) -> argparse.ArgumentParser:
    """Add subcommand ``name`` whose ``--help`` prints ``doc`` as plain text, layout kept."""
    return subparsers.add_parser(
        name, help=help, description=plain(doc),
        formatter_class=argparse.RawDescriptionHelpFormatter, **kw,
    )


def parse_spec(values: str | list[str] | None, option: str = "--spec") -> dict:
    """The mapping of a ``--spec`` option: JSON, YAML or ``KEY=VALUE`` words, merged in order.

    ``'{"kind": "srbp", "step": 0.05}'``, ``"{kind: srbp, step: 0.05}"`` and ``kind=srbp
    step=0.05`` give the same dict (a value is read as YAML: ``0.05`` is a number, ``null``
    None, ``[1, 2]`` a list). Raises :class:`~srbp.errors.ConfigError` naming the bad word.
    """
    import yaml  # as much start-up as the rest of `srbp --help`

    from srbp.io.yamlfile import safe_load  # refuses alias bombs

    if values is None:
        return {}
    words = [values] if isinstance(values, str) else list(values)
    out: dict = {}
    for word in words:
        text = word.strip()
        if not text:
            continue
        if "=" in text and not text.startswith(("{", "[")) and ":" not in text.split("=")[0]:
            key, _, raw = text.partition("=")
            try:
                value = safe_load(raw) if raw.strip() else None
            except yaml.YAMLError as exc:
                raise ConfigError(f"{option} {word!r}: value is not valid YAML: {exc}") from None
            out[key.strip()] = value
            continue
        try:
            value = safe_load(text)
        except yaml.YAMLError as exc:
            msg = str(exc).splitlines()[0]
            raise ConfigError(f"{option} {word!r}: not JSON, YAML or KEY=VALUE ({msg})") from None
        if not isinstance(value, dict):
            raise ConfigError(f"{option} {word!r}: must be a mapping (JSON or YAML object) or "
                              "KEY=VALUE")
        out.update(value)
    return out


def pairs(items: Sequence[str] | None, what: str) -> dict[str, str]:
    """``NAME=VALUE`` words as a dict (``what``: the option, for the error message)."""
    out = {}
    for it in items or []:
        if "=" not in it:
            raise ConfigError(f"{what}: expected NAME=VALUE, got {it!r}")
        k, v = it.split("=", 1)
        out[k] = v
    return out
