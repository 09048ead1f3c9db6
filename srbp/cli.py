"""The ``srbp`` command: every stage of the pipeline, runnable by hand or from Snakemake.

Errors the package raises on purpose (bad input, bad configuration) are printed as one line
naming the file and what is wrong, with exit status 2; no traceback.

Start-up: this module imports only the standard library and :mod:`srbp.errors` /
:mod:`srbp.cliutil`; a command's handler imports what it needs (NumPy, pyarrow, PyYAML and the
stage modules cost more than the rest of ``srbp --help`` together).
"""

from __future__ import annotations

import argparse
import importlib
import io
import json
import logging
import sys
from collections.abc import Callable
from pathlib import Path
from typing import TYPE_CHECKING

from srbp import __version__
from srbp.cliutil import pairs, parse_spec
from srbp.errors import ConfigError, SrbpError

if TYPE_CHECKING:
    from srbp.datasets.registry import DatasetSpec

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
    "show": ("srbp.show", "draw a sequence's skeletons over time (key poses PNG, or GIF)"),
    "summary": ("srbp.report.run_summary",
                "end-of-run summary: report files, Table 1's main rows, the logs' warnings"),
    "model": ("srbp.query.model_command",
              "train an evaluation's classifiers on every labelled sequence and persist them"),
    "query": ("srbp.query.command",
              "nearest library sequences and predicted class of new captures"),
    "run": ("srbp.run_command",
            "the scheduled workflow run: refuses a live run, recovers from a dead one"),
}


#: The configuration a dataset's entry is read from when ``--spec`` is not given.
DEFAULT_CONFIG = "config/config.yaml"


def _dataset_args(p: argparse.ArgumentParser) -> None:
    p.add_argument("--dataset", required=True,
                   help="dataset name: a datasets.<name> entry (e.g. sbu, synthetic, cmu)")
    p.add_argument(
        "--spec",
        nargs="+",
        default=None,
        metavar="SPEC",
        help="the dataset's config entry (kind, root, generator settings, folds) as JSON, YAML "
        "or KEY=VALUE words, e.g. --spec root=/data/sbu_clean or --spec '{n_sets: 10}'; "
        "default: the entry datasets.<dataset> of --config",
    )
    p.add_argument(
        "--config",
        default=None,
        metavar="FILE",
        help=f"workflow configuration to read the dataset's entry from when --spec is not "
        f"given (default: {DEFAULT_CONFIG} when it exists, so that a command run by hand in "
        "the repository sees what the workflow runs; else the built-in defaults)",
    )


def _spec(args: argparse.Namespace) -> DatasetSpec:
    """The dataset of ``--dataset``: from ``--spec``, else from the config's entry."""
    from srbp.datasets.registry import DatasetSpec  # imports pyarrow

    if args.spec is not None:
        return DatasetSpec.from_dict(args.dataset, parse_spec(args.spec))
    path = args.config or (DEFAULT_CONFIG if Path(DEFAULT_CONFIG).is_file() else None)
    if path is None:
        log.info("dataset %r: built-in defaults (no --spec, no %s)", args.dataset, DEFAULT_CONFIG)
        return DatasetSpec.from_dict(args.dataset, {})
    from srbp.io.yamlfile import load_yaml

    cfg = load_yaml(path, "configuration file") or {}
    entry = (cfg.get("datasets") or {}).get(args.dataset)
    if entry is None:
        raise ConfigError(f"{path}: no entry datasets.{args.dataset} (give --spec)")
    log.info("dataset %r: settings from %s", args.dataset, path)
    return DatasetSpec.from_dict(args.dataset, entry)


def _cmd_ingest(args: argparse.Namespace) -> int:
    from srbp.errors import CaptureError
    from srbp.ingest import ingest_group, write_quarantine

    spec = _spec(args)
    try:
        summary = ingest_group(spec, args.group, args.out, topology=args.topology)
    except CaptureError as exc:
        if not args.quarantine:
            raise
        summary = write_quarantine(spec, args.group, args.out, str(exc), args.topology)
    if args.summary:
        from srbp.io.atomic import write_json_atomic

        write_json_atomic(summary, args.summary)
    print(json.dumps(summary))
    return 0


def _cmd_index(args: argparse.Namespace) -> int:
    from srbp.ingest import build_index

    spec = _spec(args)
    if spec.kind == "sbu" and spec.options.get("root") and spec.root.is_dir():
        spec.groups()  # logs one line per entry of the release folder that is not a set
    refused = pairs(args.quarantined, "--quarantined")
    n = build_index(args.frames, spec.fold_map(), args.out, spec, refused)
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


