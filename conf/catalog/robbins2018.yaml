# Robbins (2018) lunar crater database, 1.3 M craters >= 1-2 km:
#   catalog=robbins2018 catalog.path=/data/lunar_crater_database_robbins_2018.csv
# Parsed once, then cached as parquet under outputs/cache/catalogs.
_target_: trn.data.catalog.read_robbins
path: ???
cache_dir: ${paths.cache_dir}
min_diameter_km: 0.0
