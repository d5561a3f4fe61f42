# The paper's camera: a 256x256 orthographic patch spanning 100 km, north up, centered on the
# sub-spacecraft point. Pixel positions depend only on the direction of r (altitude unobservable).
_target_: trn.geo.cameras.OrthoCamera
width: 256
height: 256
footprint_km: 100.0
