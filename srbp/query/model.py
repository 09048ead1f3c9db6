"""Persisted classifiers: trained on every labelled sequence, stored as data, checked on load.

A model is one evaluation of a dataset (one or more DTW representations joined in distance
space, as ``srbp evaluate`` joins them) with one fitted classifier per classifier name. It is
trained exactly as one outer fold of the cross-validation trains (:func:`fit`): C and the RBF
width multiplier are chosen by the same leave-one-training-fold-out inner CV
(:func:`srbp.evaluate.classifiers.run_fold`'s steps), and the fitted standardiser, kernel widths and
binary SVMs are the ones the cross-validation's code produces. Deciding a new sequence from its
DTW distances to the training sequences (:meth:`Model.decide`) goes through the same functions
(:class:`~srbp.evaluate.classifiers.OneVsAllSVC`, :func:`~srbp.evaluate.classifiers.rbf_kernel`,
:func:`~srbp.evaluate.classifiers.nn1_decision`), so a model trained on a fold's training
sequences predicts that fold as the cross-validation does (tested).

Layout of a model folder (``results/models/<dataset>/<evaluation>/``)::

    model.json      what the model is (see below) and a digest of itself
    arrays/*.npy    NumPy arrays (read with allow_pickle=False), one file each

``model.json``: ``format``, ``dataset``, ``evaluation``, ``classes`` (the decision columns'
order), ``primary`` (the classifier whose prediction ``srbp query`` reports first),
``people`` (the person-order protocol: ``ordered``, or ``unordered`` = distances minimised over
person orderings), ``training_ids`` / ``training_labels`` (sorted by id: the order of every
array's training axis), ``representations`` (per DTW matrix: its feature sets with their
specs and parameter digests, transforms, scales, window, the matrix's digest and the DTW code
version), ``code`` (digest of the classifier code, scikit-learn's version), ``classifiers``
(per name: C, width multiplier s, widths, inner-CV scores, ``calibration``: Platt's ``A`` /
``B`` per class fitted by inner CV, and its arrays), ``unknown`` (the thresholds
``max_nn_percentile`` and ``min_probability`` of an ``unknown`` answer, and ``nn_distance``:
``leave_out`` (``fold`` or ``group``) and the file names of the library's nearest-neighbour
distances, one per representation; :mod:`srbp.query.unknown`), ``arrays`` (file name ->
SHA-256, shape, dtype) and ``model_digest`` (SHA-256 of the canonical JSON of every
other key). Non-finite values are written as ``null``
(:func:`srbp.io.jsonfile.json_safe`) and read back as ``None``.

Arrays: ``svm_linear``: per matrix ``mean_m`` / ``std_m`` (n_train,) standardisation
statistics (distance units), ``xtr`` (n_train, M n_train) the standardised training rows (the
linear kernel's other side); per class ``support_k`` (n_sv,) int64 training indices,
``dual_k`` (n_sv,) float64 dual coefficients ``y_i alpha_i``; ``intercepts`` (K,) float64
(``+inf`` / ``-inf`` for a class that holds all / none of the training sequences).
``svm_rbf_dtw``: the same per-class arrays and intercepts (the kernel widths are in the JSON).
``nn1``: ``codes`` (n_train,) int64 class codes of the training sequences.
``library.nn_distance_m`` (n_train,) float64: the training sequences' leave-one-fold-out
nearest-neighbour distances in matrix m, sorted ascending.

Loading (:func:`load`) refuses, with one line naming the file: a ``model.json`` whose digest
does not match its content (edited by hand), an array whose SHA-256, shape or dtype differs
(edited or truncated), classifier code other than the installed code, a DTW code version other
than the installed one, a feature set whose digest the installed feature code would compute
differently, or a model of an earlier format (``srbp-model/1``, without the ``unknown``
statistics). :func:`check_library` refuses library feature files whose digests differ.
"""

from __future__ import annotations

