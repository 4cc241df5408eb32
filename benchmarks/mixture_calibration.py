"""How well each network's sigma matches its error on lines without a nadir depth of their own.

    python -m benchmarks.mixture_calibration --work DIR [--weights builtin] [--offset 30]

``estimators.fcn`` with ``without_own_nadir: both`` combines the main and the sidescan-only
weights per pixel with weights 1/sigma^2; that is only right if both sigmas are calibrated
(the RMS of error / sigma is 1). This simulates the ablation's three survey layouts with seeds
``seed + offset`` (offset 30: seeds 931-933, used by no training survey, no held-out survey and no
replicate), and for every line estimates it twice from only the other lines' soundings (its own
altimeter dropped): with the main weights and with the sidescan-only weights. It compares each
seabed pixel with the simulator's per-pixel truth and prints, per survey and network, the MAE,
the median of |error| / sigma and the RMS of error / sigma. For reference, the main weights on the
same lines with their own altimeter too.
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import numpy as np

from benchmarks.ablation import SURVEYS, simulated

from sssbathy.association import associate, concat_soundings  # noqa: E402
from sssbathy.estimators.fcn import FcnEstimator, FcnOptions  # noqa: E402
from sssbathy.formats.npz import load_swath  # noqa: E402
from sssbathy.products import DepthEstimate, SparseDepth  # noqa: E402
from sssbathy.sim.settings import resolve_settings  # noqa: E402
from sssbathy.sim.simulate import load_truth  # noqa: E402
from sssbathy.sparse.altimeter import AltimeterOptions, AltimeterSource  # noqa: E402
from sssbathy.stages.base import RunContext  # noqa: E402


def errors(estimate: DepthEstimate, truth: dict) -> tuple[np.ndarray, np.ndarray]:
    """Error (estimate - truth, m) and sigma of every seabed pixel both sides have an estimate for."""
    err, sig = [], []
    for side in ("port", "starboard"):
        depth, sigma = getattr(estimate, f"{side}_depth_m"), getattr(estimate, f"{side}_sigma_m")
        seabed = (truth[f"{side}_code"] == 0) & np.isfinite(depth) & np.isfinite(sigma)
        err.append((depth - truth[f"{side}_depth_m"])[seabed])
        sig.append(sigma[seabed])
    return np.concatenate(err), np.concatenate(sig)


def summary(err: np.ndarray, sig: np.ndarray) -> str:
    z = err / np.maximum(sig, 1e-6)
    return f"{err.size} | {np.mean(np.abs(err)):.3f} | {np.median(np.abs(z)):.2f} | {np.sqrt(np.mean(z**2)):.2f}"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--work", type=Path, required=True, help="folder for the simulated calibration surveys")
    parser.add_argument("--weights", default="builtin")
    parser.add_argument("--offset", type=int, default=30, help="seed offset from the held-out surveys' seeds")
    args = parser.parse_args()
    started = time.perf_counter()
    print("| survey | seed | weights | sparse depth | pixels | MAE (m) | median abs(err) / sigma | RMS err / sigma |")
    print("| --- | --- | --- | --- | --- | --- | --- | --- |")
    for key, (preset, seed, overrides) in SURVEYS.items():
        settings, _ = resolve_settings(preset, overrides, seed + args.offset)
        folder, _ = simulated(settings, args.work / f"{key}_{seed + args.offset}", seed + args.offset, True)
        swaths = [load_swath(p) for p in sorted((folder / "lines").glob("*.npz"))]
        ctx = RunContext(crs=swaths[0].crs, resolution_m=0.5)
        altimeter = AltimeterSource(AltimeterOptions(), ctx)
        soundings = [altimeter.soundings(s) for s in swaths]
        nobody = NoSparseSource(SparseOptions(), ctx)
        main_only = FcnEstimator(FcnOptions(weights=args.weights, without_own_nadir="main"), ctx)
        alone = FcnEstimator(FcnOptions(weights=f"{args.weights}-sidescan-only"), ctx)
        found: dict[str, list[tuple[np.ndarray, np.ndarray]]] = {"main, own": [], "main, others'": [], "sidescan-only": []}
        for i, swath in enumerate(swaths):
            truth = load_truth(folder / "truth" / swath.source.name)
            others = concat_soundings([s for j, s in enumerate(soundings) if j != i])
            without_own = SparseDepth(nobody.soundings(swath), associate(swath, others))
            with_own = SparseDepth(soundings[i], associate(swath, concat_soundings(soundings)))
            found["main, own"].append(errors(main_only.estimate(swath, with_own), truth))
            if without_own.image.count:
                found["main, others'"].append(errors(main_only.estimate(swath, without_own), truth))
                found["sidescan-only"].append(errors(alone.estimate(swath, without_own), truth))
        for name, parts in found.items():
            if parts:
                err, sig = (np.concatenate(x) for x in zip(*parts))
                weights, sparse = name.split(", ") if ", " in name else (name, "none")
                print(f"| {key} | {seed + args.offset} | {weights} | {sparse} | {summary(err, sig)} |", flush=True)
    print(f"\nSeabed pixels of every line; done in {(time.perf_counter() - started) / 60:.1f} min")


if __name__ == "__main__":
    main()
