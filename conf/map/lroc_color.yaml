# The shipped LROC colour mosaic (NASA SVS, 4096x2048, 2.67 km/px) as a grey GeoTIFF: real
# large-scale albedo, too coarse for crater shading. Stands in until a world or the WAC mosaic is set.
_target_: trn.data.map_sources.lroc_color_map
jpeg: ${paths.data_dir}/albedo/moon-lroc-4k.jpg
cache_dir: ${paths.cache_dir}
