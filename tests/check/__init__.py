"""Tests of petriflow.check (a package, so module names here may repeat those elsewhere)."""
