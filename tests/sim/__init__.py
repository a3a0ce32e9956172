"""Tests of petriflow.sim, the simulated robot world."""
