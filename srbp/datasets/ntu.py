"""Dataset kind ``ntu``: NTU RGB+D (60) and NTU RGB+D 120 skeleton files (``.skeleton``).

A ``datasets.<name>`` entry::

    ntu:
      kind: ntu
      root: /data/nturgb+d_skeletons      # the .skeleton files (searched recursively)
      missing_list: /data/NTU_RGBD_samples_with_missing_skeletons.txt   # optional
      protocol: cross_subject             # cross_subject | cross_view | cross_setup
      classes: [A050, A058]               # optional; default: the mutual actions
      map_to: kinect15                    # default; null keeps the 25 Kinect v2 joints
      fps_out: 15                         # optional resampling (the files are 30 fps)
      max_missing_frames: 10              # longest body gap that is repaired

**The file format** (the dataset's own reader, ``read_skeleton_file.m``): a text file of
whitespace-separated values; line 1 the frame count; per frame a line with the body count,
then per body a line of 10 values (body id, clipped edges, left hand confidence and state,
right hand confidence and state, restricted, lean x, lean y, tracking state), a line with
the joint count (25), and one line of 12 values per joint: ``x y z`` in metres (camera space,
+Y up), depth-image ``x y``, colour-image ``x y``, orientation quaternion ``w x y z``, tracking
state. The joints are Kinect v2's, in the SDK's order (topology ``kinect25``).

**File names** ``SsssCcccPpppRrrrAaaa`` give the setup, camera, performer, replication and
action; the action gives the label (:data:`ACTIONS`, the published names, as identifiers:
``A058`` is ``handshaking``). NTU RGB+D holds setups 1-17 and actions 1-60, NTU RGB+D 120
setups 1-32 and actions 1-120.

**Classes**: by default the two-person (mutual) actions of the release found: A050-A060 when
every file is of NTU RGB+D (actions <= 60), else also A106-A120. ``classes:`` lists others
(codes ``A050`` or numbers).

**Groups and protocols.** A group is the unit of ingest (one job); it is the coarsest unit of
which every published split and every inner fold is made: ``Pppp`` (one performer, every
setup and camera) for ``cross_subject``, ``Ssss`` (one setup) for ``cross_setup`` and
``SsssCccc`` (one setup and camera) for ``cross_view``. So NTU RGB+D 120's mutual actions
are 106 ingest jobs of about 230 files under ``cross_subject``.
The splits (:func:`split_of`): cross-subject trains on the performers of
:data:`CROSS_SUBJECT_TRAIN_60` (NTU RGB+D) or :data:`CROSS_SUBJECT_TRAIN_120`; cross-view
trains on cameras 2 and 3; cross-setup (NTU RGB+D 120) trains on even setup ids. The kind
gives the split as folds (:mod:`srbp.folds`): the test part is the test fold (0), tested once
by models fitted on the training part, whose groups are dealt into five folds by performer
(cross-subject) or setup (cross-view, cross-setup) for the inner cross-validation that
chooses C, the kernel widths and the selection: no statistic sees the test part.

**The two people** (:func:`two_people`). A file holds 0-4 bodies per frame, and a person's
body id may change inside a take. The rule follows the dataset authors' published heuristic
(the main actor is the body whose joints move most: the sum of the variances of x, y and z
of all its joints) and its common preprocessing:

1. bodies are grouped into *tracks* by body id;
2. a track of fewer than ``min_track_frames`` (default 11) frames is noise, and so is one whose
   x spread exceeds 0.8 times its y spread (max - min over the joints, per frame) in more
   than 69.754 % of its frames (a table or a chair seen as a body; the thresholds of the
   common preprocessing);
3. the tracks that are not noise are taken in descending order of motion; the first is the
   first actor; each next track joins the first actor if they share no frame (an id change),
   else the second actor if they share no frame with it, else it is an extra body and
   dropped; when this gives fewer than two actors, the noise tracks of most motion make up
   the missing ones (a real person can be wider than tall in most frames: arms stretched
   towards the camera's x axis), else the take is quarantined;
4. the two actors are ordered by first appearance (frame, then position in the frame): person
   ``A`` is the one the file lists first, as recorded (``people: unordered`` makes the order
   irrelevant to the study).

Then the frames from the first to the last frame either actor has are kept; a frame where an
actor is missing is filled by linear interpolation between its nearest frames (or the
nearest frame, before its first or after its last), when the gap is at most
``max_missing_frames`` frames; a longer gap, or a take with one actor only, quarantines the
sequence: it is left out with one warning line naming the file, and the group's other files
are read. Each sequence's repairs (frames with a missing or an extra body) are recorded.

A sample in ``missing_list`` (the dataset's list of samples with missing skeletons) is left
out; a file with no body in any frame is detected and left out too (one warning line).

Malformed files (truncated, wrong counts, non-numeric or non-finite values, a value too large
for metres) are one :class:`~srbp.errors.CaptureError` line naming the file and the line
(the reader: :mod:`srbp.datasets.ntu_format`); in a group they are quarantined like the
sequences above, and ``srbp query`` reports them.
"""

