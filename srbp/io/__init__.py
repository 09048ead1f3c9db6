"""Input/output helpers: atomic Parquet writing, schema metadata."""
