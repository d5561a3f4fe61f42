# @package _global_
# Check that every library trn's stages need imports: `python -m trn.run +experiment=env_check`.
defaults:
  - override /task: info

name: env_check
task:
  require: [torch, torchvision, pytorch_lightning, segmentation_models_pytorch, albumentations, cv2, rasterio,
            pyproj, scipy, pandas, pyarrow, matplotlib, mlflow]