from __future__ import annotations

import logging
import re
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from functools import cache
from pathlib import Path
from typing import Any, ClassVar

import numpy as np

from srbp.datasets.kind import DatasetEntry, DatasetKind
from srbp.datasets.ntu_format import JOINTS, SkeletonFile, read_skeleton
from srbp.datasets.skeleton import SkeletonSettings
from srbp.errors import CaptureError, ConfigError
from srbp.folds import TEST_FOLD
from srbp.frames import Capture
from srbp.io.source import read_regular
from srbp.topology import Topology

log = logging.getLogger(__name__)

#: frames per second of every NTU skeleton file (Kinect v2)
FPS = 30.0
#: a frame of a body is wide when its x spread exceeds this times its y spread, and a body is
#: noise when more than NOISE_WIDE_SHARE of its frames are wide (the thresholds of the common
#: NTU preprocessing, the dataset authors' "Y spread over X spread" filter)
NOISE_SPREAD_RATIO, NOISE_WIDE_SHARE = 0.8, 0.69754

#: The published action names (the dataset's README), A1 .. A120.
ACTION_NAMES: dict[int, str] = dict(enumerate((
    "drink water", "eat meal/snack", "brushing teeth", "brushing hair", "drop", "pickup",
    "throw", "sitting down", "standing up (from sitting position)", "clapping", "reading",
    "writing", "tear up paper", "wear jacket", "take off jacket", "wear a shoe",
    "take off a shoe", "wear on glasses", "take off glasses", "put on a hat/cap",
    "take off a hat/cap", "cheer up", "hand waving", "kicking something",
    "put something inside pocket / take out something from pocket",
    "hopping (one foot jumping)", "jump up", "make a phone call/answer phone",
    "playing with phone/tablet", "typing on a keyboard", "pointing to something with finger",
    "taking a selfie", "check time (from watch)", "rub two hands together", "nod head/bow",
    "shake head", "wipe face", "salute", "put the palms together",
    "cross hands in front (say stop)", "sneeze/cough", "staggering", "falling",
    "touch head (headache)", "touch chest (stomachache/heart pain)", "touch back (backache)",
    "touch neck (neckache)", "nausea or vomiting condition",
    "use a fan (with hand or paper)/feeling warm", "punching/slapping other person",
    "kicking other person", "pushing other person", "pat on back of other person",
    "point finger at the other person", "hugging other person",
    "giving something to other person", "touch other person's pocket", "handshaking",
    "walking towards each other", "walking apart from each other", "put on headphone",
    "take off headphone", "shoot at the basket", "bounce ball", "tennis bat swing",
    "juggling table tennis balls", "hush (quite)", "flick hair", "thumb up", "thumb down",
    "make ok sign", "make victory sign", "staple book", "counting money", "cutting nails",
    "cutting paper (using scissors)", "snapping fingers", "open bottle", "sniff (smell)",
    "squat down", "toss a coin", "fold paper", "ball up paper", "play magic cube",
    "apply cream on face", "apply cream on hand back", "put on bag", "take off bag",
    "put something into a bag", "take something out of a bag", "open a box",
    "move heavy objects", "shake fist", "throw up cap/hat", "hands up (both hands)",
    "cross arms", "arm circles", "arm swings", "running on the spot",
    "butt kicks (kick backward)", "cross toe touch", "side kick", "yawn", "stretch oneself",
    "blow nose", "hit other person with something", "wield knife towards other person",
    "knock over other person (hit with body)", "grab other person's stuff",
    "shoot at other person with a gun", "step on foot", "high-five", "cheers and drink",
    "carry something with other person", "take a photo of other person",
    "follow other person", "whisper in other person's ear",
    "exchange things with other person",
    "support somebody with one's hand (someone is sick, help him to walk)",
    "finger-guessing game (playing rock-paper-scissors)",
), start=1))


