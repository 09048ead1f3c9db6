"""Tests of srbp.dtw."""