def _ingest_args(p: argparse.ArgumentParser) -> None:
    _dataset_args(p)
    p.add_argument("--group", required=True, help="capture group (an SBU set folder, a "
                   "synthetic set, ...; srbp groups lists them)")
    p.add_argument("--out", required=True, help="frames Parquet file to write")
    p.add_argument("--topology", default="kinect15", help="topology name or YAML file")
    p.add_argument("--summary", help="also write the job summary (JSON) here")
    p.add_argument("--quarantine", action="store_true",
                   help="a capture that cannot be read quarantines the group instead: its "
                        "--out is a record of the one-line error, no frames (exit status 0)")


def _index_args(p: argparse.ArgumentParser) -> None:
    _dataset_args(p)
    p.add_argument("--frames", nargs="+", required=True, help="frames Parquet files")
    p.add_argument("--out", required=True, help="index Parquet file to write")
    p.add_argument("--quarantined", nargs="*", default=[], metavar="GROUP=WHY",
                   help="groups left out (refused names), recorded with the quarantine "
                        "records among --frames in the index's metadata")


def _topology_args(p: argparse.ArgumentParser) -> None:
    p.add_argument("name", nargs="?", default="kinect15",
                   help="built-in name or YAML file (default kinect15)")
    p.add_argument("--map", metavar="TARGET",
                   help="print the map from NAME to TARGET (a topology or a map file) instead")
    p.add_argument("--list", action="store_true", help="list the built-in topologies and maps")


#: The commands defined in this module: name -> (help line, description, the function that
#: adds its arguments, its handler).
COMMANDS: dict[str, tuple[str, str, Callable[[argparse.ArgumentParser], None],
                          Callable[[argparse.Namespace], int]]] = {
    "ingest": (
        "read one capture group and write its frames Parquet file",
        "Read every capture of one group (an SBU set folder, a generated synthetic set, a "
        "group of a bvh or table dataset) and write its frames Parquet file (one row per "
        "sequence, frame, person and joint; metres) atomically; prints a JSON summary. A "
        "capture that cannot be read stops the command with one line naming the file and line "
        "(exit status 2), or with --quarantine (the workflow) writes the group's quarantine "
        "record instead (exit status 0).",
        _ingest_args, _cmd_ingest),
    "index": (
        "write a dataset's sequence index from its frames files",
        "Write the index Parquet file of a dataset (one row per sequence: label, group, fold, "
        "frames, persons, participants, repairs, source, checksum) from its frames files; a "
        "group without a fold gets fold = null and is named in the log.",
        _index_args, _cmd_index),
    "groups": (
        "list a dataset's capture groups",
        "Print the capture groups of a dataset (SBU set folders, synthetic sets, the groups a "
        "bvh or table dataset lists), one a line, with the settings of --spec or, by default, "
        "of the workflow's config (so the synthetic default lists the 10 sets the default run "
        "uses).",
        _dataset_args, _cmd_groups),
    "topology": (
        "print a topology (built-in name or YAML file) or a map",
        "Print a skeleton topology as YAML: joints, bones (parent-child), limb groups, root "
        "joints and vertical axis (other skeletons are YAML files with the same keys); with "
        "--map, the map from it to another topology; --list names the built-in topologies and "
        "maps.",
        _topology_args, _cmd_topology),
}
#: command -> the example its help ends with
EPILOGS: dict[str, str] = {
    "ingest": "example: srbp ingest --dataset sbu --spec root=../shared/data/sbu_clean "
              "--group s01s02 --out frames/s01s02.parquet",
}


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

    for name, (help_line, description, add_arguments, handler) in COMMANDS.items():
        p = sub.add_parser(name, help=help_line, description=description,
                           epilog=EPILOGS.get(name))
        add_arguments(p)
        handlers[name] = handler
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
    # a command with ``passthrough`` (srbp run) gets the arguments it does not know
    args, unknown = parser.parse_known_args(argv)
    if unknown and getattr(args, "passthrough", None) is None:
        parser.error(f"unrecognized arguments: {' '.join(unknown)}")
    if unknown:
        args.passthrough = unknown
    logging.basicConfig(
        level=logging.DEBUG if args.verbose else logging.INFO,
        format="%(asctime)s %(levelname)s %(name)s: %(message)s",
        stream=sys.stderr,
    )
    # stdout a line at a time: when it and the log (stderr) go to one file or pipe, each of
    # its lines (a command's closing JSON line too) is whole, never split by a log line
    if isinstance(sys.stdout, io.TextIOWrapper):
        sys.stdout.reconfigure(line_buffering=True)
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