import hashlib
import json
import os
import time
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from srbp.dtw.people import PeopleSpec
from srbp.errors import DTWInputError, SrbpError
from srbp.evaluate.binary_svm import BinarySVM
from srbp.evaluate.classifiers import (
    OneVsAllSVC,
    choose_params,
    fit_fold,
    nn1_decision,
    rbf_kernel,
)
from srbp.evaluate.protocol import NO_FOLD, Split
from srbp.features.featuresets import FeatureSpec, params_digest
from srbp.io.atomic import atomic_dir, being_replaced
from srbp.io.digest import file_sha256, stream_sha256
from srbp.io.jsonfile import json_safe
from srbp.memory import release_free_memory
from srbp.query import unknown

FORMAT = "srbp-model/2"
#: earlier formats, refused with a hint
OLD_FORMATS = ("srbp-model/1",)
MODEL_FILE = "model.json"
ARRAYS = "arrays"
#: person-order protocols a dataset can declare
PEOPLE = ("ordered", "unordered")
#: source files (relative to the package) whose content defines the classifiers
CLASSIFIER_SOURCES = ("evaluate/protocol.py", "evaluate/classifiers.py",
                      "evaluate/binary_svm.py", "query/model.py", "query/unknown.py")


class ModelError(SrbpError):
    """A model folder that cannot be used (missing, edited, or trained on other code/features)."""


def classifier_code_digest() -> str:
    """SHA-256 (16 hex digits) of the classifier sources :data:`CLASSIFIER_SOURCES`."""
    root = Path(__file__).resolve().parent.parent
    h = hashlib.sha256()
    for rel in CLASSIFIER_SOURCES:
        h.update(rel.encode())
        h.update((root / rel).read_bytes())
    return h.hexdigest()[:16]


# --------------------------------------------------------------------------- representation
@dataclass(frozen=True)
class FeatureRef:
    """One feature set of a representation: its config name and normalised spec."""

    name: str
    spec: dict[str, Any]

    @property
    def params_digest(self) -> str:
        """The digest the installed feature code gives this spec."""
        return params_digest(self.spec)


@dataclass(frozen=True)
class Representation:
    """What one DTW matrix compares: feature sets joined frame by frame (see ``srbp dtw``).

    ``transforms`` and ``scales`` one per feature set; ``window`` the Sakoe-Chiba window in
    frames (None: no band).
    """

    name: str
    features: tuple[FeatureRef, ...]
    transforms: tuple[str, ...]
    scales: tuple[float, ...]
    window: int | None = None

    @classmethod
    def from_dict(cls, d: Mapping[str, Any]) -> Representation:
        """From the ``representations`` entry of a model spec or ``model.json``."""
        if d.get("weights") not in (None, "none"):
            raise ModelError(f"representation {d.get('name')!r}: weights {d['weights']!r} "
                             "(fitted per fold) cannot be persisted yet")
        feats = tuple(FeatureRef(str(f["name"]), FeatureSpec.from_dict(f["spec"]).to_dict())
                      for f in d["features"])
        n = len(feats)
        transforms = tuple(d.get("transforms") or ["none"] * n)
        scales = tuple(float(s) for s in (d.get("scales") or [1.0] * n))
        if len(transforms) != n or len(scales) != n:
            raise ModelError(f"representation {d.get('name')!r}: {len(transforms)} transforms "
                             f"and {len(scales)} scales for {n} feature sets")
        w = d.get("window")
        return cls(str(d["name"]), feats, transforms, scales, None if w is None else int(w))

    def digest(self) -> str:
        """The matrix digest ``srbp dtw`` gives this representation
        (:func:`srbp.dtw.blocks.join_digest` of the feature digests, scales and transforms)."""
        from srbp.dtw.blocks import join_digest

        metas = [{"params_digest": f.params_digest} for f in self.features]
        return join_digest(metas, list(self.scales), list(self.transforms))

    def to_dict(self) -> dict[str, Any]:
        from srbp.dtw.kernel import DTW_CODE_VERSION

        return {
            "name": self.name,
            "features": [{"name": f.name, "spec": f.spec, "params_digest": f.params_digest}
                         for f in self.features],
            "transforms": list(self.transforms),
            "scales": list(self.scales),
            "window": self.window,
            "matrix_digest": self.digest(),
            "dtw_code_version": DTW_CODE_VERSION,
        }


