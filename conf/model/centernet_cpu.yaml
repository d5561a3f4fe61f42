# The real-image CPU detector: the U-Net++ of unetpp_cpu (MobileNetV3-small encoder, slim decoder, ~30 img/s on
# 2 cores) with the centernet head: rim mask, Gaussian centre heatmap (CenterNet focal loss), log-radius.
# Trained on domain-randomised scenes: +experiment=train_detector_real.
_target_: trn.detect.model.CraterDetector
encoder: tu-mobilenetv3_small_100
decoder_channels: [64, 32, 16, 8, 8]
encoder_weights: null
allow_download: false
lr: 1.0e-3
cosine: false
head: centernet
heat_loss: bce_dice
# Two more outputs: the offset (dx, dy, pixels) from each pixel of a crater's heat peak to its centre, read
# around each peak as a heat-weighted vote (trn.detect.peaks.offset_vote): a broad peak is a loose centre.
center_offset: false
offset_weight: 0.5   # the offset's L1 (px) in the loss
head_lr_scale: 1.0   # the output convolution's learning rate over the trunk's
