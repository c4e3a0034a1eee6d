"""Runs end to end: problem → solve → independent check → results on disk."""
