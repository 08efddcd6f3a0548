"""Learners, transfer, experiments, metrics, plots."""