def _identifier(name: str) -> str:
    """``"punching/slapping other person"`` -> ``"punching_slapping_other_person"``."""
    return re.sub(r"[^a-z0-9]+", "_", name.lower().replace("'", "")).strip("_")


#: action number -> label (the published name as an identifier)
ACTIONS: dict[int, str] = {a: _identifier(n) for a, n in ACTION_NAMES.items()}
#: the two-person actions of NTU RGB+D, and those NTU RGB+D 120 adds
MUTUAL_60: tuple[int, ...] = tuple(range(50, 61))
MUTUAL_120: tuple[int, ...] = (*MUTUAL_60, *range(106, 121))
#: the last setup and action of NTU RGB+D (NTU RGB+D 120 goes to 32 and 120)
LAST_SETUP_60, LAST_ACTION_60 = 17, 60

#: cross-subject training performers, NTU RGB+D (Shahroudy et al., CVPR 2016)
CROSS_SUBJECT_TRAIN_60: tuple[int, ...] = (
    1, 2, 4, 5, 8, 9, 13, 14, 15, 16, 17, 18, 19, 25, 27, 28, 31, 34, 35, 38)
#: cross-subject training performers, NTU RGB+D 120 (Liu et al., TPAMI 2019)
CROSS_SUBJECT_TRAIN_120: tuple[int, ...] = (
    *CROSS_SUBJECT_TRAIN_60, 45, 46, 47, 49, 50, 52, 53, 54, 55, 56, 57, 58, 59, 70, 74, 78,
    80, 81, 82, 83, 84, 85, 86, 89, 91, 92, 93, 94, 95, 97, 98, 100, 103)
#: cross-view training cameras, NTU RGB+D
CROSS_VIEW_TRAIN_CAMERAS: tuple[int, ...] = (2, 3)
PROTOCOLS = ("cross_subject", "cross_view", "cross_setup")
#: folds of the training part, for the inner cross-validation (C, kernel widths, selection)
INNER_FOLDS = 5

_NAME = re.compile(r"^S([0-9]{3})C([0-9]{3})P([0-9]{3})R([0-9]{3})A([0-9]{3})$")


# --------------------------------------------------------------------------- file names
@dataclass(frozen=True)
class Sample:
    """What a file name ``SsssCcccPpppRrrrAaaa`` says."""

    name: str
    setup: int
    camera: int
    performer: int
    replication: int
    action: int

    @classmethod
    def parse(cls, path: str | Path) -> Sample | None:
        """The sample of ``path`` (its stem), or ``None`` for a name of another form."""
        stem = Path(path).name.removesuffix(".skeleton")
        m = _NAME.match(stem)
        if m is None:
            return None
        s, c, p, r, a = (int(v) for v in m.groups())
        return cls(stem, s, c, p, r, a)

    def group(self, protocol: str) -> str:
        """The capture group of this sample under ``protocol`` (see the module docstring)."""
        if protocol == "cross_view":
            return f"S{self.setup:03d}C{self.camera:03d}"
        if protocol == "cross_setup":
            return f"S{self.setup:03d}"
        return f"P{self.performer:03d}"


