"""Benchmarks behind ``curvitrack bench``: timing on this machine, never part of the tests."""
