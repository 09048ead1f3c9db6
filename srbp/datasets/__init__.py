"""Capture datasets: readers of real releases (SBU) and the embedded synthetic generator."""
