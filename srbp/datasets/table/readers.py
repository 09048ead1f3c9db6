"""Reading a table file into cells: delimited text (split here) and Parquet (with pyarrow).

Text files are split by this module rather than by ``pyarrow.csv``, because pyarrow's parser
reports neither the line of a row with the wrong number of values (``InvalidRow.number`` is
``None``) nor blank lines (they become rows of nulls), and every error must name its line.
No quoting: a delimiter inside a value is not supported. Parquet files are read with pyarrow;
their errors name the row (1-based).
"""

from __future__ import annotations

import re
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import pyarrow as pa
import pyarrow.parquet as pq

from srbp.datasets.table.settings import TableSettings
from srbp.errors import CaptureError
from srbp.io.source import check_regular, decode_text, plain_number, read_source, strict_number


@dataclass
class RawTable:
    """A file's columns as text cells (text files) or Arrow-converted values (Parquet).

    ``names`` are the header's names, or ``"1"``, ``"2"``, ... without a header; ``lines``
    the 1-based line (text) or row (Parquet) of each data row.
    """

    path: Path
    names: list[str]
    cells: list[list[Any]]
    lines: np.ndarray
    parquet: bool = False

    def error(self, row: int | None, message: str) -> CaptureError:
        """An error at data row ``row`` (0-based; ``None`` = the whole file)."""
        if row is None:
            return CaptureError(self.path, message)
        if self.parquet:
            return CaptureError(self.path, f"row {int(self.lines[row])}: {message}")
        return CaptureError(self.path, message, line=int(self.lines[row]))

    @property
    def n_rows(self) -> int:
        return len(self.lines)

    def column_index(self, ref: str | int, role: str) -> int:
        if isinstance(ref, int):
            if ref > len(self.names):
                raise self.error(None, f"column {ref} ({role}) does not exist: the file has "
                                 f"{len(self.names)} columns")
            return ref - 1
        if ref not in self.names:
            raise self.error(None, f"missing column {ref!r} ({role}); columns: "
                             f"{short_list(self.names)}")
        return self.names.index(ref)

    def floats(self, k: int, what: str) -> np.ndarray:
        """Column ``k`` as finite float64 values; the first bad cell is an error."""
        col = self.cells[k]
        if self.parquet and isinstance(col, np.ndarray) and col.dtype.kind == "f":
            out = col.astype(np.float64)
        else:
            try:
                if not _plain_cells(col):
                    raise ValueError("not a plain number")
                out = np.array([float(c) for c in col], dtype=np.float64)
            except (TypeError, ValueError):
                for r, c in enumerate(col):
                    try:
                        strict_number(c) if isinstance(c, str) else float(c)
                    except (TypeError, ValueError):
                        text = "empty" if c is None or c == "" else repr(c)
                        raise self.error(r, f"{what} (column {self.names[k]!r}) is not a "
                                         f"number: {text}") from None
                raise
        bad = np.flatnonzero(~np.isfinite(out))
        if bad.size:
            r = int(bad[0])
            raise self.error(r, f"{what} (column {self.names[k]!r}) is not finite ({out[r]})")
        return out

    def float_block(self, columns: Sequence[int], what: str) -> dict[int, np.ndarray]:
        """Several columns as finite float64 values (one conversion for text files)."""
        if not self.parquet and columns:
            try:
                block = np.array([self.cells[k] for k in columns], dtype=np.str_).astype(
                    np.float64)
            except ValueError:
                block = None
            if (block is not None and np.isfinite(block).all()
                    and all(_plain_cells(self.cells[k]) for k in columns)):
                return {k: block[i] for i, k in enumerate(columns)}
        return {k: self.floats(k, what) for k in columns}

    def strings(self, k: int) -> list[str]:
        return ["" if c is None else str(c).strip() for c in self.cells[k]]


