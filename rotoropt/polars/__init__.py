"""Aerofoil polars: tables, post-stall and 3-D corrections, smooth spline fits."""
