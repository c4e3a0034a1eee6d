"""Constraint studies: one problem solved along a sweep, with its store, executors and report."""
