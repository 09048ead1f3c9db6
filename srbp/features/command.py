"""``srbp features``: one feature set of one or more capture groups.

    srbp features --frames results/frames/sbu/s01s02.parquet \\
        --out results/features/sbu/srbp_limb/s01s02.parquet --name srbp_limb \\
        --spec '{"kind": "srbp", "level": "limb", "pairs": "inter", "step": 0.09}' --threads 2

    srbp features --kind jd --velocity --frames results/frames/sbu/*.parquet \\
        --out-dir results/features/sbu/jd_vel --name jd_vel

Several groups in one process: ``--frames F1 F2 ... --out O1 O2 ...`` (pairwise), or
``--out-dir DIR`` (one file per frames file, same file name). The feature set is ``--spec``
(JSON, YAML or ``KEY=VALUE`` words: ``--spec kind=srbp step=0.05``) or ``--kind`` with
``--step/--level/--pairs`` (srbp) and ``--velocity`` (any kind).

``--cache DIR``: a folder of reusable results kept across runs. A group whose frames file
(its bytes), feature set and ``--cache-key`` are unchanged is served from ``DIR`` (a hard link)
instead of being recomputed (after a check that the cached file is readable and holds the rows
it records; a damaged one is logged and recomputed), and every computed group is stored there.
The workflow runs one job per feature set over all groups (a process per group would cost
more than the features), and a new capture group then costs only its own features.
"""

from __future__ import annotations

import argparse
import logging
import sys
from pathlib import Path

from srbp.cliutil import parse_spec, subcommand
from srbp.errors import ConfigError
from srbp.features.cache import FeatureCache, extract_cached
from srbp.features.featuresets import FeatureSpec
from srbp.io.atomic import write_json_atomic
from srbp.parallel import scheduler_choice
from srbp.topology import load as load_topology

log = logging.getLogger(__name__)

NAME = "features"


def register(subparsers) -> argparse.ArgumentParser:
    """Add the ``features`` subcommand to an ``argparse`` subparsers object."""
    p = subcommand(subparsers, NAME, "compute one feature set (rp, jd, srbp) of capture groups",
                   __doc__)
    p.add_argument("--frames", required=True, nargs="+",
                   help="frames Parquet file(s), one per capture group")
    out = p.add_mutually_exclusive_group(required=True)
    out.add_argument("--out", nargs="+",
                     help="features Parquet file(s) to write, one per --frames file")
    out.add_argument("--out-dir", dest="out_dir",
                     help="folder to write one features file per --frames file (same name)")
    p.add_argument("--cache", metavar="DIR",
                   help="folder of reusable results: a group whose frames file, feature set "
                   "and --cache-key are unchanged is linked from it instead of recomputed")
    p.add_argument("--cache-key", default="",
                   help="extra text of the cache key (e.g. a digest of the code)")
    p.add_argument("--name", help="feature-set name stored in the metadata (default: the kind)")
    p.add_argument("--spec", nargs="+", metavar="SPEC",
                   help="feature set as JSON, YAML or KEY=VALUE words, e.g. "
                   "'{\"kind\": \"srbp\", \"step\": 0.09}' or kind=srbp step=0.09")
    p.add_argument("--kind", choices=("rp", "jd", "srbp"), help="feature kind (without --spec)")
    p.add_argument("--step", type=float, help="srbp: feature-point spacing, metres (0.09)")
    p.add_argument("--level", choices=("limb", "body"), help="srbp: part level (limb)")
    p.add_argument("--pairs", choices=("inter", "intra", "all"), help="srbp: pairs (inter)")
    p.add_argument("--velocity", action="store_true", default=None,
                   help="any kind: the per-frame rate of change of its values instead")
    p.add_argument("--threads", type=int, default=1, help="Dask workers in this job (1)")
    p.add_argument(
        "--scheduler", type=scheduler_choice,
        help="threads | processes | synchronous | a distributed address (tcp://host:8786); "
        "default: local threads",
    )
    p.add_argument("--topology", help="topology name or YAML (default: the frames file's)")
    p.add_argument("--summary", help="also write the run summary (JSON) here")
    p.set_defaults(func=run)
    return p


def spec_from_args(args: argparse.Namespace) -> dict:
    """The feature-set dict from ``--spec`` or ``--kind/--step/--level/--pairs/--velocity``."""
    extra = {k: getattr(args, k) for k in ("step", "level", "pairs", "velocity")
             if getattr(args, k, None)}
    if args.spec:
        if args.kind:
            raise ConfigError("give either --spec or --kind, not both")
        return {**parse_spec(args.spec), **extra}
    if not args.kind:
        raise ConfigError("give --spec or --kind")
    return {"kind": args.kind, **extra}


def out_paths(args: argparse.Namespace) -> list[str]:
    """The output file of each ``--frames`` file (``--out``, or ``--out-dir``/<frames name>)."""
    if args.out_dir is None:
        return list(args.out)
    names = [Path(f).name for f in args.frames]
    if len(set(names)) != len(names):
        raise ConfigError("--out-dir: two --frames files have the same name; give --out")
    return [str(Path(args.out_dir) / n) for n in names]


def _not_quarantined(frames: list[str], outs: list[str]) -> tuple[list[str], list[str]]:
    """The ``(frames, out)`` pairs whose frames file is not a group's quarantine record
    (:func:`srbp.ingest.write_quarantine`): a quarantined group gets no features file."""
    from srbp.quarantine import quarantined_of

    for o in outs:  # the job's folder exists even when every group is quarantined
        Path(o).parent.mkdir(parents=True, exist_ok=True)
    keep = []
    for f, o in zip(frames, outs, strict=True):
        why = quarantined_of(f)
        if why is None:
            keep.append((f, o))
        else:
            log.warning("%s: group quarantined, no features: %s", f, why)
    return [f for f, _ in keep], [o for _, o in keep]


def run(args: argparse.Namespace) -> int:
    """Run the subcommand; returns the exit status (errors raise :class:`SrbpError`)."""
    if not logging.getLogger().handlers:
        logging.basicConfig(
            level=logging.INFO,
            stream=sys.stderr,
            format="%(asctime)s %(levelname)s %(name)s: %(message)s",
        )
    spec = FeatureSpec.from_dict(spec_from_args(args))
    topology = load_topology(args.topology) if args.topology else None
    outs = out_paths(args)
    if len(args.frames) != len(outs):
        raise ConfigError(f"{len(args.frames)} --frames files but {len(outs)} --out files")
    for frames in args.frames:
        if not Path(frames).is_file():
            raise ConfigError(f"{frames}: no such frames file")
    frames, outs = _not_quarantined(args.frames, outs)
    cache = FeatureCache(Path(args.cache), args.cache_key, args.topology) if args.cache else None
    summaries = extract_cached(frames, outs, args.name or spec.kind, spec, cache,
                               threads=args.threads, scheduler=args.scheduler,
                               topology=topology)
    if args.summary:
        write_json_atomic(summaries[0] if len(summaries) == 1 else summaries, args.summary)
    return 0
