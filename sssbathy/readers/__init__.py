"""Reader stages: survey files to canonical swaths, over a list of paths.

Each is a thin adapter over its format's reading in :mod:`sssbathy.formats` (where
:func:`~sssbathy.formats.read_swath` reads one file as a library call, with the same options).
"""
