# The shipped detector (detector=cnn) run through its int8 network (models/unetpp_cpu/detector_int8.pt,
# trn.detect.quantize; `make quantize` remakes it and compares it with the float one): ~1.9x the float
# network's frames/s on a CPU. mc_5km's detector, for its 25,000 frames.
defaults:
  - cnn
  - _self_

precision: int8
extraction:
  # Rim-only circles up to 64 px radius (50 km craters, half a patch), not 128: the Hough's cost grows with
  # the largest radius (3-4 ms of ~26 ms a frame); on 100 mc_5km frames 1 of 1,023 circles was larger and
  # none was kept, and 13 of 3,441 detections moved (the accumulator differs).
  rim_only_max_px: 64
