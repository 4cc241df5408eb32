"""Depth estimators: waterfall + soundings -> per-pixel depth and uncertainty."""