def _plain_cells(col: Sequence[Any]) -> bool:
    """Every text cell of ``col`` is a plain number text (:func:`plain_number`: no ``1_0``);
    one pass over the joined text when every cell is text."""
    try:
        return plain_number("".join(col))
    except TypeError:  # numbers or None among the cells (Parquet)
        return all(not isinstance(c, str) or plain_number(c) for c in col)


def short_list(names: Sequence[str], n: int = 8) -> str:
    return ", ".join(names[:n]) + (f", … ({len(names)} in all)" if len(names) > n else "")


def read_text(path: Path, delimiter: str | None, header: bool, skip_rows: int) -> RawTable:
    """Split a delimited text file (``delimiter=None``: runs of whitespace) into cells.

    Every data line must have as many values as the first one (or the header).
    """
    text = decode_text(path, read_source(path), "utf-8-sig")
    lines = text.splitlines()
    while lines and not lines[-1].strip():
        lines.pop()
    first = skip_rows
    names: list[str] | None = None
    if header:
        if len(lines) <= first:
            raise CaptureError(path, "file is empty (no header line)")
        names = _split(lines[first], delimiter)
        names = [n.strip() for n in names]
        first += 1
    if len(lines) <= first:
        raise CaptureError(path, "file is empty (no frames)")
    rows: list[list[str]] = []
    width = len(names) if names is not None else None
    last = len(lines)
    for k in range(first, len(lines)):
        line = lines[k]
        if not line.strip():
            raise CaptureError(path, "blank line inside the data", line=k + 1)
        parts = _split(line, delimiter)
        if width is None:
            width = len(parts)
        if len(parts) != width:
            src = "the header has" if names is not None else "the first data line has"
            trunc = ("truncated last line (no line end): " if k + 1 == last
                     and not text.endswith(("\n", "\r")) else "")
            raise CaptureError(path, f"{trunc}{len(parts)} values, {src} {width}", line=k + 1)
        rows.append(parts)
    if names is None:
        names = [str(k + 1) for k in range(width or 0)]
    cells = [list(c) for c in zip(*rows, strict=True)]
    numbers = np.arange(first + 1, len(lines) + 1, dtype=np.int64)
    return RawTable(path=path, names=names, cells=cells, lines=numbers)


def _split(line: str, delimiter: str | None) -> list[str]:
    return line.split() if delimiter is None else line.split(delimiter)


def read_parquet(path: Path) -> RawTable:
    """A Parquet file's columns (numeric columns as NumPy arrays, others as Python values)."""
    try:
        check_regular(path)  # pyarrow would wait on a FIFO
        table = pq.read_table(path)
    except (OSError, pa.ArrowException) as exc:
        # pyarrow repeats the path ("Could not open Parquet input source '<path>': ..."): the
        # message names it once, and stays one short line
        why = re.sub(r"^Could not open Parquet input source '.*?': ", "", str(exc).strip())
        why = why.splitlines()[0] if why else type(exc).__name__
        why = why if len(why) <= 120 else why[:117] + "..."
        raise CaptureError(path, f"cannot read as Parquet: {why}") from exc
    if table.num_rows == 0:
        raise CaptureError(path, "file is empty (no frames)")
    cells: list[list[Any]] = []
    for col in table.columns:
        typ = col.type
        if pa.types.is_floating(typ) or pa.types.is_integer(typ):
            if col.null_count:
                cells.append(col.to_pylist())
            else:
                cells.append(col.to_numpy().astype(np.float64))
        else:
            if pa.types.is_dictionary(typ):
                col = col.cast(typ.value_type)
            cells.append(col.to_pylist())
    return RawTable(path=path, names=list(table.column_names), cells=cells,
                    lines=np.arange(1, table.num_rows + 1), parquet=True)


def read_raw(path: Path, cfg: TableSettings) -> RawTable:
    fmt = cfg.format_of(path)
    if fmt == "parquet":
        return read_parquet(path)
    delimiter = cfg.delimiter
    if delimiter is None:
        delimiter = {"csv": ",", "tsv": "\t", "whitespace": None}[fmt]
    return read_text(path, delimiter, cfg.header, cfg.skip_rows)

