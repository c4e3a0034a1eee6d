"""Figures: pure functions that take rotoropt records and a path and write an image."""
