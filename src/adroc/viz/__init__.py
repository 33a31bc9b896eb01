"""Overlays, plots and animations (matplotlib and OpenCV are imported inside functions)."""
