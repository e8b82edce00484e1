"""Batch 10: hardening mutants of the maps package (written with the tests in view, like batch 7)."""

from mutant import Mutant

MUTANTS = []
