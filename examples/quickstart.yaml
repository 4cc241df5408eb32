# sssbathy quickstart: a real Sea Scan HDS 600 kHz line from an Iver2 AUV (see data/README.md)
# to depth and uncertainty GeoTIFFs (Cloud Optimized), a point cloud and the swath footprint.
# Relative paths are resolved against this file's folder.
#   sssbathy run examples/quickstart.yaml
version: 1
crs: auto                      # UTM zone of the survey (here EPSG:32619)
reader:
  type: readers.xtf
  options:
    paths: [data/scotsman-iver2.xtf]
sparse_depth:
  type: sparse.altimeter
  options:
    sigma_m: 0.1
estimator:
  type: estimators.flat        # the network is examples/fcn.yaml: same slot, or --set estimator.type=estimators.fcn
  options:
    slope_prior_deg: 2.0
fuser:
  type: fusers.weighted
grid:
  resolution_m: 0.5
writers:
  - type: writers.geotiff
    options:
      depth_path: out/quickstart/depth.tif
      uncertainty_path: out/quickstart/uncertainty.tif   # one sigma, metres
      confidence_path: out/quickstart/confidence.tif
      count_path: out/quickstart/count.tif
  - type: writers.pointcloud
    options:
      path: out/quickstart/points.ply
  - type: writers.coverage
    options:
      path: out/quickstart/coverage.gpkg
  - type: writers.quicklook
    options:
      path: out/quickstart/quicklook.png
      title: "scotsman-iver2.xtf, flat-seabed estimator"
  - type: writers.soundings
    options:
      csv_path: out/quickstart/soundings.csv
      path: out/quickstart/soundings.gpkg
