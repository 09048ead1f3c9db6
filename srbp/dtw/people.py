"""Person permutations of feature columns: comparing sequences with people unordered.

In a two-person capture the file's person order (A, B) often says nothing about who does what
(in SBU the actor is A in about half of the sequences of every class). Comparing a query with a
reference under every permutation of the reference's people, and keeping the smallest DTW
distance, removes that arbitrary difference. The permuted reference is never recomputed from
positions: it is a **column permutation** of its feature matrix, derived here from the feature
set's column names.

Column names (see :mod:`srbp.features`) carry the people they involve:

* per person (RP): ``A.neck-head.x`` -> ``<person>.<rest>``;
* pairs (JD, SRBP at limb or body level, inter or intra): ``A.head~B.neck``,
  ``A.r_arm~B.head``, ``A.l_elbow-l_hand~B.neck-head``, ``A.head~A.torso``;
* velocity sets wrap any of these: ``d(A.head~B.neck)``.

A permutation is written as ``roles``: a tuple over the people in label order, ``roles[k]``
being the reference's person compared with the query's person ``persons[k]`` (``("B", "A")``:
the query's A is matched with the reference's B and the query's B with the reference's A). The
permuted reference has, under the name ``n``, the reference's values of ``rename(n)``, where
``rename`` relabels ``persons[k]`` as ``roles[k]``. A pair's values are symmetric in its two
ends (a distance, a relation between two parts), and each unordered pair is stored once in a
canonical order (persons in label order, then parts in topology order): the renamed pair
``B.x~A.y`` of ``A.x~B.y`` is stored as ``A.y~B.x``, so a renamed pair is looked up in both
orders. A name whose renamed form is missing raises :class:`~srbp.errors.DTWInputError`.

Public API (also used by library-scale search):

* :func:`person_permutations` -- every permutation of the people (optionally within groups of
  interchangeable roles), identity first;
* :func:`column_permutation` -- the column index array of one permutation for one feature
  set's columns, ``permuted = values[:, perm]``;
* :func:`representation_permutations` -- the ``(P, d)`` index arrays of a joined
  representation (blocks of columns side by side), for :func:`srbp.dtw.matrix.distance_matrix`
  and :func:`srbp.dtw.matrix.cross_distances` (argument ``perms``);
* :func:`inverse_indices` -- for each permutation, the index of its inverse (the mirrored entry
  of a symmetric matrix).
"""

from __future__ import annotations

import itertools
import re
from collections.abc import Iterable, Sequence
from dataclasses import dataclass

import numpy as np

from srbp.errors import DTWInputError

#: The two values of the ``people`` dataset property.
PEOPLE_PROTOCOLS = ("ordered", "unordered")

_VELOCITY = re.compile(r"^d\((.*)\)$")


@dataclass(frozen=True)
class PeopleSpec:
    """Which people are interchangeable: ``groups`` of labels (each group's members may be
    permuted among themselves; a label in no group keeps its role). ``None`` = all people of
    the feature set are interchangeable."""

    groups: tuple[tuple[str, ...], ...] | None = None

    @classmethod
    def parse(cls, value: str | Sequence[Sequence[str]]) -> PeopleSpec | None:
        """``"unordered"`` -> all interchangeable; ``"ordered"`` -> ``None`` (no permutation);
        a list of lists of labels -> those groups. Raises ``DTWInputError`` otherwise."""
        if value == "ordered":
            return None
        if value == "unordered":
            return cls(None)
        if isinstance(value, str) or not isinstance(value, Sequence):
            raise DTWInputError(
                f"people must be 'ordered', 'unordered' or a list of groups of person labels, "
                f"not {value!r}")
        groups = tuple(tuple(str(p) for p in g) for g in value)
        flat = [p for g in groups for p in g]
        if len(set(flat)) != len(flat) or any(len(g) == 0 for g in groups):
            raise DTWInputError(f"people groups must be disjoint and non-empty: {value!r}")
        return cls(groups)

    def describe(self) -> str | list[list[str]]:
        """JSON-able form (``"unordered"`` or the groups), as stored in matrix keys."""
        return "unordered" if self.groups is None else [list(g) for g in self.groups]


def _split_side(side: str, name: str) -> tuple[str, str]:
    person, dot, rest = side.partition(".")
    if not dot or not person or not rest:
        raise DTWInputError(f"feature column {name!r}: expected '<person>.<part>' names")
    return person, rest


def _parse(name: str) -> tuple[bool, list[tuple[str, str]]]:
    """``(velocity, [(person, rest), ...])``: one side (per person) or two (a pair)."""
    m = _VELOCITY.match(name)
    inner = m.group(1) if m else name
    sides = inner.split("~")
    if len(sides) > 2:
        raise DTWInputError(f"feature column {name!r}: more than two '~'-joined ends")
    return bool(m), [_split_side(s, name) for s in sides]


def _format(velocity: bool, sides: Sequence[tuple[str, str]]) -> str:
    inner = "~".join(f"{p}.{r}" for p, r in sides)
    return f"d({inner})" if velocity else inner


def persons_of(columns: Iterable[str]) -> tuple[str, ...]:
    """The person labels the columns involve, sorted."""
    out: set[str] = set()
    for c in columns:
        out.update(p for p, _ in _parse(c)[1])
    return tuple(sorted(out))


