# A nadir perspective camera; apparent scale carries altitude. Default: 100 km seen from 100 km
# (fov = 2 atan(50/100) = 53.13 deg). Give fov_deg or focal_px.
_target_: trn.geo.cameras.PinholeCamera
width: 256
height: 256
fov_deg: 53.130102354
focal_px: null
