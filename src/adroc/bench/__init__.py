"""Benchmarks behind ``adroc bench``; each module has ``run(args) -> dict``."""