# --------------------------------------------------------------------------- fitted classifiers
@dataclass
class Fitted:
    """One persisted classifier: its parameters (JSON) and arrays (name -> ndarray)."""

    name: str
    params: dict[str, Any]
    arrays: dict[str, np.ndarray] = field(default_factory=dict)


def _fitted_from_fold(name: str, fr: Any, n_classes: int, codes_train: np.ndarray) -> Fitted:
    """A :class:`Fitted` from a :class:`~srbp.evaluate.classifiers.FoldResult`."""
    prep = fr.fitted
    params: dict[str, Any] = {"C": fr.C}
    inner = fr.record.get("inner_cv")
    if inner is not None:
        params["inner_cv_mean_accuracy"] = {str(c): v for c, v in inner["scores"].items()}
    arrays: dict[str, np.ndarray] = {}
    if name == "nn1":
        params["widths"] = list(prep.widths)
        arrays["codes"] = np.asarray(codes_train, dtype=np.int64)
        return Fitted(name, params, arrays)
    if name == "svm_linear":
        for m, (mu, sd) in enumerate(zip(prep.scaler.means, prep.scaler.stds, strict=True)):
            arrays[f"mean_{m}"] = np.asarray(mu, dtype=np.float64)
            arrays[f"std_{m}"] = np.asarray(sd, dtype=np.float64)
        arrays["xtr"] = np.ascontiguousarray(prep.Xtr, dtype=np.float64)
    else:
        params["widths"] = list(prep.widths)
        params["sigma_scale"] = fr.record["sigma_scale"]
    intercepts = np.empty(n_classes)
    for k, m in enumerate(prep.last_model.models):
        if isinstance(m, BinarySVM):
            arrays[f"support_{k}"] = np.asarray(m.support, dtype=np.int64)
            arrays[f"dual_{k}"] = np.asarray(m.dual_coef, dtype=np.float64)
            intercepts[k] = m.intercept
        else:
            intercepts[k] = float(m)
    arrays["intercepts"] = intercepts
    return Fitted(name, params, arrays)


def fit(problem: Any, classifiers: Sequence[str], train: np.ndarray | None = None,
        C_grid: Sequence[float] | None = None, sigma_grid: Sequence[float] | None = None,
        C: float = 1.0) -> dict[str, Fitted]:
    """Fit every classifier on ``problem``'s sequences ``train`` (default: all with a fold).

    As one outer fold of :func:`srbp.evaluate.classifiers.cross_validate` does: C (from
    ``C_grid``, else the fixed ``C``) and the RBF width multiplier (from ``sigma_grid``) by
    leave-one-training-fold-out inner CV over the folds of ``train``.

    Memory (issue 22): each classifier's choice of C and s and its calibration (inner CV,
    (n_inner_train, n_inner_train) blocks) come before its final fit, and ``svm_linear``'s
    final fit comes after every other classifier's: its standardised training rows
    ``xtr`` (n_train, M n_train), an array of the model, are held from then on, together
    with their (n_train, n_train) Gram matrix only during that fit. Every other final fit
    holds one (n_train, n_train) kernel or distance block, released once its binary SVMs
    are extracted. The order changes no number; the result keeps ``classifiers``' order.
    """
    train = (np.flatnonzero(problem.folds != NO_FOLD) if train is None
             else np.sort(np.asarray(train, dtype=np.int64)))
    split = Split(fold=0, train=train, test=np.empty(0, dtype=np.int64))
    codes = problem.label_codes()
    done: dict[str, Fitted] = {}
    for name in sorted(classifiers, key=lambda n: n == "svm_linear"):  # stable: linear last
        C_n, s, record = choose_params(name, problem, split, C=C, C_grid=C_grid,
                                       C_select="inner_cv" if C_grid else "fixed",
                                       sigma_grid=sigma_grid)
        sigma_scale = 1.0 if s is None else float(s)
        calibration = unknown.calibrate(name, problem, train, C_n, sigma_scale)
        fr = fit_fold(name, problem, split, C_n, s, record)
        done[name] = _fitted_from_fold(name, fr, len(problem.classes), codes[train])
        del fr  # the final kernel / distances: only the extracted arrays are kept
        release_free_memory()
        done[name].params["calibration"] = calibration
    return {name: done[name] for name in classifiers}


