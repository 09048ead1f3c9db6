"""Per-frame features of multi-person poses: RP, Joint Distance and SRBP.

Every function takes positions ``pos`` of shape ``(T, P, J, 3)`` in metres (all ``P`` people
in one world frame, the topology's vertical axis up) and a :class:`~srbp.topology.Topology`,
and returns ``(values, column_names)`` with ``values`` float64 of shape ``(T, K)``:

- :func:`relative_positions` (RP, paper Eq. 1): unit bone vectors after removing each person's
  root translation and turn about the vertical axis; unitless, ``K = P * n_bones * 3``.
- :func:`joint_distances` (JD, Yun et al. 2012): distances between all pairs of joints of all
  people; metres, ``K = C(P * J, 2)``.
- :func:`srbp` (SRBP, paper Eqs. 2-5): connectivity of body parts in the Delaunay mesh of
  feature points sampled along the bones; 1/m per point.

Feature-set specs and digests are in :mod:`srbp.features.featuresets`, Parquet extraction with
Dask in :mod:`srbp.features.extract`, the ``srbp features`` subcommand in
:mod:`srbp.features.command`.
"""

from srbp.features.jd import joint_distances
from srbp.features.points import DEFAULT_STEP, sample_points
from srbp.features.relations import srbp
from srbp.features.rp import relative_positions

__all__ = ["DEFAULT_STEP", "joint_distances", "relative_positions", "sample_points", "srbp"]
