"""Strict YAML reading for the files users edit (configuration, topologies).

PyYAML's ``safe_load`` silently keeps the last of two equal keys in a mapping, and its errors
carry no file name. :func:`load_yaml` reads with a loader that rejects duplicate keys and
turns every problem into one :class:`~srbp.errors.ConfigError` line naming the file, the line
and what is wrong::

    config/config.yaml:12: duplicate key 'results' (first at line 3)
    config/config.yaml:7:5: not valid YAML: mapping values are not allowed here
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import yaml

from srbp.errors import ConfigError


class _StrictLoader(yaml.SafeLoader):
    """``SafeLoader`` that refuses a mapping with two equal keys."""


def _construct_mapping(loader: _StrictLoader, node: yaml.MappingNode, deep: bool = False
                       ) -> dict[Any, Any]:
    loader.flatten_mapping(node)
    seen: dict[Any, int] = {}
    for key_node, _ in node.value:
        key = loader.construct_object(key_node, deep=True)
        try:
            first = seen.get(key)
        except TypeError:  # an unhashable key: let PyYAML report it
            break
        line = key_node.start_mark.line + 1
        if first is not None:
            raise yaml.constructor.ConstructorError(
                None, None, f"duplicate key {key!r} (first at line {first})", key_node.start_mark)
        seen[key] = line
    return loader.construct_mapping(node, deep=deep)


_StrictLoader.add_constructor(yaml.resolver.BaseResolver.DEFAULT_MAPPING_TAG, _construct_mapping)


def parse_yaml(text: str, source: str) -> Any:
    """Parse YAML ``text``; errors name ``source`` and the line (see the module docstring)."""
    if text.startswith("\ufeff"):
        text = text[1:]  # a UTF-8 byte-order mark is harmless here
    try:
        return yaml.load(text, Loader=_StrictLoader)  # a SafeLoader subclass: safe
    except yaml.MarkedYAMLError as exc:
        mark = exc.problem_mark or exc.context_mark
        where = f"{source}:{mark.line + 1}:{mark.column + 1}" if mark else source
        if isinstance(exc, yaml.constructor.ConstructorError) and "duplicate key" in str(
                exc.problem):
            where = f"{source}:{mark.line + 1}" if mark else source
            raise ConfigError(f"{where}: {exc.problem}") from None
        raise ConfigError(f"{where}: not valid YAML: {exc.problem or exc.context}") from None
    except yaml.YAMLError as exc:
        raise ConfigError(f"{source}: not valid YAML: {str(exc).splitlines()[0]}") from None


def load_yaml(path: str | Path) -> Any:
    """Read a YAML file strictly: :class:`ConfigError` on a syntax error or a duplicate key
    (naming the file and line), on an unreadable or non-UTF-8 file."""
    path = Path(path)
    try:
        text = path.read_text(encoding="utf-8")
    except UnicodeDecodeError as exc:
        raise ConfigError(f"{path}: not a UTF-8 text file (byte {exc.start})") from None
    except IsADirectoryError:
        raise ConfigError(f"{path}: is a folder, not a YAML file") from None
    except OSError as exc:
        raise ConfigError(f"{path}: cannot read: {exc.strerror or exc}") from None
    return parse_yaml(text, str(path))


def check_yaml_files(paths: list[str | Path]) -> None:
    """:func:`load_yaml` each existing file of ``paths`` (the workflow's config files), so that
    a duplicate key or a syntax error is one line naming the file and line."""
    for p in paths:
        if Path(p).is_file():
            load_yaml(p)
