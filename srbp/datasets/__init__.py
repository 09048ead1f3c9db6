"""Capture datasets: the kinds of dataset (:mod:`srbp.datasets.registry`) and their readers.

Four kinds: ``sbu`` (an SBU Kinect Interaction release folder), ``synthetic`` (the embedded
generator), ``bvh`` (motion-capture takes, :mod:`srbp.datasets.bvh`) and ``table`` (joint
tables, :mod:`srbp.datasets.table`). A kind declares its settings and how it lists and reads
its capture groups (:mod:`srbp.datasets.kind`); the readers return
:class:`srbp.frames.Capture` objects.

Names: one concept, one name, in every kind.

``<Kind>Settings``
    a dataset entry's settings, parsed and checked: :class:`~srbp.datasets.table.TableSettings`,
    :class:`~srbp.datasets.bvh.BvhSettings`, :class:`~srbp.datasets.synthetic.SyntheticSettings`,
    and :class:`~srbp.datasets.skeleton.SkeletonSettings` (the ``topology`` / ``map_to`` /
    ``fps_out`` keys every reader honours); each is built by ``from_options`` from the entry's
    options and raises a one-line :class:`~srbp.errors.ConfigError`. "Options" is the raw
    mapping, "settings" its parsed form; a settings object names its dataset ``dataset``
    (the dataset itself, :class:`~srbp.datasets.registry.DatasetSpec`, has a ``name``).
``groups``
    the capture groups of a dataset, sorted: ``DatasetKind.groups(spec)``,
    ``DatasetSpec.groups()``, ``sbu.groups(root)``, ``synthetic.groups(settings)``,
    ``table.groups(settings)``, ``Manifest.groups()``.
``fold_map``
    group -> cross-validation fold (an integer >= 1): ``DatasetKind.fold_map(spec)`` (the
    kind's own split), ``DatasetSpec.fold_map()`` (updated by the configured ``folds``),
    ``sbu.fold_map()``, ``synthetic.fold_map(settings)``, ``table.fold_map(...)``,
    ``Manifest.fold_map()``, ``manifest.resolve_fold_map(...)``,
    ``srbp.dtw.foldwise.read_fold_map`` (from an index file). ``folds`` is only the
    configuration key (``DatasetSpec.folds``: the configured overrides).
``sequence_id`` / ``name``
    ``sequence_id`` is always the full id ``<dataset>/<group>/<name>`` (of a
    :class:`~srbp.frames.Capture`, an index row, a feature row); a sequence's own ``name`` within
    its group is the manifest's ``sequence`` column (:class:`~srbp.datasets.manifest.SequenceRow`,
    which is both a manifest row and an inline ``sequences:`` entry of a bvh dataset).
``PersonFile``
    one person's source file of a sequence (path, person, frame offset, participant), in every
    kind that reads per-person files.
``persons`` / ``participants``
    ``persons`` are the labels on a capture's person axis (``A``, ``B``, ...:
    :func:`srbp.frames.default_person_ids`); ``participants`` are who plays them.
"""