# --------------------------------------------------------------------------- the model
@dataclass
class Model:
    """A loaded (or freshly trained) model: ``meta`` is ``model.json``'s content."""

    meta: dict[str, Any]
    fitted: dict[str, Fitted]
    #: per representation (in order), the library's sorted nearest-neighbour distances
    #: (n_train,) float64 (:func:`srbp.query.unknown.nn_reference`)
    nn_reference: list[np.ndarray] = field(default_factory=list)

    @property
    def classes(self) -> list[str]:
        return list(self.meta["classes"])

    @property
    def training_ids(self) -> list[str]:
        return list(self.meta["training_ids"])

    @property
    def representations(self) -> list[Representation]:
        return [Representation.from_dict(r) for r in self.meta["representations"]]

    def decide(self, blocks: Sequence[np.ndarray], classifier: str | None = None
               ) -> tuple[np.ndarray, np.ndarray]:
        """Decision values (n, K) and predicted class codes (n,) of new sequences.

        ``blocks``: one (n, n_train) float64 array per representation (in the order of
        :attr:`representations`): DTW distances of the new sequences to the training
        sequences (in :attr:`training_ids` order). ``classifier`` defaults to ``primary``.
        """
        name = classifier or self.meta["primary"]
        if name not in self.fitted:
            raise ModelError(f"the model has no classifier {name!r} "
                             f"(has {', '.join(self.fitted)})")
        f = self.fitted[name]
        n_train = len(self.training_ids)
        blocks = [np.asarray(b, dtype=np.float64) for b in blocks]
        if len(blocks) != len(self.meta["representations"]) or any(
                b.ndim != 2 or b.shape[1] != n_train for b in blocks):
            raise ModelError(f"expected {len(self.meta['representations'])} distance blocks "
                             f"of (n, {n_train}), got {[b.shape for b in blocks]}")
        K = len(self.classes)
        if name == "nn1":
            dist = np.zeros(blocks[0].shape)
            for b, w in zip(blocks, f.params["widths"], strict=True):
                dist += b / w
            return nn1_decision(dist, f.arrays["codes"], K)
        kernel = "linear" if name == "svm_linear" else "precomputed"
        svm = OneVsAllSVC(K, kernel=kernel, C=f.params["C"])
        svm.models = [BinarySVM(f.arrays[f"support_{k}"], f.arrays[f"dual_{k}"], float(b))
                      if f"support_{k}" in f.arrays else float(b)
                      for k, b in enumerate(f.arrays["intercepts"])]
        if name == "svm_linear":
            svm._Xtr = f.arrays["xtr"]
            X = np.hstack([(b - f.arrays[f"mean_{m}"]) / f.arrays[f"std_{m}"]
                           for m, b in enumerate(blocks)])
        else:
            X = rbf_kernel(blocks, f.params["widths"])
        dec = svm.decision_function(X)
        return dec, np.argmax(dec, axis=1)

    def probabilities(self, dec: np.ndarray, classifier: str | None = None
                      ) -> np.ndarray | None:
        """Calibrated class probabilities (n, K) of decision values ``dec`` (n, K) of
        ``classifier`` (default ``primary``); ``None`` when it has no calibration."""
        f = self.fitted[classifier or self.meta["primary"]]
        return unknown.probabilities(dec, f.params.get("calibration") or {})

    def nn_percentiles(self, blocks: Sequence[np.ndarray]) -> tuple[list[float], list[float]]:
        """``(nearest-neighbour distance, its percentile in the library's)`` per
        representation, of one capture's distance rows ``blocks`` ((n_train,) or
        (1, n_train) each, :meth:`decide`'s order)."""
        d = [float(np.min(np.asarray(b, dtype=np.float64))) for b in blocks]
        return d, [unknown.percentile(ref, x) for ref, x in zip(self.nn_reference, d,
                                                               strict=True)]


