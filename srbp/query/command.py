"""``srbp query``: which library sequences is a new capture most like, and what is it?

Example::

    srbp query new/001 new/002/skeleton_pos.txt --library results --dataset sbu \\
        [--model jd+jd_vel] [--k 10] [--out answers.parquet|answers.json] [--plot q.png]

For each capture: read it with the ingest's reader of the library dataset's kind and its
settings as the library's index records them (SBU, BVH or a joint table, with the dataset's
units, frame rate, map and resampling; ``--capture-spec`` reads them as another dataset entry:
a YAML file, ``CONFIG.yaml:DATASET`` such as ``config/cmu_pairs.yaml:cmu``, or JSON, YAML or
``KEY=VALUE``; one file per person joined by ``+``: ``a.bvh+b.bvh``; see
:mod:`srbp.query.captures`). A
rejected capture gets the ingest's one-line error, and the others are still answered (exit
status 2 then); with ``--frames``, a group's quarantine record (its ingest failed) and the
groups of ``--quarantined`` are listed in the answers' metadata. Then compute the features
of the model's representations with the library dataset's settings, the exact ``k`` nearest
library sequences and the DTW to them and to the model's training sequences (minimised over
person orderings when the library's dataset has ``people: unordered``; see
:mod:`srbp.query.engine`), and print the ``k`` nearest sequences (id, label, group, distance,
which person ordering matched) and the model's predicted class with its decision values (the model:
``results/models/<dataset>/<model>/``, default ``selected`` when present, else the first;
see :mod:`srbp.query.model`), its calibrated class probabilities, and the answer: the
predicted class, or ``unknown`` when the capture is outside the library (its nearest-neighbour
distance above the model's percentile threshold of the library's own) or the predicted class's
probability is below the model's threshold (:mod:`srbp.query.unknown`). ``--retarget`` sets
each capture's bone lengths to the library's mean skeleton first (:mod:`srbp.query.retarget`).
``--out`` writes the same (``.json``: a list of answers;
``.parquet``: one row per capture and neighbour rank, documented columns); ``--plot`` draws the
query's representative pose beside its nearest neighbours' and the DTW alignment with the
nearest (one file per capture: ``q.png``, or ``q-2.png``, ... with several captures).
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

from srbp.cliutil import pairs
from srbp.errors import ConfigError


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add the ``query`` subcommand."""
    p = subparsers.add_parser("query", help="nearest library sequences and predicted class "
                              "of new captures", description=__doc__.split("\n\n")[0])
    p.add_argument("captures", nargs="*", help="capture files (or an SBU sequence folder) in "
                   "the library dataset's format; one file per person joined by '+' "
                   "(a.bvh+b.bvh)")
    p.add_argument("--capture-spec", nargs="+", default=None, metavar="SPEC",
                   help="read the captures as this dataset entry instead of with the library "
                        "dataset's recorded settings: a YAML file of the entry, CONFIG.yaml:"
                        "DATASET (a dataset of a workflow config, e.g. config/cmu_pairs.yaml:"
                        "cmu), or JSON, YAML or KEY=VALUE with its kind (e.g. '{kind: bvh, "
                        "map_to: kinect15, units: cmu, fps_out: 15}'), merged in order")
    p.add_argument("--frames", nargs="+", type=Path, default=[],
                   help="ingested frames files (srbp ingest): every sequence is a capture")
    p.add_argument("--previous", type=Path, default=None,
                   help="an earlier --out Parquet file: captures answered there with the same "
                        "checksum, model and library are copied, not recomputed")
    p.add_argument("--keep-copy", type=Path, default=None,
                   help="also write the Parquet answers here (the next run's --previous)")
    p.add_argument("--library", required=True, type=Path,
                   help="the results folder of the study (holding features/, index/, models/)")
    p.add_argument("--dataset", required=True, help="library dataset name (e.g. sbu)")
    p.add_argument("--model", default=None,
                   help="model (evaluation) name; default: selected, else the first. Its "
                        "answer is 'unknown' for a capture outside the library or below its "
                        "probability threshold (the thresholds it was trained with: srbp model "
                        "--max-nn-percentile, --min-probability)")
    p.add_argument("--k", type=int, default=10, help="neighbours to list (10)")
    p.add_argument("--out", type=Path, default=None, help="write the answers (.json/.parquet)")
    p.add_argument("--plot", type=Path, default=None, help="PNG: poses and DTW alignment")
    p.add_argument("--retarget", action="store_true",
                   help="set each capture's bone lengths to the library's mean skeleton (mean "
                        "over the model's training sequences) before its features, bone "
                        "directions and each person's root kept: for bodies of another "
                        "dataset (JD is not scale-free)")
    p.add_argument("--threads", type=int, default=1, help="numba threads of the DTW (1)")
    p.add_argument("--quarantined", nargs="*", default=[], metavar="GROUP=WHY",
                   help="capture groups left out (names the study refused), listed with the "
                        "quarantine records among --frames in the answers' metadata")


def check_args(args: argparse.Namespace) -> None:
    """Refuse contradictory or impossible options (a one-line :class:`ConfigError`)."""
    if args.k < 1:
        raise ConfigError(f"--k must be >= 1, got {args.k}")
    if not args.captures and not args.frames:
        raise ConfigError("name captures (files or folders) or --frames files")
    if args.out is not None and args.out.suffix not in (".json", ".parquet"):
        raise ConfigError(f"--out {args.out}: give a .json or .parquet file")
    if (args.previous is not None or args.keep_copy is not None) and (
            args.out is None or args.out.suffix != ".parquet"):
        raise ConfigError("--previous and --keep-copy need a Parquet --out")


def run(args: argparse.Namespace) -> int:
    """Answer every capture; exit 2 if any was rejected (the others are still answered)."""
    check_args(args)
    import numba

    numba.set_num_threads(max(1, min(args.threads, numba.config.NUMBA_NUM_THREADS)))
    from srbp.query.answers import Outputs, answer_captures  # pyarrow, numba
    from srbp.query.captures import capture_spec as read_spec
    from srbp.query.engine import Engine

    capture_spec = None if args.capture_spec is None else read_spec(args.capture_spec)
    engine = Engine(args.library, args.dataset, args.model, k=args.k,
                    capture_spec=capture_spec, retarget=args.retarget)
    refused = pairs(args.quarantined, "--quarantined")
    done = answer_captures(engine, args.captures, args.frames,
                           Outputs(args.out, args.keep_copy, args.plot), args.previous, refused)
    summary = {"answered": len(done.answers), "reused": len(done.reused),
               "rejected": done.rejected, "quarantined": len(done.quarantined),
               "model": engine.evaluation, "retargeted": args.retarget,
               "out": str(args.out) if args.out else None}
    print(json.dumps(summary))
    return 2 if done.rejected else 0
