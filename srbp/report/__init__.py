"""Reporting: Table 1 beside the paper, confusion matrices, Figures 2 and 3, summary skeleton.

:mod:`.tables` (Table 1, confusion counts, timings, summary), :mod:`.figures` (PNGs),
:mod:`.similarity` (Figure 3 similarity matrices and block ratios), :mod:`.figure3` (Figure
3's files), :mod:`.build` (every file of the report), :mod:`.run_summary` (the end-of-run
summary); :mod:`.command`, :mod:`.figure3_command` and :mod:`.arguments` parse the options of
``srbp report`` and ``srbp figure3``.
"""
