# @package _global_
# The real Moon: the LROC WAC global morphologic mosaic and the Robbins (2018) catalog.
#   world=wac map.path=/data/Lunar_LRO_LROC-WAC_Mosaic_global_100m_June2013.tif \
#             catalog.path=/data/lunar_crater_database_robbins_2018.csv
defaults:
  - override /map: geotiff
  - override /catalog: robbins2018

world:
  name: wac
