# The real catalogs shipped in data/catalogs: Povilaitis et al. 2018 (LROC, 5-20 km, +-60 deg) and
# Head et al. 2010 (LOLA, >= 20 km, global); ~24,500 craters.
_target_: trn.data.catalog.read_lroc_head
lroc_path: ${paths.data_dir}/catalogs/LROCCraters.csv
head_path: ${paths.data_dir}/catalogs/HeadCraters.csv
min_diameter_km: 0.0
