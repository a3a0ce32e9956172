"""Fuzz tests: bad input of every kind through the readers and the command (issue 13)."""
