# The paper's detector: U-Net++ with a ResNet50 encoder on ImageNet weights, Adam lr 1e-4, for a GPU
# (trainer=gpu, 180 epochs). The weights must already be in the local caches: trn does not download.
_target_: trn.detect.model.CraterDetector
encoder: resnet50
decoder_channels: [256, 128, 64, 32, 16]
encoder_weights: imagenet
allow_download: false
lr: 1.0e-4
bce_weight: 1.0
dice_weight: 1.0
cosine: false
