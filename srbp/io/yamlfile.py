"""Strict YAML reading: every YAML text srbp reads (configuration files, topologies, topology
maps, ``--spec`` / ``--capture-spec`` texts and files) goes through :func:`parse_yaml`.

PyYAML's ``safe_load`` silently keeps the last of two equal keys in a mapping, its errors
carry no file name, and it builds an "alias bomb" (a kilobyte of nested ``&anchor`` / ``*alias``
references standing for a billion values) as shared references that any later walk expands.
:func:`load_yaml` reads with a loader that rejects duplicate keys and aliases that stand for
more than :data:`MAX_ALIAS_NODES` nodes in all (checked on the composed document, before
anything is built), and turns every problem into one :class:`~srbp.errors.ConfigError` line
naming the file, the line and what is wrong::

    config/config.yaml:12: duplicate key 'results' (first at line 3)
    config/config.yaml:7:5: not valid YAML: mapping values are not allowed here
    my_skeleton.yaml:4: YAML aliases expand to more than 10000 nodes (an alias bomb?)
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import yaml

from srbp.errors import ConfigError
from srbp.io.source import read_config_text

#: The most nodes that the aliases (``*name``) of one YAML document may stand for in all,
#: counting every node of every aliased subtree each time it is referred to. A document without
#: aliases has no limit; anchors for shared settings stay far below it.
MAX_ALIAS_NODES = 10_000


class _AliasBudget(yaml.YAMLError):
    """The aliases of a document stand for more than :data:`MAX_ALIAS_NODES` nodes."""

    def __init__(self, line: int | None, message: str) -> None:
        super().__init__(message)
        self.line, self.message = line, message

    def __str__(self) -> str:
        return self.message


def _check_aliases(root: yaml.Node) -> None:
    """Raise :class:`_AliasBudget` when the aliases under ``root`` expand beyond the budget or
    refer to a node that holds itself; linear in the distinct nodes (sizes are memoised)."""
    size: dict[int, int] = {}  # id(node) -> nodes of its expanded subtree
    seen: set[int] = set()     # distinct nodes met (a second meeting is an alias)
    expanded = 0
    stack: list[tuple[yaml.Node, bool]] = [(root, False)]
    open_: set[int] = set()
    while stack:
        node, done = stack.pop()
        key = id(node)
        children = _children(node)
        if done:
            open_.discard(key)
            size[key] = 1 + sum(size[id(c)] for c in children)
            continue
        if key in seen:  # an alias: its subtree counts again
            if key in open_:
                raise _AliasBudget(node.start_mark.line + 1,
                                   "a YAML alias refers to a node that contains it")
            expanded += size[key]
            if expanded > MAX_ALIAS_NODES:
                raise _AliasBudget(None, f"YAML aliases expand to more than {MAX_ALIAS_NODES} "
                                         "nodes (an alias bomb?)")
            continue
        seen.add(key)
        open_.add(key)
        stack.append((node, True))
        stack.extend((c, False) for c in reversed(children))


def _children(node: yaml.Node) -> list[yaml.Node]:
    if isinstance(node, yaml.SequenceNode):
        return list(node.value)
    if isinstance(node, yaml.MappingNode):
        return [n for pair in node.value for n in pair]
    return []


class _BoundedLoader(yaml.SafeLoader):
    """``SafeLoader`` that refuses alias bombs (:data:`MAX_ALIAS_NODES`)."""

    def get_single_node(self) -> yaml.Node | None:
        node = super().get_single_node()
        if node is not None:
            _check_aliases(node)
        return node


def safe_load(text: str) -> Any:
    """``yaml.safe_load`` of ``text`` that refuses alias bombs: a ``yaml.YAMLError`` whose
    message says so (for texts that are not files: ``--spec`` words)."""
    return yaml.load(text, Loader=_BoundedLoader)  # a SafeLoader subclass: safe


class _StrictLoader(_BoundedLoader):
    """``SafeLoader`` that refuses a mapping with two equal keys and alias bombs."""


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
    except _AliasBudget as exc:
        where = f"{source}:{exc.line}" if exc.line else source
        raise ConfigError(f"{where}: {exc.message}") from None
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


def load_yaml(path: str | Path, what: str = "YAML file") -> Any:
    """Read a YAML file strictly: :class:`ConfigError` on a syntax error, a duplicate key or an
    alias bomb (naming the file and line), on an unreadable, non-UTF-8 or not regular file
    (:func:`srbp.io.source.read_config_text`; ``what`` names the file in those messages)."""
    return parse_yaml(read_config_text(path, what), str(path))


def check_yaml_files(paths: list[str | Path]) -> None:
    """:func:`load_yaml` each existing path of ``paths`` (the workflow's config files, in the
    root ``Snakefile``), so that a duplicate key, a syntax error, an alias bomb or a FIFO is one
    line naming the file (and line): the run ends with that line on stderr, exit status 1
    (``SystemExit``; Snakemake would print its Snakefile traceback after a ``ConfigError``).

    What this cannot bound: Snakemake reads a ``--configfile`` itself before the ``Snakefile``
    runs, and merges it into its config with a recursive walk of every mapping, so a bomb of
    nested *mappings* there, or a FIFO given as ``--configfile``, hangs inside Snakemake before
    this check (a bomb of lists reaches it and is refused at once). ``config/config.yaml`` is
    checked before Snakemake reads it.
    """
    for p in paths:
        if Path(p).exists():
            try:
                load_yaml(p, "configuration file")
            except ConfigError as exc:
                raise SystemExit(str(exc)) from None
