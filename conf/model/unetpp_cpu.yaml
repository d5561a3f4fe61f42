# The CPU default: U-Net++ with a MobileNetV3-small encoder and slim decoder (1.45 M parameters),
# ~24-39 img/s training on 2 cores (see ../shared DESIGN notes); from scratch (no download needed).
_target_: trn.detect.model.CraterDetector
encoder: tu-mobilenetv3_small_100
decoder_channels: [64, 32, 16, 8, 8]
encoder_weights: null
allow_download: false
lr: 1.0e-3
bce_weight: 1.0
dice_weight: 1.0
cosine: true
