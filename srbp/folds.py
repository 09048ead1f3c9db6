"""Fold codes of a dataset index (its ``fold`` column) and the outer splits they define.

Two kinds of protocol share the column:

* **k-fold cross-validation** (SBU's five official folds, leave-one-group-out, ...): folds
  ``1 .. k``; each fold is tested once, by models fitted on the other folds, whose folds are
  also the inner cross-validation's;
* **train/test** (NTU RGB+D's cross-subject, cross-view and cross-setup splits): the test part
  has fold :data:`TEST_FOLD` (0) and is tested once, by models fitted on the training part,
  whose sequences carry folds ``1 .. k`` for the inner cross-validation only. There is one
  outer split, and no statistic sees the test part.

A sequence without a fold (null; :data:`NO_FOLD` in arrays) is never tested and never used for
training.
"""

from __future__ import annotations

from collections.abc import Iterable

#: Fold code of a sequence without a fold (never tested, never used for training).
NO_FOLD = -1
#: Fold code of the test part of a train/test protocol.
TEST_FOLD = 0


def outer_folds(folds: Iterable[int | None]) -> list[int]:
    """The test fold of each outer split, ascending: ``[TEST_FOLD]`` when the index has a test
    part, else every fold (``None`` and :data:`NO_FOLD` left out)."""
    values = sorted({int(f) for f in folds if f is not None and int(f) != NO_FOLD})
    return [TEST_FOLD] if TEST_FOLD in values else values


def is_train_test(folds: Iterable[int | None]) -> bool:
    """Whether the folds describe a train/test protocol (some sequence has :data:`TEST_FOLD`)."""
    return outer_folds(folds) == [TEST_FOLD]