def person_permutations(
    persons: Sequence[str], people: PeopleSpec | None = PeopleSpec()
) -> list[tuple[str, ...]]:
    """Every permutation of ``persons`` allowed by ``people`` as ``roles`` tuples (see the
    module docstring), the identity first, then in lexicographic order of the moved groups.

    ``people=None`` (ordered) gives the identity only; labels of a group that the columns do
    not involve are ignored.
    """
    persons = tuple(persons)
    if people is None:
        return [persons]
    groups = [persons] if people.groups is None else [
        tuple(p for p in g if p in persons) for g in people.groups]
    groups = [g for g in groups if len(g) > 1]
    out: list[tuple[str, ...]] = []
    for choice in itertools.product(*(itertools.permutations(g) for g in groups)):
        mapping = {p: p for p in persons}
        for g, perm in zip(groups, choice, strict=True):
            mapping.update(zip(g, perm, strict=True))
        out.append(tuple(mapping[p] for p in persons))
    return out or [persons]


def column_permutation(
    columns: Sequence[str], persons: Sequence[str], roles: Sequence[str]
) -> np.ndarray:
    """``(K,)`` int64 ``perm`` with ``values[:, perm]`` = the sequence with its people
    relabelled so that ``persons[k]`` takes the values of ``roles[k]``.

    Raises :class:`~srbp.errors.DTWInputError` naming the first column whose renamed form is
    not among ``columns`` (or a duplicated column name).
    """
    index = {c: i for i, c in enumerate(columns)}
    if len(index) != len(columns):
        dup = next(c for c in columns if list(columns).count(c) > 1)
        raise DTWInputError(f"feature column {dup!r} appears twice")
    rename = dict(zip(persons, roles, strict=True))
    perm = np.empty(len(columns), dtype=np.int64)
    for i, name in enumerate(columns):
        vel, sides = _parse(name)
        new = [(rename.get(p, p), r) for p, r in sides]
        j = index.get(_format(vel, new))
        if j is None and len(new) == 2:
            j = index.get(_format(vel, new[::-1]))  # a pair stored in the other order
        if j is None:
            raise DTWInputError(
                f"feature column {name!r} has no counterpart {_format(vel, new)!r} with the "
                f"people permuted as {dict(rename)}: these features cannot be compared with "
                "people unordered")
        perm[i] = j
    if len(set(perm.tolist())) != len(perm):
        raise DTWInputError(f"the people permutation {dict(rename)} maps two feature columns "
                            "onto one")
    return perm


def representation_permutations(
    blocks: Sequence[Sequence[str]], people: PeopleSpec | None = PeopleSpec()
) -> tuple[np.ndarray, list[tuple[str, ...]], tuple[str, ...]]:
    """Column permutations of a representation made of feature-set blocks joined side by side.

    ``blocks[b]`` are the column names of block ``b`` (in order); each block is permuted within
    itself (a block's scale, transform or weight acts on every column alike, so it commutes
    with the permutation). Returns ``(perms, roles, persons)``: ``perms`` ``(P, d)`` int64,
    row 0 the identity, ``roles`` the :func:`person_permutations` they come from (same order),
    ``persons`` the labels involved (every block must involve the same people).
    """
    persons: tuple[str, ...] | None = None
    for cols in blocks:
        p = persons_of(cols)
        if persons is not None and p != persons:
            raise DTWInputError(f"feature blocks involve different people: {persons} and {p}")
        persons = p
    persons = persons or ()
    roles = person_permutations(persons, people)
    rows = []
    for r in roles:
        parts, off = [], 0
        for cols in blocks:
            parts.append(column_permutation(cols, persons, r) + off)
            off += len(cols)
        rows.append(np.concatenate(parts) if parts else np.zeros(0, dtype=np.int64))
    perms = np.array(rows, dtype=np.int64).reshape(len(roles), -1)
    return perms, roles, persons


def inverse_indices(perms: np.ndarray) -> np.ndarray:
    """``(P,)`` int64: for each row of ``perms``, the row that is its inverse permutation.

    ``D(a, pi b) = D(pi^-1 a, b)``: in a symmetric matrix, the entry ``(j, i)`` of a pair
    whose best permutation is ``pi`` has ``pi^-1``. Raises ``DTWInputError`` if the set is not
    closed under inversion.
    """
    lookup = {tuple(p.tolist()): k for k, p in enumerate(perms)}
    out = np.empty(len(perms), dtype=np.int64)
    for k, p in enumerate(perms):
        inv = np.empty_like(p)
        inv[p] = np.arange(len(p))
        j = lookup.get(tuple(inv.tolist()))
        if j is None:
            raise DTWInputError("the column permutations are not closed under inversion")
        out[k] = j
    return out


def roles_label(persons: Sequence[str], roles: Sequence[str]) -> str:
    """``"A=B,B=A"``-style text of a permutation (query person = reference person)."""
    return ",".join(f"{p}={r}" for p, r in zip(persons, roles, strict=True))


def people_protocol(
    blocks: Sequence[Sequence[str]], people: str | Sequence[Sequence[str]]
) -> tuple[np.ndarray | None, dict | None]:
    """``(perms, key)`` of a representation under the ``people`` protocol.

    ``"ordered"`` gives ``(None, None)`` (people in file order: no permutation, no ``people``
    entry in the matrix key). Otherwise ``perms`` are :func:`representation_permutations` and
    ``key`` the JSON-able description stored in the matrix key (``people``, ``persons``,
    ``permutations`` as roles), so that stored distances are reused only under the same
    protocol.
    """
    spec = PeopleSpec.parse(people)
    if spec is None:
        return None, None
    perms, roles, persons = representation_permutations(blocks, spec)
    key = {"people": spec.describe(), "persons": list(persons),
           "permutations": [list(r) for r in roles]}
    return perms, key


def parse_people_option(text: str) -> str | list[list[str]]:
    """CLI form of ``people``: ``ordered``, ``unordered`` or groups ``A,B/C,D`` (each group's
    people interchangeable among themselves)."""
    if text in PEOPLE_PROTOCOLS:
        return text
    groups = [[p.strip() for p in g.split(",") if p.strip()] for g in text.split("/")]
    PeopleSpec.parse(groups)  # validates
    return groups