def release_of(samples: Iterable[Sample]) -> int:
    """60 when every sample is of NTU RGB+D (setups <= 17, actions <= 60), else 120."""
    for s in samples:
        if s.setup > LAST_SETUP_60 or s.action > LAST_ACTION_60:
            return 120
    return 60


def split_of(group: str, protocol: str, release: int) -> str:
    """``"train"`` or ``"test"``: the published split of a group of ``protocol`` (``Pppp``,
    ``SsssCccc`` or ``Ssss``: :meth:`Sample.group`)."""
    if protocol == "cross_subject":
        train = CROSS_SUBJECT_TRAIN_60 if release == 60 else CROSS_SUBJECT_TRAIN_120
        return "train" if int(group[1:4]) in train else "test"
    if protocol == "cross_view":
        return "train" if int(group[5:8]) in CROSS_VIEW_TRAIN_CAMERAS else "test"
    if protocol == "cross_setup":
        return "train" if int(group[1:4]) % 2 == 0 else "test"
    raise ConfigError(f"unknown NTU protocol {protocol!r} (one of {', '.join(PROTOCOLS)})")


def fold_map(groups: Sequence[str], protocol: str, release: int,
             inner_folds: int = INNER_FOLDS) -> dict[str, int]:
    """Group -> fold (:mod:`srbp.folds`): the test part's groups get
    :data:`~srbp.folds.TEST_FOLD`; the training part's are dealt into ``inner_folds`` folds
    ``1 .. inner_folds`` for the inner cross-validation, by performer (``cross_subject``) or
    by setup (``cross_view``, ``cross_setup``): the distinct values in ascending order, one
    fold after the other, so that no performer (or setup) is in two inner folds."""
    train = [g for g in groups if split_of(g, protocol, release) == "train"]
    # a group's first three digits: its performer (Pppp) or its setup (Ssss, SsssCccc)
    rank = {k: i for i, k in enumerate(sorted({g[1:4] for g in train}))}
    out = {g: TEST_FOLD for g in groups}
    out.update({g: 1 + rank[g[1:4]] % inner_folds for g in train})
    return out


# --------------------------------------------------------------------------- two people
@dataclass
class _Track:
    body_id: int
    frames: list[int] = field(default_factory=list)
    order: list[tuple[int, int]] = field(default_factory=list)  # (frame, slot) of each
    xyz: list[np.ndarray] = field(default_factory=list)

    def motion(self) -> float:
        """Sum of the variances of x, y and z of every joint over the track's frames."""
        return float(np.stack(self.xyz).var(axis=0).sum())

    def is_noise(self, min_frames: int) -> bool:
        if len(self.frames) < min_frames:
            return True
        pos = np.stack(self.xyz)  # (F, 25, 3)
        spread = pos.max(axis=1) - pos.min(axis=1)
        wide = spread[:, 0] > NOISE_SPREAD_RATIO * spread[:, 1]
        return bool(wide.mean() > NOISE_WIDE_SHARE)


@dataclass
class TwoPeople:
    """The two actors of a take: positions ``(T, 2, 25, 3)`` float64 metres (camera space),
    ``first`` the file frame of row 0, and the repairs made."""

    positions: np.ndarray
    first: int
    repairs: list[str]


def _tracks(sk: SkeletonFile) -> list[_Track]:
    by_id: dict[int, _Track] = {}
    for f, (fids, fpos) in enumerate(zip(sk.ids, sk.xyz, strict=True)):
        for slot, bid in enumerate(fids):
            t = by_id.setdefault(bid, _Track(bid))
            if t.frames and t.frames[-1] == f:
                raise CaptureError(sk.path, f"frame {f + 1} lists body id {bid} twice",
                                   sk.lines[f][slot])
            t.frames.append(f)
            t.order.append((f, slot))
            t.xyz.append(fpos[slot])
    return list(by_id.values())


