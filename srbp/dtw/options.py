"""Command-line options shared by ``srbp dtw`` and ``srbp dtw-folds``, and their types."""

from __future__ import annotations

import argparse
from pathlib import Path

from srbp.dtw.people import parse_people_option
from srbp.errors import DTWInputError
from srbp.parallel import scheduler_address


def positive_int(text: str) -> int:
    """argparse type: an integer >= 1."""
    v = int(text)
    if v < 1:
        raise argparse.ArgumentTypeError(f"must be >= 1, got {v}")
    return v


def people_type(text: str) -> str | list[list[str]]:
    """argparse type of ``--people``: ``ordered``, ``unordered`` or groups (``A,B/C``)."""
    try:
        return parse_people_option(text)
    except DTWInputError as exc:
        raise argparse.ArgumentTypeError(str(exc)) from None


def tile_size(text: str) -> int | str:
    """argparse type of ``--tile-size``: ``auto`` or an integer >= 1."""
    return "auto" if text == "auto" else positive_int(text)


def add_common_arguments(p: argparse.ArgumentParser, what: str = "matrix dataset") -> None:
    """The options ``srbp dtw`` and ``srbp dtw-folds`` share (features, window, threads, ...)."""
    p.add_argument(
        "--features",
        nargs="+",
        action="append",
        required=True,
        type=Path,
        help="feature Parquet files of one feature set (one per capture group); repeat the "
        "option to join several feature sets frame by frame",
    )
    p.add_argument("--name", default=None, help="name of the (joined) representation")
    p.add_argument("--out", required=True, type=Path, help=f"{what} directory to write")
    p.add_argument(
        "--window",
        type=positive_int,
        default=None,
        help="Sakoe-Chiba window in frames, dtaidistance convention (1 = diagonal only; "
        "= tslearn sakoe_chiba_radius + 1); default: no band",
    )
    p.add_argument(
        "--transforms",
        nargs="+",
        default=None,
        metavar="NAME",
        help="one value transform per --features block, applied to its per-frame values "
        "before scales / weights and the join: none (default) or log1p",
    )
    p.add_argument(
        "--people",
        type=people_type,
        default="ordered",
        metavar="ordered|unordered|A,B/C",
        help="ordered (default): people compared in file order (A with A); unordered: each "
        "distance is the minimum over the permutations of the reference's people (column "
        "permutations derived from the feature names; the winner is stored in the column "
        "`permutation`); or groups of interchangeable people, e.g. A,B/C,D",
    )
    p.add_argument("--threads", type=positive_int, default=1, help="threads (local scheduler)")
    p.add_argument("--tile-size", type=tile_size, default="auto",
                   help="sequences per tile side (one Dask task per tile), or auto (default): "
                   "one tile up to 256 sequences on one thread, else about 4 tiles per worker "
                   "thread of the local or distributed scheduler, 32..256 a side; the layout "
                   "never changes a distance")
    p.add_argument("--scheduler", default=None, type=scheduler_address,
                   help="distributed scheduler address (tcp://host:8786); waits at most "
                   "SRBP_SCHEDULER_TIMEOUT (60) s for it and a worker. Default: local threads")
    p.add_argument(
        "--previous",
        type=Path,
        default=None,
        help=f"earlier {what} whose distances are reused when keyed the same",
    )
    p.add_argument("--summary", type=Path, default=None, help="also write a JSON summary here")
    p.add_argument("--quiet", action="store_true", help="no progress on stderr")
