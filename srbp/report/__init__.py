"""Reporting: Table 1 beside the paper, confusion matrices, Figures 2 and 3, summary skeleton.

:mod:`.tables` (Table 1, confusion counts, timings, summary), :mod:`.figures` (PNGs),
:mod:`.similarity` (Figure 3 similarity matrices and block ratios) and :mod:`.command`
(the ``srbp report`` subcommand).
"""
