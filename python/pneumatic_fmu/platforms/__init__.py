"""Checkout only (not in the wheel): :mod:`~pneumatic_fmu.platforms.harness` drives an FMU binary
through the C importer of ``tests/platform/`` for the platform tests and benchmark
(docs/platforms.md)."""
