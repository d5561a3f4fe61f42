# The world's DEM shaded per patch for any sun direction (dem+sun): sweep illumination with
#   map=world_dem_sun map.sun_azimuth_deg=45 map.sun_elevation_deg=5
_target_: trn.world.world_dem_sun
world: ${world}
sun_azimuth_deg: 90.0
sun_elevation_deg: 20.0
lunar_lambert_L: 0.7
margin_px: 64