def _actors(tracks: list[_Track], noise: list[_Track]) -> list[list[_Track]]:
    """Tracks in descending motion, merged into at most two actors (module docstring); the
    noise tracks only when fewer than two actors are found without them, and then each
    starts an actor of its own (it never joins one)."""
    actors: list[list[_Track]] = []
    busy: list[set[int]] = []
    for t in sorted(tracks, key=lambda t: (-t.motion(), t.order[0])):
        for a, frames in enumerate(busy):
            if frames.isdisjoint(t.frames):
                actors[a].append(t)
                frames.update(t.frames)
                break
        else:
            if len(actors) < 2:
                actors.append([t])
                busy.append(set(t.frames))
    for t in sorted(noise, key=lambda t: (-t.motion(), t.order[0])):
        if len(actors) < 2:
            actors.append([t])
    return actors


def _fill(pos: np.ndarray, have: np.ndarray, max_gap: int, where: Path, who: str) -> int:
    """Fill the rows of ``pos`` (T, 25, 3) where ``have`` is False, in place: linear between
    present rows, the nearest one at the ends; a gap longer than ``max_gap`` raises. Returns
    the number of rows filled."""
    t = np.arange(len(have))
    idx = np.flatnonzero(have)
    missing = np.flatnonzero(~have)
    if missing.size == 0:
        return 0
    # runs of missing rows
    breaks = np.flatnonzero(np.diff(missing) > 1)
    starts = np.r_[missing[0], missing[breaks + 1]]
    stops = np.r_[missing[breaks], missing[-1]]
    longest = int((stops - starts + 1).max())
    if longest > max_gap:
        k = int(np.argmax(stops - starts))
        raise CaptureError(where, f"person {who} is missing in {longest} consecutive frames "
                                  f"({starts[k] + 1}..{stops[k] + 1} of the take), more than "
                                  f"max_missing_frames = {max_gap}: quarantined")
    flat = pos.reshape(len(have), -1)
    for c in range(flat.shape[1]):
        flat[~have, c] = np.interp(t[~have], idx, flat[idx, c])
    return int(missing.size)


def two_people(sk: SkeletonFile, max_missing_frames: int = 10,
               min_track_frames: int = 11) -> TwoPeople:
    """The two actors of a parsed file (rule in the module docstring).

    Raises :class:`~srbp.errors.CaptureError` (the sequence is quarantined) when fewer than two
    actors remain or an actor's gap exceeds ``max_missing_frames``.
    """
    tracks = _tracks(sk)
    judged = {id(t): t.is_noise(min_track_frames) for t in tracks}
    actors = _actors([t for t in tracks if not judged[id(t)]],
                     [t for t in tracks if judged[id(t)]])
    if len(actors) < 2:
        raise CaptureError(sk.path, f"{len(tracks)} body id(s) in the file, one person: a "
                                    "two-person take needs two; quarantined")
    kept_noise = sum(judged[id(t)] for a in actors for t in a)
    noise = sum(judged.values()) - kept_noise
    actors.sort(key=lambda a: min(t.order[0] for t in a))
    first = min(t.frames[0] for a in actors for t in a)
    last = max(t.frames[-1] for a in actors for t in a)
    n = last - first + 1
    pos = np.zeros((n, 2, JOINTS, 3))
    repairs = []
    for p, actor in enumerate(actors):
        have = np.zeros(n, dtype=bool)
        for t in actor:
            rows = np.asarray(t.frames) - first
            pos[rows, p] = np.stack(t.xyz)
            have[rows] = True
        filled = _fill(pos[:, p], have, max_missing_frames, sk.path, "AB"[p])
        if filled:
            repairs.append(f"person {'AB'[p]} missing in {filled} of {n} frames: filled "
                           "(linear between its nearest frames, the nearest at the ends)")
        if len(actor) > 1:
            repairs.append(f"person {'AB'[p]}: {len(actor)} body ids joined "
                           f"({', '.join(str(t.body_id) for t in actor)})")
    kept_per_frame = np.zeros(sk.n_frames, dtype=int)
    for a in actors:
        for t in a:
            kept_per_frame[t.frames] += 1
    listed = np.array([len(f) for f in sk.ids])
    extra = int(np.count_nonzero(listed > kept_per_frame))
    if extra:
        repairs.append(f"{extra} frame(s) with an extra body (noise or a third body): dropped")
    if noise:
        repairs.append(f"{noise} body id(s) judged noise (short or wider than tall): dropped")
    if kept_noise:
        repairs.append("a body judged noise (short or wider than tall) kept as a person: "
                       "no other body to take")
    trimmed = sk.n_frames - n
    if trimmed:
        repairs.append(f"{trimmed} frame(s) before or after both people: left out")
    return TwoPeople(pos, first, repairs)


