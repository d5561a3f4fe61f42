# The trained U-Net++ (the shipped checkpoint by default).
_target_: trn.detect.detectors.CnnDetector
checkpoint: ${paths.root_dir}/models/unetpp_cpu/detector.ckpt
rim_threshold: 0.5
center_threshold: 0.5
batch_size: 8