def build(problem: Any, fitted: Mapping[str, Fitted], representations: Sequence[Representation],
          dataset: str, evaluation: str, people: str = "ordered", primary: str | None = None,
          train: np.ndarray | None = None, extra: Mapping[str, Any] | None = None,
          max_nn_percentile: float = unknown.MAX_NN_PERCENTILE,
          min_probability: float = unknown.MIN_PROBABILITY) -> Model:
    """A :class:`Model` from :func:`fit`'s output and what it was trained on; the library's
    nearest-neighbour distances from the ``train`` rows of ``problem``'s matrices and the
    thresholds of an ``unknown`` answer (:mod:`srbp.query.unknown`)."""
    unknown.check_thresholds(max_nn_percentile, min_probability)
    if people not in PEOPLE:  # or groups of interchangeable person labels
        try:
            PeopleSpec.parse(people)
        except DTWInputError:
            raise ModelError(f"people must be one of {PEOPLE} or groups of person labels, "
                             f"not {people!r}") from None
    train = (np.flatnonzero(problem.folds != NO_FOLD) if train is None
             else np.sort(np.asarray(train, dtype=np.int64)))
    try:
        import sklearn

        sk = sklearn.__version__
    except ImportError:  # pragma: no cover - a dependency
        sk = None
    meta = {
        "format": FORMAT,
        "dataset": dataset,
        "evaluation": evaluation,
        "classes": list(problem.classes),
        "primary": primary or next(iter(fitted)),
        "people": people,
        "training_ids": [problem.ids[i] for i in train],
        "training_labels": [str(problem.labels[i]) for i in train],
        "training_groups": [str(problem.groups[i]) for i in train],
        "representations": [r.to_dict() for r in representations],
        "code": {"classifiers": classifier_code_digest(), "scikit_learn": sk},
        "classifiers": {n: f.params for n, f in fitted.items()},
        **dict(extra or {}),
        "unknown": {"max_nn_percentile": float(max_nn_percentile),
                    "min_probability": float(min_probability),
                    "nn_distance": {"leave_out": unknown.leave_out(problem, train)[0]}},
    }
    if meta["primary"] not in fitted:
        raise ModelError(f"primary classifier {meta['primary']!r} was not fitted")
    units = unknown.leave_out(problem, train)[1]
    refs = [unknown.nn_reference(D, train, units) for D in problem.matrices]
    return Model(meta, dict(fitted), refs)


# --------------------------------------------------------------------------- files
def _canonical(obj: Any) -> bytes:
    return json.dumps(obj, sort_keys=True, separators=(",", ":"), allow_nan=True).encode()


def _write_array(folder: Path, fname: str, a: np.ndarray, listing: dict[str, Any]) -> str:
    """Write ``a`` to ``folder/arrays/fname`` (``np.save``'s bytes, written straight to the
    file: no copy of ``a`` in memory) and list it with the file's SHA-256; returns
    ``fname``."""
    path = folder / ARRAYS / fname
    with open(path, "wb") as fh:
        np.save(fh, np.ascontiguousarray(a), allow_pickle=False)
    listing[fname] = {"sha256": file_sha256(path), "shape": list(a.shape),
                      "dtype": str(a.dtype)}
    return fname


def save(model: Model, out: str | Path) -> Path:
    """Write ``model`` to folder ``out`` (replaced as a whole: readers never see a mixture)."""
    out = Path(out)
    with atomic_dir(out) as tmp:
        (tmp / ARRAYS).mkdir()
        listing: dict[str, Any] = {}
        meta = json_safe(dict(model.meta))
        meta.pop("model_digest", None)  # a loaded model's: the digest is of the rest
        for name, f in model.fitted.items():
            files = {key: _write_array(tmp, f"{name}.{key}.npy", a, listing)
                     for key, a in f.arrays.items()}
            meta["classifiers"][name] = {**json_safe(f.params), "arrays": files}
        meta["unknown"]["nn_distance"]["arrays"] = [
            _write_array(tmp, f"library.nn_distance_{m}.npy", a, listing)
            for m, a in enumerate(model.nn_reference)]
        meta["arrays"] = listing
        meta["model_digest"] = hashlib.sha256(_canonical(meta)).hexdigest()
        (tmp / MODEL_FILE).write_text(json.dumps(meta, indent=1) + "\n")
    return out


