"""Writers: GeoTIFF rasters, point clouds, coverage footprints."""
