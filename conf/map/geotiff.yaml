# Any global lunar GeoTIFF in a Moon CRS, e.g. the LROC WAC morphologic mosaic:
#   map=geotiff map.path=/data/Lunar_LRO_LROC-WAC_Mosaic_global_100m_June2013.tif
_target_: trn.data.maps.GeoTiffMap
path: ???
band: 1