def read_missing_list(path: str | Path) -> frozenset[str]:
    """Sample names of the dataset's list of samples with missing skeletons (one a line;
    blank lines and lines starting with ``#`` ignored)."""
    path = Path(path)
    try:
        text = read_regular(path).decode("utf-8")  # a FIFO or device is refused
    except (OSError, UnicodeDecodeError) as exc:
        raise ConfigError(f"missing_list {str(path)!r}: cannot be read ({exc})") from None
    names = set()
    for k, line in enumerate(text.splitlines(), start=1):
        line = line.strip()
        if not line or line.startswith("#"):
            continue
        if _NAME.match(line.removesuffix(".skeleton")) is None:
            raise ConfigError(f"{path}:{k}: {line[:40]!r} is not a sample name "
                              "(SsssCcccPpppRrrrAaaa)")
        names.add(line.removesuffix(".skeleton"))
    return frozenset(names)


# --------------------------------------------------------------------------- settings
SETTINGS: dict[str, Any] = {
    "root": {"type": ["string", "null"],
             "description": "folder of the .skeleton files (searched recursively)"},
    "missing_list": {"type": ["string", "null"],
                     "description": "the dataset's list of samples with missing skeletons"},
    "protocol": {"type": "string", "enum": list(PROTOCOLS),
                 "description": "the published train/test split the folds give: "
                                "cross_subject (default), cross_view (NTU RGB+D), "
                                "cross_setup (NTU RGB+D 120)"},
    "classes": {"type": "array", "minItems": 1, "uniqueItems": True,
                "items": {"anyOf": [{"type": "integer", "minimum": 1, "maximum": 120},
                                    {"type": "string", "pattern": "^A[0-9]{3}$"}]},
                "description": "actions read (A050 or 50); default the mutual actions of "
                               "the release found"},
    "min_track_frames": {"type": "integer", "minimum": 1,
                         "description": "a body id seen in fewer frames is noise (default 11)"},
    "max_missing_frames": {"type": "integer", "minimum": 0,
                           "description": "longest gap of a person that is filled (frames; "
                                          "default 10); a longer one quarantines the take"},
    "topology": {"type": "string", "description": "the files' skeleton (default kinect25)"},
    "map_to": {"type": ["string", "null"],
               "description": "topology the people are expressed on (default kinect15; "
                              "null keeps kinect25)"},
    "fps_out": {"type": ["number", "null"], "exclusiveMinimum": 0,
                "description": "resample every sequence to this frame rate (files: 30 fps)"},
    "max_gap_s": {"type": ["number", "null"], "minimum": 0,
                  "description": "with fps_out: longest gap interpolated, seconds"},
}


