# The synthetic-Moon detector (detector=cnn, the default until 2026-12-24) run through its int8 network
# (models/unetpp_cpu/detector_int8.pt, trn.detect.quantize; `make quantize` remakes it and compares it with the
# float one): ~1.9x the float network's frames/s on a CPU. mc_5km's detector until 2026-12-24, for its 25,000
# frames; the experiments still on world=synthetic run it.
defaults:
  - cnn
  - _self_

precision: int8
extraction:
  # No rim-only search (craters the rim map shows without a centre detection; detector=cnn keeps it): it was
  # three quarters of the extraction's time (Hough + ring fits, ~15 of ~20 ms a frame on 100 mc_5km frames,
  # 2026-12-17) for 3 % of the detections (104 of 3,443, all >= 10 px). Without it mc_5km's 25,000 frames
  # render + detect at 49.5 frames/s (make mc's time), and its navigation numbers stay within the issue's
  # targets (experiments/mc_5km/README.md).
  rim_only_min_px: null
