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
import hashlib
import json
import logging
import sys
from pathlib import Path

from srbp.errors import ConfigError

NAME = "features"


def register(subparsers) -> argparse.ArgumentParser:
    """Add the ``features`` subcommand to an ``argparse`` subparsers object."""
    from srbp.cliutil import subcommand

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
        "--scheduler",
        help="threads | processes | synchronous | a distributed address (tcp://host:8786); "
        "default: local threads",
    )
    p.add_argument("--topology", help="topology name or YAML (default: the frames file's)")
    p.add_argument("--summary", help="also write the run summary (JSON) here")
    p.set_defaults(func=run)
    return p


def spec_from_args(args: argparse.Namespace) -> dict:
    """The feature-set dict from ``--spec`` or ``--kind/--step/--level/--pairs/--velocity``."""
    from srbp.cliutil import parse_spec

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
    args.out = out_paths(args)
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
        if cached is not None and cached.exists() and _usable(cached, log):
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
                    old.unlink(missing_ok=True)  # another job may have removed it first
                link_file(out, cached)
            summaries.append(result.to_dict())
    log.info("features %s: %d group(s) computed, %d reused", name, len(todo),
             len(summaries) - len(todo))
    if args.summary:
        from srbp.io.atomic import write_json_atomic

        write_json_atomic(summaries[0] if len(summaries) == 1 else summaries, args.summary)
    return 0


def _usable(cached: Path, log: logging.Logger) -> bool:
    """Whether a cache file can be reused: a readable Parquet file holding the number of rows
    its metadata records (``n_frames``); a damaged one is logged and recomputed."""
    import pyarrow as pa
    import pyarrow.parquet as pq

    from srbp.io.parquet import read_metadata

    try:
        rows = pq.read_metadata(cached).num_rows
        recorded = read_metadata(cached).get("n_frames")
    except (OSError, ValueError, pa.ArrowException) as exc:
        why = f"unreadable ({exc})"
    else:
        if recorded is None or rows == recorded:
            return True
        why = f"{rows} rows, its metadata records {recorded}"
    log.warning("cache entry %s is damaged (%s): not reused, recomputed", cached, why)
    return False


def _cache_entry(args: argparse.Namespace, frames: str, out: str, name: str, spec) -> Path:
    """Cache file of one group: keyed by the frames file's bytes, the set and ``--cache-key``."""
    from srbp.features.featuresets import params_digest

    h = hashlib.sha256(Path(frames).read_bytes())
    h.update(json.dumps([name, params_digest(spec), args.cache_key, args.topology]).encode())
    return Path(args.cache) / f"{Path(out).stem}.{h.hexdigest()[:20]}.parquet"
