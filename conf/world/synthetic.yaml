# @package _global_
# The synthetic Moon as first drawn (the default world until 2026-12-24; world=moonlike now): 78 px/deg (389 m/px at the equator, finer than the
# 390.6 m patch pixel), built tile by tile on first use and cached under outputs/cache/worlds/.
defaults:
  - override /map: world_shaded
  - override /catalog: world

world:
  _target_: trn.world.World
  name: synthetic
  seed: 0
  pixels_per_degree: 78
  tile_deg: 10
  inputs:  # real lunar data shipped in data/ (see data/README.md)
    dem: ${paths.data_dir}/dem/lola_moon_dem_1024x512.tif
    dem_scale: 0.5  # DN x 0.5 = metres
    albedo: ${paths.data_dir}/albedo/moon-lroc-4k.jpg
    lroc: ${paths.data_dir}/catalogs/LROCCraters.csv
    head: ${paths.data_dir}/catalogs/HeadCraters.csv
  small_craters:  # Neukum et al. 2001 production function, scaled to N(>=1 km) per km^2
    min_diameter_km: 2.0
    n1_highland: 0.035
    n1_mare: 0.008
  morphology:
    transition_km: 15.0  # simple -> complex
    max_draw_diameter_km: 300.0  # larger basins come from the LOLA DEM itself
  roughness:
    relief_amplitude_m: 400.0  # 5-200 km fractal relief
    amplitude_m: 120.0  # 0.8-4 km roughness (x0.25 on maria, x1 on highlands)
    hurst: 0.8
    shortest_km: 0.8
  sun:  # of the WAC-like mosaic: due east or west (exact cast shadows); map=world_dem_sun for any other
    azimuth_deg: 90.0
    elevation_deg: 20.0
  photometry:
    lunar_lambert_L: 0.7
    fresh_ejecta_brightening: 0.35
  # Which drawn craters the catalog lists (the filter's catalog and the scores' truth; the tiles, and so the
  # detections, are the same for any listing): those with at most this share of their rim inside younger drawn
  # craters (trn.world.catalog.rim_erased_fraction; experiments/world/README.md) -- a catalog lists what a mapper
  # can trace today, and the world's younger craters erase the older terrain inside their rims. null: every
  # drawn crater (the default until 2026-12-18).
  listing:
    max_rim_erased: 0.5
  cache_dir: ${paths.cache_dir}/worlds
  n_jobs: -1
