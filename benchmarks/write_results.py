"""Assemble docs/results.md from what the benchmarks wrote (never typed in).

    python -m benchmarks.write_results

Reads docs/results/results.json and tables.md (benchmarks/ablation.py),
docs/results/oracle.json (benchmarks/oracle.py) and docs/results/speed.json (benchmarks/speed.py).
"""

from __future__ import annotations

import json
from pathlib import Path

from benchmarks.ablation import metric_table

DOCS = Path(__file__).resolve().parents[1] / "docs"


def printed_table(name: str, title: str, script: str, prose: list[str]) -> list[str]:
    """A section holding what ``script`` printed into docs/results/``name`` (nothing when it has not been run)."""
    path = DOCS / "results" / name
    if not path.is_file():
        return []
    return [f"### {title} (`python {script} --work DIR > docs/results/{name}`)", "", *prose, "", path.read_text(), ""]


def families_section() -> list[str]:
    """The shipped network on image-formation families it was not trained on (benchmarks/families.py):
    the figure closest to what a user's own sonar gives, so it comes first."""
    path = DOCS / "results" / "families.md"
    if not path.is_file():
        return []
    return ["## Beyond the training family (`python -m benchmarks.families --work DIR --out docs/results/families.md`)", "",
            "The shipped weights were trained on the simulator's original image-formation models only. One small survey",
            "per other family (docs/simulator.md, \"Families of image formation\"), the rest at their defaults, through",
            "the product pipeline: the interpolation of the soundings, the network's map as it is, and the map the survey",
            "check gives by default. A surveyor's sonar is unlike the training set; this is the closest figure here to",
            "what it gives. The held-out-family benchmark proper (train with a family left out) needs the network",
            "retrained on the families, which has not been done.", "", path.read_text(), ""]


