"""The run's work folder as a cache, so that a stopped campaign resumes (``sssbathy run --resume``).

Every entry is named by a key made of the input file's sha256 and the pipeline's settings (the
document as run, less ``execution``, and the sssbathy version): the same file under the same
settings gives the same key, anything else another. Per line there are three files, all plain
npz (never a pickle: a work folder may be shared):

- ``KEY.npz``: the line in the output CRS (the survey phase's working copy);
- ``KEY.soundings.npz``: its soundings, pings, dropped pings and the output CRS;
- ``KEY.line.npz``: what the line phase made of it: its fuser's sums, its survey-check sums,
  what each writer takes of it (the points a writer keeps, the footprint), its figures.

With ``resume`` the survey phase takes a line's soundings from the cache instead of reading the
file, and the line phase skips every line whose result is there. Results are written as each
line is merged, so a run stopped at any point (Ctrl-C, a killed process, a bad line) keeps the
lines before it.
"""

from __future__ import annotations

import hashlib
import json
import logging
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Any

import numpy as np
import shapely
from pyproj import CRS

from sssbathy import __version__
from sssbathy.atomic import atomic_path, pid_lock
from sssbathy.digests import sha256_of
from sssbathy.products import LineProduct, PlacedPoints, Soundings
from sssbathy.survey_check import LineCheckSums

log = logging.getLogger(__name__)

CACHE_VERSION = 1
"""Bump when what the entries hold changes: older entries then never match."""


def settings_digest(settings: dict[str, Any]) -> str:
    """What the line results depend on besides the input file: the pipeline as run, less where it runs."""
    relevant = {key: value for key, value in settings.items() if key != "execution"}
    text = json.dumps({"settings": relevant, "sssbathy": __version__, "cache": CACHE_VERSION}, sort_keys=True, default=str)
    return hashlib.sha256(text.encode()).hexdigest()


LOCK_NAME = "run.lock"


@contextmanager
def one_run_at_a_time(folder: Path) -> Iterator[None]:
    """Hold ``folder`` for this run: a second run with the same work folder (the same pipeline
    started twice) would overwrite the working copies the first reads and write the same outputs,
    so it is refused, naming the process that holds it. A lock left by a process that no longer
    exists (killed) is taken over."""
    busy = (f"{folder}: another sssbathy run (process {{}}) is using this work folder; wait for it to finish, "
            "or give this run its own --work folder")
    with pid_lock(folder / LOCK_NAME, busy.format):
        yield


