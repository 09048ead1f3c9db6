"""The ``srbp`` command: every stage of the pipeline, runnable by hand or from Snakemake.

Errors the package raises on purpose (bad input, bad configuration) are printed as one line
naming the file and what is wrong, with exit status 2; no traceback.
"""

from __future__ import annotations

import argparse
import importlib
import json
import logging
import sys
from collections.abc import Callable

from srbp import __version__
from srbp.errors import SrbpError

log = logging.getLogger("srbp")

#: Subcommands whose modules add themselves through ``register(subparsers)`` and ``run(args)``;
#: a module is imported only when its subcommand runs, so every command starts fast.
STAGES: dict[str, tuple[str, str]] = {
    "features": ("srbp.features.command", "compute one feature set (rp, jd, srbp) of a group"),
    "dtw": ("srbp.dtw.command", "DTW distance matrix of a representation"),
    "dtw-folds": ("srbp.dtw.folds_command",
                  "DTW matrices per fold, block weights fitted on training folds"),
    "evaluate": ("srbp.evaluate.command", "cross-subject classification and retrieval"),
    "select": ("srbp.evaluate.select_command", "nested model selection across evaluations"),
    "report": ("srbp.report.command", "tables, figures and summary of the study"),
    "figure3": ("srbp.report.figure3_command", "Figure 3: pose and sequence similarity matrices"),
}


def _dataset_args(p: argparse.ArgumentParser) -> None:
    p.add_argument("--dataset", required=True, help="dataset name (e.g. sbu, synthetic)")
    p.add_argument(
        "--spec",
        default="{}",
        help="JSON of the dataset's config entry (kind, root, generator settings, folds)",
    )


def _spec(args: argparse.Namespace):
    from srbp.datasets.registry import DatasetSpec

    return DatasetSpec.from_dict(args.dataset, json.loads(args.spec))


def _cmd_ingest(args: argparse.Namespace) -> int:
    from srbp.ingest import ingest_group

    summary = ingest_group(_spec(args), args.group, args.out, topology=args.topology)
    if args.summary:
        from srbp.io.atomic import write_json_atomic

        write_json_atomic(summary, args.summary)
    print(json.dumps(summary))
    return 0


def _cmd_index(args: argparse.Namespace) -> int:
    from srbp.ingest import build_index

    n = build_index(args.frames, _spec(args).fold_map(), args.out)
    log.info("index of %s: %d sequences -> %s", args.dataset, n, args.out)
    return 0


def _cmd_groups(args: argparse.Namespace) -> int:
    for g in _spec(args).groups():
        print(g)
    return 0


def _cmd_topology(args: argparse.Namespace) -> int:
    import yaml

    from srbp.topology import builtin_names, load

    if args.list:
        from srbp.topology_map import builtin_map_names

        print("topologies: " + ", ".join(builtin_names()))
        print("maps: " + ", ".join(builtin_map_names()))
        return 0
    if args.map:
        from srbp.topology_map import load_map

        content = load_map(args.name, args.map).to_dict()
    else:
        content = load(args.name).to_dict()
    print(yaml.safe_dump(content, sort_keys=False), end="")
    return 0


def build_parser(
    command: str | None = None,
) -> tuple[argparse.ArgumentParser, dict[str, Callable]]:
    """The argument parser and a map from subcommand name to its handler.

    Only the stage module of ``command`` is imported; the other stages get a placeholder
    parser that carries their help line.
    """
    parser = argparse.ArgumentParser(
        prog="srbp",
        description="SRBP motion pipeline: ingest captures, extract features, DTW, evaluate.",
    )
    parser.add_argument("--version", action="version", version=f"srbp {__version__}")
    parser.add_argument("-v", "--verbose", action="store_true", help="debug logging")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    handlers: dict[str, Callable] = {}

    p = sub.add_parser("ingest", help="read one capture group and write its frames Parquet file")
    _dataset_args(p)
    p.add_argument("--group", required=True, help="capture group (an SBU set folder)")
    p.add_argument("--out", required=True, help="frames Parquet file to write")
    p.add_argument("--topology", default="kinect15", help="topology name or YAML file")
    p.add_argument("--summary", help="also write the job summary (JSON) here")
    handlers["ingest"] = _cmd_ingest

    p = sub.add_parser("index", help="write a dataset's sequence index from its frames files")
    _dataset_args(p)
    p.add_argument("--frames", nargs="+", required=True, help="frames Parquet files")
    p.add_argument("--out", required=True, help="index Parquet file to write")
    handlers["index"] = _cmd_index

    p = sub.add_parser("groups", help="list a dataset's capture groups")
    _dataset_args(p)
    handlers["groups"] = _cmd_groups

    p = sub.add_parser("topology", help="print a topology (built-in name or YAML file) or a map")
    p.add_argument("name", nargs="?", default="kinect15")
    p.add_argument("--map", metavar="TARGET",
                   help="print the map from NAME to TARGET (a topology or a map file) instead")
    p.add_argument("--list", action="store_true", help="list the built-in topologies and maps")
    handlers["topology"] = _cmd_topology

    for name, (modname, help_line) in STAGES.items():
        if name != command:
            sub.add_parser(name, help=help_line)
            continue
        mod = importlib.import_module(modname)
        mod.register(sub)
        handlers[name] = mod.run
    return parser, handlers


def _describe_os_error(exc: OSError) -> str:
    """``<file>: <what is wrong>`` for an OSError (pyarrow's carry only the path)."""
    name = exc.filename or (exc.args[0] if exc.args else "")
    if isinstance(exc, FileNotFoundError):
        return f"{name}: no such file or folder"
    if isinstance(exc, PermissionError):
        return f"{name}: permission denied"
    return f"{name}: {exc.strerror or exc}" if exc.filename else str(exc)


def _command_of(argv: list[str]) -> str | None:
    """The subcommand named in ``argv`` (the first word that is not an option)."""
    return next((a for a in argv if not a.startswith("-")), None)


def main(argv: list[str] | None = None) -> int:
    argv = sys.argv[1:] if argv is None else list(argv)
    parser, handlers = build_parser(_command_of(argv))
    args = parser.parse_args(argv)
    logging.basicConfig(
        level=logging.DEBUG if args.verbose else logging.INFO,
        format="%(asctime)s %(levelname)s %(name)s: %(message)s",
        stream=sys.stderr,
    )
    if not args.command:
        parser.print_help()
        return 1
    try:
        return int(handlers[args.command](args) or 0)
    except SrbpError as exc:
        print(f"srbp {args.command}: error: {exc}", file=sys.stderr)
        return 2
    except OSError as exc:  # a missing or unreadable file named on the command line
        print(f"srbp {args.command}: error: {_describe_os_error(exc)}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
