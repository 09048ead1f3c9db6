"""The reliability corpus: generated malformed inputs, each of which must give one clear line.

Every case is *generated*: a format's ``build`` writes a small valid input into a scratch
folder, the case's function damages it in one way, and the real ``srbp`` command runs on it in
its own process (``test_corpus.py``). For an error case the test requires

* exit status 2;
* on stderr, exactly one line ``srbp <command>: error: <path>[:<line>]: <what>`` naming the
  file (or folder) the case returns and, when the case gives one, the line; ``<what>`` matches
  the case's ``expect`` pattern; the line is short (at most 300 characters), no traceback;
* nothing written: the command's output does not exist and its folder holds no temporary file;
* the other captures kept: when the format has an ``other`` command (the ingest of another
  capture group of the same damaged dataset), it still exits 0 and writes its output.

A case marked ``repaired=True`` is a defect the reader repairs: exit status 0, the output
written, and a ``repaired:`` line logged naming the file. A case marked ``quarantined=True``
is a capture the reader leaves out while it reads the rest of the group: exit status 0, the
output written without any sequence of the damaged file, and exactly one ``quarantined:`` line
naming the file (and line) and what is wrong.

Adding cases (the capture-format issues: BVH, tabular formats, ...)
--------------------------------------------------------------------
1. Create ``tests/reliability/cases_<format>.py`` (``corpus`` imports every ``cases_*.py``
   module of this folder, so nothing else needs editing).
2. Define the format once::

       FORMAT = Format(
           name="bvh",
           build=build_valid,   # (scratch: Path) -> root: Path, a valid input
           command=argv,        # (root: Path, out: Path) -> ["ingest", "--dataset", ...]
           output="frames.parquet",  # the file `command` writes (name under scratch/out/)
           other=argv_other,    # optional: (root, out) -> the command of another group
       )

3. Register one function per malformed-input kind::

       @case(FORMAT, "bad-channel-count", expect=r"expected \\d+ channel values")
       def _(root: Path) -> Where:
           path = root / "take.bvh"
           ...damage path...
           return Where(path, line=12)   # what the error must name

   Every kind the README's "Bad input" section lists for the format must have a case.
"""

from __future__ import annotations

import importlib
import pkgutil
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path


@dataclass(frozen=True)
class Where:
    """What an error must name: a file or folder, and optionally the line."""

    path: Path
    line: int | None = None


@dataclass(frozen=True)
class Format:
    """How to build a valid input of a format and run the command that reads it."""

    name: str
    build: Callable[[Path], Path]
    command: Callable[[Path, Path], list[str]]
    output: str = "out.parquet"
    #: optional command reading another capture group of the same input, which must still
    #: succeed (exit 0, ``other_output`` written) after the damage
    other: Callable[[Path, Path], list[str]] | None = None
    other_output: str = "other.parquet"


@dataclass(frozen=True)
class Case:
    """One generated malformed input."""

    format: Format
    name: str
    damage: Callable[[Path], Where]
    expect: str  # regular expression searched in the error line (after the path)
    repaired: bool = False
    #: the reader leaves the damaged capture out and reads the rest of its group: exit 0, the
    #: output written without it, one ``quarantined: <path>[:<line>]: <expect>`` line
    quarantined: bool = False

    @property
    def id(self) -> str:
        return f"{self.format.name}:{self.name}"


CASES: list[Case] = []


def case(fmt: Format, name: str, expect: str = "", repaired: bool = False,
         quarantined: bool = False
         ) -> Callable[[Callable[[Path], Where]], Callable[[Path], Where]]:
    """Register the decorated ``damage(root) -> Where`` as a case of ``fmt``."""

    def register(fn: Callable[[Path], Where]) -> Callable[[Path], Where]:
        if any(c.id == f"{fmt.name}:{name}" for c in CASES):
            raise ValueError(f"duplicate corpus case {fmt.name}:{name}")
        CASES.append(Case(fmt, name, fn, expect, repaired, quarantined))
        return fn

    return register


def all_cases() -> list[Case]:
    """Every registered case, after importing every ``cases_*`` module of this package."""
    for mod in pkgutil.iter_modules([str(Path(__file__).parent)]):
        if mod.name.startswith("cases_"):
            importlib.import_module(f"{__package__}.{mod.name}")
    return sorted(CASES, key=lambda c: c.id)


def spec_path(root: Path) -> Path:
    """Where a format keeps its dataset's settings: ``spec.json`` beside its input ``root``."""
    return root.parent / "spec.json"


def ingest_group(dataset: str, group: str) -> Callable[[Path, Path], list[str]]:
    """A format's command: ``srbp ingest`` of ``group`` of ``dataset``, whose settings are the
    JSON file :func:`spec_path` of the input."""

    def argv(root: Path, out: Path) -> list[str]:
        return ["ingest", "--dataset", dataset, "--spec", spec_path(root).read_text(),
                "--group", group, "--out", str(out)]

    return argv


def whole_file_cases(fmt: Format, file: Path, cases: dict[str, tuple[bytes | None, str]]
                     ) -> None:
    """Register one case of ``fmt`` per entry ``name: (data, expect)`` of ``cases``: the file
    ``<root>/<file>`` replaced by ``data`` (None: deleted); the error names that file."""
    for name, (data, expect) in cases.items():

        @case(fmt, name, expect)
        def _(root: Path, data: bytes | None = data) -> Where:
            path = root / file
            if data is None:
                path.unlink()
            else:
                path.write_bytes(data)
            return Where(path)

