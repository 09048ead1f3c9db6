"""The ``srbp features`` subcommand: one feature set of one capture group.

    srbp features --frames results/frames/sbu/s01s02.parquet \\
        --out results/features/sbu/srbp_limb/s01s02.parquet --name srbp_limb \\
        --spec '{"kind": "srbp", "level": "limb", "pairs": "inter", "step": 0.09}' --threads 2

Several groups in one process: ``--frames F1 F2 ... --out O1 O2 ...`` (pairwise). With
``--cache DIR`` a group whose frames file, feature set and ``--cache-key`` are unchanged is
served from the cache (a hard link) instead of being recomputed: the workflow runs one job per
feature set over all groups (a process per group would cost more than the features), and a new
capture group then costs only its own features.

``--spec`` may be replaced by ``--kind`` (plus ``--step/--level/--pairs`` for srbp). Heavy
modules are imported in :func:`run` only, so registering the subcommand costs nothing.
"""

from __future__ import annotations

import argparse
import hashlib
import json
import logging
import sys
from pathlib import Path

from srbp.errors import ConfigError

NAME = "features"


def register(subparsers) -> argparse.ArgumentParser:
    """Add the ``features`` subcommand to an ``argparse`` subparsers object."""
    p = subparsers.add_parser(
        NAME,
        help="compute one feature set (rp, jd, srbp) of one frames file",
        description="Compute one feature set for every sequence of a frames Parquet file and "
        "write a features Parquet file (atomically).",
    )
    p.add_argument("--frames", required=True, nargs="+",
                   help="frames Parquet file(s), one per capture group")
    p.add_argument("--out", required=True, nargs="+",
                   help="features Parquet file(s) to write, one per --frames file")
    p.add_argument("--cache", help="folder of reusable results (see the module docstring)")
    p.add_argument("--cache-key", default="",
                   help="extra text of the cache key (e.g. a digest of the code)")
    p.add_argument("--name", help="feature-set name stored in the metadata (default: the kind)")
    p.add_argument("--spec", help='feature-set JSON, e.g. \'{"kind": "srbp", "step": 0.09}\'')
    p.add_argument("--kind", choices=("rp", "jd", "srbp"), help="feature kind (without --spec)")
    p.add_argument("--step", type=float, help="srbp: feature-point spacing, metres (0.09)")
    p.add_argument("--level", choices=("limb", "body"), help="srbp: part level (limb)")
    p.add_argument("--pairs", choices=("inter", "intra", "all"), help="srbp: pairs (inter)")
    p.add_argument("--threads", type=int, default=1, help="Dask workers in this job (1)")
    p.add_argument(
        "--scheduler",
        help="threads | processes | synchronous | a distributed address (tcp://host:8786); "
        "default: local threads",
    )
    p.add_argument("--topology", help="topology name or YAML (default: the frames file's)")
    p.add_argument("--summary", help="also write the run summary (JSON) here")
    p.set_defaults(func=run)
    return p


def spec_from_args(args: argparse.Namespace) -> dict:
    """The feature-set dict from ``--spec`` or ``--kind/--step/--level/--pairs``."""
    extra = {k: getattr(args, k) for k in ("step", "level", "pairs") if getattr(args, k, None)}
    if args.spec:
        if args.kind:
            raise ConfigError("give either --spec or --kind, not both")
        try:
            spec = json.loads(args.spec)
        except json.JSONDecodeError as exc:
            raise ConfigError(f"--spec is not valid JSON: {exc}") from None
        if not isinstance(spec, dict):
            raise ConfigError("--spec must be a JSON object")
        return {**spec, **extra}
    if not args.kind:
        raise ConfigError("give --spec JSON or --kind")
    return {"kind": args.kind, **extra}


def run(args: argparse.Namespace) -> int:
    """Run the subcommand; returns the exit status (errors raise :class:`SrbpError`)."""
    from srbp.features.extract import extract_groups
    from srbp.features.featuresets import FeatureSpec
    from srbp.io.atomic import link_file

    if not logging.getLogger().handlers:
        logging.basicConfig(
            level=logging.INFO,
            stream=sys.stderr,
            format="%(asctime)s %(levelname)s %(name)s: %(message)s",
        )
    spec = FeatureSpec.from_dict(spec_from_args(args))
    topology = None
    if args.topology:
        from srbp.topology import load

        topology = load(args.topology)
    if len(args.frames) != len(args.out):
        raise ConfigError(f"{len(args.frames)} --frames files but {len(args.out)} --out files")
    for frames in args.frames:
        if not Path(frames).is_file():
            raise ConfigError(f"{frames}: no such frames file")
    name = args.name or spec.kind
    log = logging.getLogger(__name__)
    summaries: list[dict] = []
    todo: list[tuple[str, str, Path | None]] = []
    for frames, out in zip(args.frames, args.out, strict=True):
        cached = _cache_entry(args, frames, out, name, spec) if args.cache else None
        if cached is not None and cached.exists():
            link_file(cached, out)
            log.info("%s: reused %s", out, cached)
            summaries.append({"path": out, "reused": str(cached)})
        else:
            todo.append((frames, out, cached))
    if todo:
        results = extract_groups(
            [(f, o) for f, o, _ in todo], name, spec, threads=args.threads,
            scheduler=args.scheduler, topology=topology,
        )
        for (_, out, cached), result in zip(todo, results, strict=True):
            if cached is not None:
                for old in cached.parent.glob(f"{Path(out).stem}.*.parquet"):
                    old.unlink()
                link_file(out, cached)
            summaries.append(result.to_dict())
    log.info("features %s: %d group(s) computed, %d reused", name, len(todo),
             len(summaries) - len(todo))
    if args.summary:
        from srbp.io.atomic import write_json_atomic

        write_json_atomic(summaries[0] if len(summaries) == 1 else summaries, args.summary)
    return 0


def _cache_entry(args: argparse.Namespace, frames: str, out: str, name: str, spec) -> Path:
    """Cache file of one group: keyed by the frames file's bytes, the set and ``--cache-key``."""
    from srbp.features.featuresets import params_digest

    h = hashlib.sha256(Path(frames).read_bytes())
    h.update(json.dumps([name, params_digest(spec), args.cache_key, args.topology]).encode())
    return Path(args.cache) / f"{Path(out).stem}.{h.hexdigest()[:20]}.parquet"
