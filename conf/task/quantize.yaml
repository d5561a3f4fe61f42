# The configured CNN detector's int8 network, calibrated on training places and written beside its
# checkpoint (detector_int8.pt), checked against the float network on held-out places:
#   python -m trn.run task=quantize            (make quantize)
_target_: trn.tasks.quantize.run
_partial_: true
n_calibration: 64  # frames (the detector's first training places) that set the activations' int8 ranges
n_check: 64        # held-out test places on which int8 and fp32 are compared
output: null       # null: detector_int8.pt beside detector.checkpoint
publish_dir: null  # also write summary.csv here (the experiment's folder; +experiment=quantize sets it)
publish: null      # null: only the experiment's canonical run publishes | true | false
