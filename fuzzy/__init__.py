"""Mamdani fuzzy inference for process parameters. Imports nothing of the project."""
