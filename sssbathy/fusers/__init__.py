"""Fusers: per-cell combination of all lines' placed points into one grid."""