def _identity(path: Path) -> tuple[Any, ...] | None:
    """Which folder ``path`` is (inode and change times: a freed inode can be reused by the
    next copy; and its model file's digest), or ``None`` when there is none."""
    try:
        st = os.stat(path)
        text = hashlib.sha256((path / MODEL_FILE).read_bytes()).digest()
    except OSError:
        return None
    return st.st_dev, st.st_ino, st.st_mtime_ns, st.st_ctime_ns, text


def load(path: str | Path, attempts: int = 50) -> Model:
    """Read and check a model folder (see the module docstring for what is refused).

    A model folder replaced while it is read (the models retrained: :func:`save` swaps the
    whole folder) is read again, up to ``attempts`` times, so that a reader gets the old
    model or the new one, never "no such model" nor a mixture of the two.
    """
    path = Path(path)
    for attempt in range(attempts):
        before = _identity(path)
        try:
            return _load_once(path)
        except ModelError:
            swapped = _identity(path) != before or (before is None and being_replaced(path))
            if not swapped or attempt + 1 == attempts:
                raise
        time.sleep(0.01)
    raise AssertionError("unreachable")  # pragma: no cover


def _load_once(path: Path) -> Model:
    """:func:`load` of one reading."""
    mfile = path / MODEL_FILE
    try:
        meta = json.loads(mfile.read_text())
    except FileNotFoundError:
        raise ModelError(f"{mfile}: no such model (train it with srbp model, or the "
                         "workflow's models rule)") from None
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as exc:
        raise ModelError(f"{mfile}: not a readable model file ({exc})") from None
    if isinstance(meta, dict) and meta.get("format") in OLD_FORMATS:
        raise ModelError(f"{mfile}: model format {meta['format']} (without the library's "
                         f"distances and calibration of {FORMAT}); retrain the model")
    if not isinstance(meta, dict) or meta.get("format") != FORMAT:
        raise ModelError(f"{mfile}: not a {FORMAT} model file")
    stored = meta.pop("model_digest", None)
    if stored != hashlib.sha256(_canonical(meta)).hexdigest():
        raise ModelError(f"{mfile}: content does not match its model_digest (edited by hand?); "
                         "retrain the model")
    try:
        _check_code(meta, mfile)
        fitted = _load_fitted(meta, path, mfile)
        _check_fitted(meta, fitted, mfile)
        refs = _load_reference(meta, path, mfile)
    except ModelError:
        raise
    except (KeyError, TypeError, ValueError, AttributeError, IndexError) as exc:
        what = f"missing key {exc}" if isinstance(exc, KeyError) else str(exc)
        raise ModelError(f"{mfile}: malformed model ({type(exc).__name__}: {what}); "
                         "retrain the model") from None
    meta["model_digest"] = stored
    return Model(meta, fitted, refs)


def _check_code(meta: Mapping[str, Any], mfile: Path) -> None:
    """Refuse a model of other classifier code, DTW code or feature code."""
    from srbp.dtw.kernel import DTW_CODE_VERSION

    code = classifier_code_digest()
    if meta["code"]["classifiers"] != code:
        raise ModelError(f"{mfile}: trained by other classifier code (digest "
                         f"{meta['code']['classifiers']}, installed {code}); retrain the model")
    for rep in meta["representations"]:
        if rep["dtw_code_version"] != DTW_CODE_VERSION:
            raise ModelError(f"{mfile}: representation {rep['name']}: DTW code version "
                             f"{rep['dtw_code_version']}, installed {DTW_CODE_VERSION}")
        for f in rep["features"]:
            now = FeatureRef(f["name"], f["spec"]).params_digest
            if now != f["params_digest"]:
                raise ModelError(f"{mfile}: feature set {f['name']}: trained on digest "
                                 f"{f['params_digest']}, the installed feature code gives "
                                 f"{now}; retrain the model")


