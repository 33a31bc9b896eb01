"""The headless underwater simulator."""
