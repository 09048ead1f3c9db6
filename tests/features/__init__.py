"""Tests of srbp.features."""
