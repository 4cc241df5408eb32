"""Sparse-depth sources: georeferenced soundings from the altimeter, DVL or the sidescan nadir."""
