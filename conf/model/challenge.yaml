# The NASA Crater Detection Challenge variant: rim edge target + Gaussian center heatmap, BCE + Smooth L1,
# AdamW (lr 1e-4, wd 1e-5), ReduceLROnPlateau; with +experiment=train_challenge: early stopping (patience
# 15), mixed precision on a GPU, 512x512 input. ResNet50 encoder as the paper's.
_target_: trn.detect.model.CraterDetector
encoder: resnet50
decoder_channels: [256, 128, 64, 32, 16]
encoder_weights: null     # from scratch offline; model.encoder_weights=imagenet where the weights are cached
allow_download: false
lr: 1.0e-4
bce_weight: 1.0
dice_weight: 1.0        # weight of the (x10) Smooth L1 heatmap term
cosine: false
center_target: heatmap
center_loss: smooth_l1
optimizer: adamw
weight_decay: 1.0e-5
scheduler: plateau
plateau_patience: 5
