"""Experiments: sweeps of runs, the results database, and what is computed from stored runs."""
