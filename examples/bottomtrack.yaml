# The quickstart line with the depth under the track taken from the sidescan itself
# (sparse.nadir bottom tracking) instead of the recorded altitude.
#   sssbathy run examples/bottomtrack.yaml
# beam_edge_depression_deg: the Sea Scan HDS's first echo starts about 66 deg below horizontal
# (as the default path tracker picks it), not straight down; see docs/sparse.md for how that was
# measured and what it does.
version: 1
crs: auto
reader: {type: readers.xtf, options: {paths: [data/scotsman-iver2.xtf]}}
sparse_depth:
  type: sparse.nadir
  # From `sssbathy calibrate-nadir data/scotsman-iver2.xtf` (this sonar's first echo starts 66 deg below horizontal).
  options: {tracker: path, beam_edge_depression_deg: 65.5}
estimator: {type: estimators.flat}
fuser: {type: fusers.weighted}
grid: {resolution_m: 0.5}
writers:
  - type: writers.geotiff
    options: {depth_path: out/bottomtrack/depth.tif, confidence_path: out/bottomtrack/confidence.tif}
  - type: writers.soundings
    options: {csv_path: out/bottomtrack/soundings.csv, path: out/bottomtrack/soundings.gpkg}