def _plain_name(fname: Any, mfile: Path) -> str:
    """``fname`` when it is a plain file name inside the arrays folder (no folder part, not
    ``.`` / ``..``, not absolute), else a :class:`ModelError`."""
    if (not isinstance(fname, str) or not fname or fname in (".", "..") or "/" in fname
            or "\\" in fname or "\0" in fname or Path(fname).name != fname):
        raise ModelError(f"{mfile}: array name {fname!r} is not a plain file name in "
                         f"{ARRAYS}/")
    return fname


def _load_fitted(meta: Mapping[str, Any], path: Path, mfile: Path) -> dict[str, Fitted]:
    """Every classifier's parameters and checked arrays."""
    listing = meta["arrays"]
    fitted = {}
    for name, params in meta["classifiers"].items():
        params = dict(params)
        files = params.pop("arrays")
        arrays = {}
        for key, fname in files.items():
            fname = _plain_name(fname, mfile)
            arrays[key] = _load_array(path / ARRAYS / fname, listing.get(fname), mfile)
        fitted[name] = Fitted(name, params, arrays)
    return fitted


def _load_reference(meta: Mapping[str, Any], path: Path, mfile: Path) -> list[np.ndarray]:
    """The library's nearest-neighbour distances, one sorted (n_train,) array per
    representation, and the thresholds, checked."""
    rule = meta["unknown"]
    try:
        unknown.check_thresholds(float(rule["max_nn_percentile"]),
                                 float(rule["min_probability"]))
    except SrbpError as exc:
        raise ModelError(f"{mfile}: {exc}") from None
    names = rule["nn_distance"]["arrays"]
    n, M = len(meta["training_ids"]), len(meta["representations"])
    if len(names) != M:
        raise ModelError(f"{mfile}: {len(names)} nearest-neighbour distance arrays for {M} "
                         "representations")
    refs = []
    for fname in names:
        a = _load_array(path / ARRAYS / _plain_name(fname, mfile), meta["arrays"].get(fname),
                        mfile)
        _check_array(f"{mfile}: {fname}", a, (n,), "f")
        if (np.diff(a) < 0).any():
            raise ModelError(f"{mfile}: {fname}: not sorted ascending")
        refs.append(a)
    return refs


def _check_array(where: str, a: np.ndarray | None, shape: tuple[int, ...], kind: str,
                 finite: bool = True) -> None:
    """Refuse a missing array, or one of another shape or kind (``i`` integer, ``f`` float),
    or (``finite``) one holding NaN or inf."""
    if a is None:
        raise ModelError(f"{where}: missing")
    if a.shape != shape or a.dtype.kind != kind:
        raise ModelError(f"{where}: shape {a.shape} dtype {a.dtype}, expected {shape} "
                         f"({'integer' if kind == 'i' else 'float'})")
    if kind == "f" and (not np.isfinite(a).all() if finite else np.isnan(a).any()):
        raise ModelError(f"{where}: holds {'non-finite' if finite else 'NaN'} values")


def _check_widths(where: str, widths: Any, m: int) -> None:
    w = np.asarray(widths, dtype=np.float64)
    if w.shape != (m,) or not (np.isfinite(w).all() and (w > 0).all()):
        raise ModelError(f"{where}: widths {widths!r}, expected {m} finite values > 0")


