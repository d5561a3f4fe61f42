# The shipped detector (detector=cnn) run through its int8 network (models/unetpp_cpu/detector_int8.pt,
# trn.detect.quantize; `make quantize` remakes it and compares it with the float one): ~1.9x the float
# network's frames/s on a CPU. mc_5km uses it for its 25,000 frames.
defaults:
  - cnn
  - _self_

precision: int8