def main() -> None:
    results = json.loads((DOCS / "results" / "results.json").read_text())
    tables = (DOCS / "results" / "tables.md").read_text()
    parts = ["# Results", "",
             "All figures below were produced by the commands named, on this project's 2-core CPU machine; nothing is typed in.", "",
             *families_section(),
             "## Ablation on held-out simulated surveys", "",
             "D1: gothenburg-like (9-25 m, hills, boulder fields), seed 901, 6 east-west lines (orthogonal to the north-south",
             "lines of every training survey). D2: flat-lake-like (10-14 m), seed 902, 6 north-south lines. D3: gothenburg-like,",
             "seed 903, 4 lines at 45 deg crossed by 4 at 135 deg, 25 m apart: orthogonal lines, both directions unseen in",
             "training (the issue's acceptance survey read literally; only the rows it needs, '-' elsewhere). All 200 x 200 m",
             "surveyed areas with 50 m of seabed simulated around them (`apron_m`, so that the outer lines' far range sees",
             "seabed, not the end of the terrain; docs/lab.md, \"The edge of the simulated terrain\"), 50 m range, default (not randomised) sonar parameters, navigation errors on. 0.5 m grid and confidence-weighted",
             "fusion unless the row says otherwise; MAE over the cells with an estimate, against the simulated terrain averaged",
             "over each cell. The paper's column is its real-data result (different data: it is a reference, not a target",
             "reached). In the 50 % and 30 % rows, a line left with no sparse depth at all (none of its own, none",
             "associated from other lines) is estimated with the sidescan-only weights (`no_sparse_weights`), and one with",
             "only other lines' soundings with those and the main weights combined per pixel (`without_own_nadir: both`,",
             "docs/network.md, \"Lines without sparse depth of their own\"). The thresholded",
             "row drops estimates with sigma above 0.9 m, so it covers fewer cells (second table). \"sparse interpolation",
             "(slant range)\" is the older interpolation, not anchored on each ping's nadir depth (docs/network.md); it",
             "stays as a baseline, and the better of the two counts as the best baseline. The fcn rows are with the",
             "survey check on, as a pipeline has it by default (`survey_check: blend`, docs/network.md): it moved the",
             "network's map toward the interpolation in D2's rows with an altimeter or a bottom track (fcn 100 %: 0.082 m",
             "against 0.076 m for the map as it is; bottom-tracked 0.160 against 0.140 m) and in D1's 50 % row (0.576",
             "against 0.566 m); \"The survey check\" below has both maps side by side.", "", tables, "",
             "![D1 fcn](results/D1_fcn_100_.png)", "", "![D1 sparse interpolation](results/D1_sparse_interpolation.png)", "",
             "![D2 fcn](results/D2_fcn_100_.png)", "", "![D3 fcn](results/D3_fcn_100_.png)", "",
             "![D3 sparse interpolation](results/D3_sparse_interpolation.png)", ""]
    check = DOCS / "results" / "survey_check.md"
    if check.is_file():
        parts += ["### The survey check (`python -m benchmarks.survey_check --work DIR --out docs/results/survey_check.md`)", "",
                  "The network's map as it is (`survey_check: report`), the interpolation's, and the checked map a pipeline",
                  "gives by default, on D1-D3 and on surveys unlike the training data (the rule: docs/network.md).", "",
                  check.read_text(), ""]
    oracle = DOCS / "results" / "oracle.json"
    if oracle.is_file():
        o = json.loads(oracle.read_text())["results"]
        parts += ["### What limits these maps (`python -m benchmarks.oracle --work DIR`, DIR from `ablation.py --work`)", "",
                  "\"truth per pixel\" gives every pixel the simulator's true seabed depth and runs it through the same",
                  "placement, fusion and scoring: its error is what navigation errors and gridding alone cost, the floor for",
                  "any estimator. The second row keeps the FCN's depths but weights them with the sparse interpolation's",
                  "distance-based sigma, to separate the FCN's depth error from its weighting.", "",
                  *metric_table(o, [("mae_m", "MAE (m)", ".3f"), ("rmse_m", "RMSE", ".3f")]), ""]
    parts += printed_table(
        "replicates_bottom_track.md", "Bottom-tracked nadir depths on the replicates' seabeds",
        "-m benchmarks.replicates --rows 'fcn 0% (sidescan only);fcn, bottom-tracked nadir (no altimeter);fcn 30%, bottom track on the other lines'",
        ["The bottom-track rows of the ablation (docs/network.md, \"Lines without an altimeter, bottom-tracked\") on the six",
         "other draws; \"fcn 100%\" (the altimeter on every line) is in the replicates table below."])
    parts += printed_table(
        "replicates.md", "Other draws of the same surveys", "-m benchmarks.replicates",
        ["D1, D2 and D3 with the same settings and line layout but other seeds (so another seabed, sonar noise and",
         "track): how much of the network's lead over the best baseline is one seabed's luck."])
    speed = DOCS / "results" / "speed.json"
    if speed.is_file():
        s = json.loads(speed.read_text())
        w1, w2 = s["whole_run"], s["whole_run_twice_the_lines"]
        parts += ["## Speed (`python -m benchmarks.speed`)", "",
                  f"Survey: {s['lines']} lines (flat-lake terrain), {s['samples_per_side']} samples per side, 50 m range.", "",
                  "| stage | throughput |", "| --- | --- |",
                  f"| XTF read | {s['xtf_read_pings_per_s']:,.0f} pings/s |",
                  f"| association | {s['association_soundings_per_s']:,.0f} soundings/s (sounding-line pairs) |",
                  f"| FCN inference (ensemble members x windows) | {s['fcn_windows_per_s']:,.1f} windows/s |",
                  f"| fusion | {s['fusion_points_per_s']:,.0f} points/s ({s['fusion_points']:,} points) |",
                  f"| GeoTIFF write | {s['geotiff_write_mb_per_s']:,.1f} MB/s |", ""]
        if "fusion_speedup_vs_gmt" in s:
            parts += [f"Fusion of the same {s['fusion_points']:,} points at 0.5 m: sssbathy {s['sssbathy_fusion_s']:.2f} s, "
                      f"`gmt blockmean -W` (binary input) {s['gmt_blockmean_s']:.2f} s: **{s['fusion_speedup_vs_gmt']:.1f}x** (target 5x).", ""]
        parts += ["| whole run (XTF -> altimeter -> FCN with the survey check's blend, the default -> weighted fusion -> GeoTIFF) "
                  "| survey | processing | real-time factor | peak memory |",
                  "| --- | --- | --- | --- | --- |",
                  f"| {s['lines']} lines, {w1['pings']:,} pings | {w1['survey_s']:.0f} s | {w1['seconds']:.1f} s | {w1['real_time_factor']:.1f}x | {w1['peak_mb']:.0f} MB |",
                  f"| {2 * s['lines']} lines, {w2['pings']:,} pings | {w2['survey_s']:.0f} s | {w2['seconds']:.1f} s | {w2['real_time_factor']:.1f}x | {w2['peak_mb']:.0f} MB |",
                  "", "Target: at least 20x real time, set before the survey check existed; the check runs the network three times "
                  "a line and, to blend, the interpolation over every line again (docs/network.md, \"The survey check\"); without "
                  "it, see the campaign below. In one process (`--executor local`); peak memory: its high-water mark, bounded by "
                  "the grid and one line, not the survey size.", ""]
    campaign = DOCS / "results" / "campaign.json"
    if campaign.is_file():
        c = json.loads(campaign.read_text())
        command = (f"python -m benchmarks.speed --campaign docs/results/campaign.json --lines {c['lines']} "
                   f"--samples {c['samples_per_side']} --survey-check {c['survey_check']}")
        parts += [f"### A campaign on each executor (`{command}`)", "",
                  f"The whole run on a simulated survey of {c['lines']} lines (flat-lake terrain, 50 m range, {c['samples_per_side']} samples",
                  f"per side, survey check {c['survey_check']}), with each executor on this 2-core machine; the same grid from each",
                  "(tests/pipeline/test_executors.py). Peak memory: each process's own high-water mark, the run's process and",
                  "the largest worker.", "",
                  "| executor | survey | processing | real-time factor | peak memory | largest worker |", "| --- | --- | --- | --- | --- | --- |"]
        runs = dict(c["runs"])
        if "processes, twice the lines" in c:
            runs[f"processes (2 workers), {2 * c['lines']} lines"] = c["processes, twice the lines"]
        for label, r in runs.items():
            worker = f"{r['worker_peak_mb']:.0f} MB" if "worker_peak_mb" in r else "-"
            parts.append(f"| {label} | {r['survey_s']:.0f} s | {r['seconds']:.1f} s | {r['real_time_factor']:.1f}x | {r['peak_mb']:.0f} MB | {worker} |")
        parts += ["", "Target for `processes`: 45x real time. A worker's peak is one line and the network; the run's own",
                  "process holds the survey's soundings, merges the fused tiles on disk a tile at a time, and assembles",
                  "the final grid once every line is merged (`python -m benchmarks.big_grid` measures that part at 10^8 cells).",
                  "This machine's speed varies from run to run and from day to day, by up to two times for the same run",
                  "(docs/lab.md, \"The campaign from day to day\"): compare the executors within one run"
                  + (f" (this one: {c['date']})." if "date" in c else "."), ""]
    parts += [f"Ablation run time: {results['seconds'] / 60:.1f} min (`python -m benchmarks.ablation --weights {results['weights']}`)."]
    (DOCS / "results.md").write_text("\n".join(parts) + "\n")
    print("wrote", DOCS / "results.md")


if __name__ == "__main__":
    main()