def _check_fitted(meta: Mapping[str, Any], fitted: Mapping[str, Fitted], mfile: Path) -> None:
    """Refuse parameters and arrays that :meth:`Model.decide` cannot use: shapes against the
    classes (K), training sequences (n) and representations (M), finiteness, index ranges."""
    classes, ids = list(meta["classes"]), list(meta["training_ids"])
    K, n, M = len(classes), len(ids), len(meta["representations"])
    if K < 1 or n < 1 or M < 1 or len(meta["training_labels"]) != n:
        raise ValueError(f"{K} classes, {n} training ids, {len(meta['training_labels'])} "
                         f"training labels, {M} representations")
    if meta["primary"] not in fitted:
        raise ModelError(f"{mfile}: primary classifier {meta['primary']!r} not stored")
    for name, f in fitted.items():
        where = f"{mfile}: classifier {name}"
        a = f.arrays
        if name == "nn1":
            _check_widths(where, f.params["widths"], M)
            _check_array(f"{where}: codes", a.get("codes"), (n,), "i")
            if ((a["codes"] < 0) | (a["codes"] >= K)).any():
                raise ModelError(f"{where}: codes outside 0..{K - 1}")
            continue
        if name not in ("svm_linear", "svm_rbf_dtw"):
            raise ModelError(f"{where}: unknown classifier")
        if not (isinstance(f.params["C"], int | float) and np.isfinite(f.params["C"])):
            raise ModelError(f"{where}: C {f.params['C']!r} is not a finite number")
        if name == "svm_linear":
            for m in range(M):
                _check_array(f"{where}: mean_{m}", a.get(f"mean_{m}"), (n,), "f")
                _check_array(f"{where}: std_{m}", a.get(f"std_{m}"), (n,), "f")
            _check_array(f"{where}: xtr", a.get("xtr"), (n, M * n), "f")
        else:
            _check_widths(where, f.params["widths"], M)
        _check_array(f"{where}: intercepts", a.get("intercepts"), (K,), "f", finite=False)
        for k in range(K):
            if f"support_{k}" not in a:
                continue
            sup = a[f"support_{k}"]
            _check_array(f"{where}: support_{k}", sup, sup.shape[:1], "i")
            _check_array(f"{where}: dual_{k}", a.get(f"dual_{k}"), sup.shape, "f")
            if ((sup < 0) | (sup >= n)).any():
                raise ModelError(f"{where}: support_{k} outside 0..{n - 1}")


def _read_checked(p: Path, sha256: str, mfile: Path) -> np.ndarray:
    """The array of file ``p`` if its SHA-256 is ``sha256``: one handle (the bytes hashed are
    the bytes loaded), hashed in 1 MiB pieces, so the file is never held twice in memory."""
    with open(p, "rb") as fh:
        if stream_sha256(fh) != sha256:
            raise ModelError(f"{p}: SHA-256 differs from {mfile.name} (edited or truncated)")
        fh.seek(0)
        try:
            return np.load(fh, allow_pickle=False)
        except (ValueError, EOFError) as exc:
            raise ModelError(f"{p}: not a NumPy array file ({exc})") from None


def _load_array(p: Path, entry: Mapping[str, Any] | None, mfile: Path) -> np.ndarray:
    if entry is None:
        raise ModelError(f"{mfile}: array {p.name} is not listed")
    if not p.is_file():  # a FIFO or device is not read
        raise ModelError(f"{p}: array file missing or not a regular file")
    try:
        a = _read_checked(p, entry["sha256"], mfile)
    except OSError:
        raise ModelError(f"{p}: array file missing or unreadable") from None
    if list(a.shape) != entry["shape"] or str(a.dtype) != entry["dtype"]:
        raise ModelError(f"{p}: shape {a.shape} / dtype {a.dtype} differ from {mfile.name}")
    return a


def check_library(model: Model, feature_metas: Mapping[str, Mapping[str, Any]],
                  where: str = "library", only: Sequence[str] | None = None) -> None:
    """Refuse library feature files whose digest differs from the model's.

    ``feature_metas``: feature-set name -> its files' metadata (``params_digest``);
    ``only``: check these feature sets only (default: every one of the model).
    """
    for rep in model.meta["representations"]:
        for f in rep["features"]:
            if only is not None and f["name"] not in only:
                continue
            meta = feature_metas.get(f["name"])
            if meta is None:
                raise ModelError(f"{where}: no features {f['name']!r} for model "
                                 f"{model.meta['evaluation']}")
            if meta["params_digest"] != f["params_digest"]:
                raise ModelError(f"{where}: features {f['name']} have digest "
                                 f"{meta['params_digest']}, the model was trained on "
                                 f"{f['params_digest']}; retrain the model")