class WorkFolder:
    """The run's work folder: working copies always, and the resume cache."""

    def __init__(self, folder: Path, settings: dict[str, Any], resume: bool) -> None:
        self.folder = folder
        self.resume = resume
        self._settings = settings_digest(settings)
        self._keys: dict[Path, str] = {}

    def key(self, path: Path, sha256: str = "") -> str:
        """The cache key of an input file under this run's settings. ``sha256``: the file's, from
        the read that parsed it (:attr:`~sssbathy.swath.Swath.source_sha256`), so that it is not
        opened again to checksum it; without it (resuming, before any read) the file is checksummed."""
        if path not in self._keys:
            digest = sha256 or sha256_of(path)
            self._keys[path] = hashlib.sha256(f"{digest}:{self._settings}".encode()).hexdigest()[:32]
        return self._keys[path]

    def copy_path(self, path: Path) -> Path:
        """Where the working copy of the input file ``path`` goes."""
        return self.folder / f"{self.key(path)}.npz"

    # The survey phase's entry: soundings and what the survey needs of the line without reading it.

    def save_soundings(self, path: Path, soundings: Soundings, pings: int, dropped: dict[str, int], crs: CRS,
                       reach: tuple[float, float, float, float]) -> None:
        with atomic_path(self.folder / f"{self.key(path)}.soundings.npz") as tmp, open(tmp, "wb") as handle:
            np.savez(handle, x=soundings.x, y=soundings.y, depth_m=soundings.depth_m, sigma_m=soundings.sigma_m,
                     ping=soundings.ping, source=np.array(soundings.source), nadir_depth_m=soundings.nadir_depth_m,
                     pings=np.array(pings), dropped=np.array(json.dumps(dropped)), crs=np.array(crs.to_wkt()),
                     reach=np.array(reach, dtype=np.float64))

    def load_soundings(self, path: Path) -> tuple[Soundings, int, dict[str, int], CRS, tuple[float, float, float, float]] | None:
        """The cached soundings, pings, dropped pings by reason, output CRS and reach (see
        :class:`~sssbathy.pipeline.survey.SurveyLine`) of ``path`` (None: not there, or not resuming)."""
        if not self.resume:  # the key checksums the file: not before it is read, unless resuming
            return None
        entry = self.folder / f"{self.key(path)}.soundings.npz"
        if not entry.is_file() or not self.copy_path(path).is_file():
            return None
        try:
            with np.load(entry, allow_pickle=False) as data:
                soundings = Soundings(data["x"], data["y"], data["depth_m"], data["sigma_m"], data["ping"],
                                      str(data["source"]), data["nadir_depth_m"])
                minx, miny, maxx, maxy = (float(v) for v in data["reach"])
                reasons = json.loads(str(data["dropped"]))
                if not isinstance(reasons, dict):  # an entry from before the reasons were kept
                    raise ValueError("no dropped-ping reasons")
                dropped = {str(reason): int(n) for reason, n in reasons.items()}
                return (soundings, int(data["pings"]), dropped, CRS.from_wkt(str(data["crs"])),
                        (minx, miny, maxx, maxy))
        except (OSError, ValueError, KeyError) as error:
            log.warning("%s: unreadable cache entry (%s); reading the file again", entry, error)
            return None

    # The line phase's entry.

    def result_path(self, path: Path) -> Path:
        return self.folder / f"{self.key(path)}.line.npz"

    def has_result(self, path: Path) -> bool:
        return self.resume and self.result_path(path).is_file()

    def save_result(self, path: Path, result: Any) -> bool:
        """Keep a line's :class:`~sssbathy.pipeline.lines.LineResult`; False when it cannot be kept
        (a fuser without :meth:`~sssbathy.stages.base.Fuser.state`, a writer that keeps whole lines)."""
        state = result.fused.state()
        if state is None:
            return False
        arrays: dict[str, np.ndarray] = {f"fuser_{name}": np.asarray(value) for name, value in state.items()}
        arrays["figures"] = np.array(json.dumps(result.figures))
        if result.check is not None:
            c = result.check
            arrays["check"] = np.array([c.pixels, c.lines, c.abs_estimator, c.abs_reference, c.squared_z], dtype=np.float64)
        kinds = []
        for k, record in enumerate(result.records):
            if record is None:
                kinds.append(0)
                continue
            if record.swath.n_samples != 0:  # a whole line: not kept (a third-party writer's default record)
                return False
            kinds.append(1)
            p = record.points
            arrays[f"record_{k}_points"] = np.stack([p.x, p.y, p.depth_m, p.sigma_m])
            arrays[f"record_{k}_placed"] = np.array(record.points_placed)
            arrays["footprint"] = np.frombuffer(shapely.to_wkb(record.footprint), dtype=np.uint8)
        arrays["record_kinds"] = np.array(kinds, dtype=np.int64)
        with atomic_path(self.result_path(path)) as tmp, open(tmp, "wb") as handle:
            np.savez(handle, **arrays)
        return True

    def load_result(self, path: Path, line: Any, new_fuser: Any) -> Any:
        """The kept result of ``line`` (a :class:`~sssbathy.pipeline.survey.SurveyLine`); ``new_fuser()``
        makes the empty fuser its sums go into."""
        from sssbathy.pipeline.lines import LineResult  # noqa: PLC0415 (lines imports survey, which imports this module)

        with np.load(self.result_path(path), allow_pickle=False) as data:
            arrays = {name: data[name] for name in data.files}
        fused = new_fuser()
        fused.load_state({name[len("fuser_"):]: value for name, value in arrays.items() if name.startswith("fuser_")})
        check = None
        if "check" in arrays:
            pixels, lines, abs_e, abs_r, z2 = arrays["check"].tolist()
            check = LineCheckSums(int(pixels), int(lines), abs_e, abs_r, z2)
        records: list[LineProduct | None] = []
        kinds = arrays["record_kinds"].tolist()
        if any(kinds):
            swath = line.load()
            footprint = shapely.from_wkb(arrays["footprint"].tobytes())
        for k, kind in enumerate(kinds):
            if kind == 0:
                records.append(None)
                continue
            x, y, depth, sigma = arrays[f"record_{k}_points"]
            records.append(LineProduct.record(line.index, swath, line.soundings, PlacedPoints(x, y, depth, sigma),
                                              footprint, int(arrays[f"record_{k}_placed"])))
        return LineResult(line.index, fused, check, records, json.loads(str(arrays["figures"])))
