"""srbp: Spatial Relations of Human Body Parts for multi-person motion retrieval and classification.

The package turns raw multi-person skeleton captures into Parquet frames, per-frame features
(RP, Joint Distance, SRBP), DTW distance matrices, cross-subject SVM evaluations and reports.
"""

from importlib.metadata import PackageNotFoundError, version

try:
    __version__ = version("srbp")
except PackageNotFoundError:  # running from a source tree without installation
    __version__ = "0.0.0+unknown"

__all__ = ["__version__"]