@dataclass(frozen=True)
class NtuSettings:
    """The validated settings of one ``ntu`` dataset."""

    dataset: str
    root: Path | None
    missing: frozenset[str]
    protocol: str
    classes: tuple[int, ...] | None
    max_missing_frames: int
    skeleton: SkeletonSettings
    min_track_frames: int = 11

    @classmethod
    def from_options(cls, dataset: str, options: Mapping[str, Any]) -> NtuSettings:
        key = f"datasets.{dataset}"
        root = options.get("root")
        missing = options.get("missing_list")
        protocol = options.get("protocol", "cross_subject")
        if protocol not in PROTOCOLS:
            raise ConfigError(f"{key}.protocol: one of {', '.join(PROTOCOLS)}, not {protocol!r}")
        classes = options.get("classes")
        if classes is not None:
            classes = tuple(sorted({int(str(c).lstrip("A")) for c in classes}))
            bad = [c for c in classes if c not in ACTIONS]
            if bad:
                raise ConfigError(f"{key}.classes: no action {bad[0]} (A001..A120)")
        gap = options.get("max_missing_frames", 10)
        if isinstance(gap, bool) or not isinstance(gap, int) or gap < 0:
            raise ConfigError(f"{key}.max_missing_frames: a number of frames >= 0, not {gap!r}")
        short = options.get("min_track_frames", 11)
        if isinstance(short, bool) or not isinstance(short, int) or short < 1:
            raise ConfigError(f"{key}.min_track_frames: a number of frames >= 1, not {short!r}")
        skel = SkeletonSettings.from_options(
            dataset, {"map_to": "kinect15", **{k: v for k, v in options.items()
                                               if k in ("topology", "map_to", "fps_out",
                                                        "max_gap_s")}},
            default_topology="kinect25")
        return cls(dataset=dataset,
                   root=Path(str(root)).expanduser() if root else None,
                   missing=read_missing_list(Path(str(missing)).expanduser())
                   if missing else frozenset(),
                   protocol=protocol, classes=classes, max_missing_frames=gap, skeleton=skel,
                   min_track_frames=short)

    def samples(self) -> list[tuple[Sample, Path]]:
        """Every sample of the classes read, sorted by name (missing-list samples left out)."""
        if self.root is None:
            raise ConfigError(f"dataset {self.dataset!r}: 'root' is not set")
        found = _scan(self.root)
        classes = self.classes or (MUTUAL_60 if release_of(s for s, _ in found) == 60
                                   else MUTUAL_120)
        want = set(classes)
        return [(s, p) for s, p in found if s.action in want and s.name not in self.missing]

    def release(self) -> int:
        return release_of(s for s, _ in _scan(self.root)) if self.root else 60


@cache
def _scan_cached(root: str, mtime_ns: int) -> tuple[tuple[Sample, Path], ...]:
    out = []
    for p in sorted(Path(root).rglob("*.skeleton")):
        s = Sample.parse(p)
        if s is not None:
            out.append((s, p))
    return tuple(sorted(out, key=lambda sp: sp[0].name))


def _scan(root: Path) -> tuple[tuple[Sample, Path], ...]:
    """The ``SsssCcccPpppRrrrAaaa.skeleton`` files under ``root`` (cached per folder state)."""
    return _scan_cached(str(root), root.stat().st_mtime_ns if root.is_dir() else 0)


# --------------------------------------------------------------------------- reading
def read_sample(settings: NtuSettings, sample: Sample, path: Path, dataset: str,
                group: str) -> Capture:
    """One take as a :class:`~srbp.frames.Capture` on the dataset's output skeleton."""
    sk = read_skeleton(path)
    if not any(sk.ids):
        raise CaptureError(path, "no body in any frame (a sample with missing skeletons)")
    two = two_people(sk, settings.max_missing_frames, settings.min_track_frames)
    n = two.positions.shape[0]
    cap = Capture(
        sequence_id=f"{dataset}/{group}/{sample.name}", dataset=dataset, group=group,
        label=ACTIONS.get(sample.action, ""), positions=two.positions.astype(np.float32),
        source_frames=np.arange(two.first, two.first + n, dtype=np.int32), fps=FPS,
        source=str(path), persons=("A", "B"), checksum=sk.checksum, repairs=two.repairs)
    return settings.skeleton.apply(cap, where=str(path))


