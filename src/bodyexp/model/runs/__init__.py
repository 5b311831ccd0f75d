"""Runs: one run of a learner from its settings and seed, the exact replay of a stored
trial, the speed benchmark."""
