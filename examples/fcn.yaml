# The shipped network on the real Iver2 line: a different sonar from the simulated ones it was
# trained on (see docs/network.md for what it does there).
#   sssbathy run examples/fcn.yaml
version: 1
crs: auto
reader: {type: readers.xtf, options: {paths: [data/scotsman-iver2.xtf]}}
sparse_depth: {type: sparse.altimeter}
estimator: {type: estimators.fcn, options: {weights: builtin}}
fuser: {type: fusers.weighted}
grid: {resolution_m: 0.5}
writers:
  - type: writers.geotiff
    options: {depth_path: out/fcn/depth.tif, uncertainty_path: out/fcn/uncertainty.tif, confidence_path: out/fcn/confidence.tif,
              count_path: out/fcn/count.tif}
  - type: writers.pointcloud
    options: {path: out/fcn/points.ply}
  - type: writers.quicklook
    options: {path: out/fcn/quicklook.png, title: "scotsman-iver2.xtf, estimators.fcn (builtin)"}
