# @package _global_
# Detect craters in your own images: python -m trn.run task=detect detect.input=PATH detect.output=OUT
task:
  _target_: trn.tasks.detect.run
  _partial_: true
  input: ${detect.input}
  output: ${detect.output}
  gsd_m: ${detect.gsd_m}
  model_gsd_m: ${detect.model_gsd_m}
  tile: ${detect.tile}
  overlap: ${detect.overlap}
  merge_px: ${detect.merge_px}
  overlays: ${detect.overlays}

detect:
  input: null          # an image file, a folder or a glob (PNG, JPEG, TIFF/GeoTIFF; 8/16-bit; grey or RGB)
  output: null         # folder for detections.csv (NASA challenge format + score), images.csv, overlays/
  gsd_m: null          # metres per pixel of the input; null: a GeoTIFF's own, else native resolution
  model_gsd_m: 390.625  # the detector's training scale: 100 km / 256 px (camera.footprint_km / camera.width)
  tile: 256            # the network input; larger images are tiled ...
  overlap: 48          # ... with this overlap, duplicates across tile borders merged
  merge_px: 3.0
  overlays: false      # also write overlays/<image>.png
