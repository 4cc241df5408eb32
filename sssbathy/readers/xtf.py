"""``readers.xtf``: eXtended Triton Format sidescan recordings (the stage over :mod:`sssbathy.formats.xtf_swath`)."""

from __future__ import annotations

from pathlib import Path

from sssbathy.formats.xtf import XtfSonar
from sssbathy.formats.xtf_swath import XtfReadOptions, XtfToSwath, nav_crs_problem, read_xtf_swath
from sssbathy.options import InputGlobs, field_suffixes, option
from sssbathy.readers.paths import expand
from sssbathy.stages.base import Reader
from sssbathy.swath import Swath


class XtfOptions(XtfReadOptions):
    paths: InputGlobs = option(description="XTF files, folders or glob patterns, one file per survey line (other files "
                               "in a folder are skipped)", suffixes=(".xtf",))


class XtfReader(Reader):
    """Read sidescan pings (port and starboard) and navigation from XTF files.

    Pings whose navigation is all zero are dropped with a warning. An altitude of 0 is taken as
    missing. Samples are kept in their stored integer type; the port channel is flipped to
    nadir-first. A file with sidescan channels at several frequencies gives one port/starboard
    pair, chosen by the ``frequency`` option; the choice is logged with the frequencies there are.
    """

    name = "readers.xtf"
    Options = XtfOptions
    options: XtfOptions

    @classmethod
    def check_options(cls, options: XtfOptions, base_dir: Path) -> list[tuple[str, str]]:  # type: ignore[override]
        """``nav_crs``, when given, must be a CRS pyproj knows."""
        problem = nav_crs_problem(options)
        return [] if problem is None else [("nav_crs", problem)]

    def paths(self) -> list[Path]:
        return expand(self.options.paths, self.context.base_dir, field_suffixes(type(self.options).model_fields["paths"])).files

    def read(self, path: Path) -> Swath:
        return read_xtf_swath(path, self.options)

    def to_swath(self, sonar: XtfSonar) -> Swath:
        """Parsed XTF pings to a :class:`~sssbathy.swath.Swath` (navigation in the file's CRS)."""
        return XtfToSwath(self.options).to_swath(sonar)
