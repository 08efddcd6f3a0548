"""Foraging grid worlds."""
