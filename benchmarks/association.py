"""Association speed: every line's altimeter soundings into every line of a 36-line survey.

    python -m benchmarks.association [--survey DIR]     # DIR from `sssbathy simulate --preset flat-lake`

Without --survey, the flat-lake preset (36 lines, 0.16 km^2) is simulated first (~5 minutes).
Prints the number of soundings, the time to associate them into all lines, and soundings/s.
"""

from __future__ import annotations

import argparse
import tempfile
import time
from pathlib import Path

from sssbathy.association import associate, concat_soundings
from sssbathy.formats.npz import load_swath
from sssbathy.sim.settings import resolve_settings
from sssbathy.sim.simulate import simulate_survey
from sssbathy.sparse.altimeter import AltimeterOptions, AltimeterSource
from sssbathy.stages.base import RunContext


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--survey", type=Path, default=None)
    args = parser.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        folder = args.survey
        if folder is None:
            settings, _ = resolve_settings("flat-lake", {}, seed=11)
            folder = simulate_survey(settings, Path(tmp), seed=11).out_dir
        files = sorted((folder / "lines").glob("*.npz"))
        swaths = [load_swath(p) for p in files]
        source = AltimeterSource(AltimeterOptions(), RunContext(crs=swaths[0].crs))
        soundings = concat_soundings([source.soundings(s) for s in swaths])
        started = time.perf_counter()
        placed = sum(associate(s, soundings).count for s in swaths)
        seconds = time.perf_counter() - started
    pings = sum(s.n_pings for s in swaths)
    print(f"{len(swaths)} lines, {pings} pings, {soundings.count} soundings")
    print(f"associated into every line in {seconds:.2f} s: {soundings.count * len(swaths) / seconds:,.0f} sounding-line pairs/s, "
          f"{placed} pixels got a sounding")


if __name__ == "__main__":
    main()
