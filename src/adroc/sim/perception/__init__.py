"""Simulated perception: the detector and pose model, its random streams and its kernel."""
