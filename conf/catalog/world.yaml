# The world's crater catalog (real + production-function craters), read through the Robbins loader.
_target_: trn.world.world_catalog
world: ${world}
cache_dir: ${paths.cache_dir}
min_diameter_km: 0.0