def read_group(settings: NtuSettings, group: str) -> list[Capture]:
    """Every readable take of one group; a file that cannot be read or a take without two
    people is quarantined: left out with one warning line (the file, the line, why)."""
    caps = []
    for sample, path in settings_group(settings, group):
        try:
            cap = read_sample(settings, sample, path, settings.dataset, group)
        except CaptureError as exc:
            log.warning("quarantined: %s", exc)
            continue
        for r in cap.repairs:
            log.warning("%s: repaired: %s", path, r)
        caps.append(cap)
    if not caps:
        raise CaptureError(settings.root or Path("."), f"group {group}: no readable take "
                                                       "(each is named above)")
    return caps


def settings_group(settings: NtuSettings, group: str) -> list[tuple[Sample, Path]]:
    """The samples of one group."""
    return [(s, p) for s, p in settings.samples() if s.group(settings.protocol) == group]


# --------------------------------------------------------------------------- the kind
class NTUKind(DatasetKind):
    """Kind ``ntu``: NTU RGB+D / NTU RGB+D 120 ``.skeleton`` files under ``root``."""

    name = "ntu"
    description = ("NTU RGB+D (60) / NTU RGB+D 120 .skeleton files; groups = performer, "
                   "setup or setup and camera (by protocol); folds = the published "
                   "train/test split")
    settings: ClassVar[dict[str, Any]] = SETTINGS
    layout_settings = ("protocol",)
    sources = ("datasets/ntu.py", "datasets/ntu_format.py", "datasets/skeleton.py",
               "topology_map.py", "resample.py",
               "topologies/maps/*.yaml")
    people = "unordered"
    protocols = ("unordered",)

    @staticmethod
    def _settings(spec: DatasetEntry) -> NtuSettings:
        return NtuSettings.from_options(spec.name, spec.options)

    def unavailable(self, spec: DatasetEntry) -> str | None:
        root = spec.options.get("root")
        if root and Path(str(root)).expanduser().is_dir():
            return None
        why = f"folder {root!r} does not exist" if root else f"datasets.{spec.name}.root is not set"
        return (f"{why}. To add it, download the NTU RGB+D skeleton files and set "
                f"datasets.{spec.name}.root.")

    def groups(self, spec: DatasetEntry) -> list[str]:
        s = self._settings(spec)
        return sorted({sample.group(s.protocol) for sample, _ in s.samples()})

    def group_inputs(self, spec: DatasetEntry, group: str) -> list[Path]:
        return [p for _, p in settings_group(self._settings(spec), group)]

    def read_group(self, spec: DatasetEntry, group: str) -> list[Capture]:
        return read_group(self._settings(spec), group)

    def fold_map(self, spec: DatasetEntry) -> dict[str, int]:
        """Group -> fold of the protocol's train/test split (:func:`fold_map`)."""
        s = self._settings(spec)
        return fold_map(self.groups(spec), s.protocol, s.release())

    def group_labels(self, spec: DatasetEntry) -> dict[str, frozenset[str]]:
        s = self._settings(spec)
        out: dict[str, set[str]] = {}
        for sample, _ in s.samples():
            out.setdefault(sample.group(s.protocol), set()).add(ACTIONS[sample.action])
        return {g: frozenset(v) for g, v in out.items()}

    def frames_topology(self, spec: DatasetEntry) -> Topology:
        return self._settings(spec).skeleton.output_topology

    def read_capture(self, spec: DatasetEntry, files: Sequence[Path], name: str) -> Capture:
        """One ``.skeleton`` file (both people), read as the ingest reads it."""
        if len(files) != 1:
            raise ConfigError(f"an NTU capture is one .skeleton file (both people), not "
                              f"{len(files)} files")
        path = Path(files[0])
        sample = Sample.parse(path) or Sample(path.stem, 0, 0, 0, 0, 0)
        s = NtuSettings.from_options(spec.name, {k: v for k, v in spec.options.items()
                                                 if k != "missing_list"})
        cap = read_sample(s, sample, path, "query", "query")
        cap.sequence_id = f"query/{name}"
        cap.label = ""
        return cap


KIND = NTUKind()
