"""Dataset folders (see ``trn.data.dataset_folder``) as torch datasets of dict samples."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import albumentations as A
import cv2
import numpy as np
import pandas as pd
import torch
from torch.utils.data import Dataset

from trn.detect.network import IMAGENET_MEAN, IMAGENET_STD


def train_augmentations(crop: int | None = None) -> A.Compose:
    """The paper's: flips, 90-degree rotations, CLAHE, gamma or brightness/contrast, Gaussian noise;
    applied to image and masks together (geometry) or to the image alone (photometry)."""
    steps = [
        A.HorizontalFlip(p=0.5),
        A.VerticalFlip(p=0.5),
        A.RandomRotate90(p=0.5),
        A.CLAHE(p=0.2),
        A.OneOf([A.RandomGamma(p=1.0), A.RandomBrightnessContrast(p=1.0)], p=0.5),
        A.GaussNoise(std_range=(0.01, 0.04), p=0.3),
    ]
    if crop:
        steps.insert(0, A.RandomCrop(crop, crop))
    return A.Compose(steps)


def to_tensors(image: np.ndarray, mask: np.ndarray | None = None) -> dict[str, torch.Tensor]:
    """Grey uint8 (H, W) -> ImageNet-normalised (3, H, W); mask uint8 (H, W, 2) -> float (2, H, W)."""
    grey = image.astype(np.float32) / 255.0
    rgb = np.stack([(grey - m) / s for m, s in zip(IMAGENET_MEAN, IMAGENET_STD, strict=True)])
    out = {"image": torch.from_numpy(rgb)}
    if mask is not None:
        out["mask"] = torch.from_numpy(np.ascontiguousarray(mask.transpose(2, 0, 1)).astype(np.float32) / 255.0)
    return out


class CraterSegmentationDataset(Dataset):
    """Samples {image, mask, frame} from a dataset folder; rows picks a subset of frames.parquet."""

    def __init__(self, folder: str | Path, rows: Sequence[int] | None = None, transform: A.Compose | None = None):
        self.folder = Path(folder)
        frames = pd.read_parquet(self.folder / "frames.parquet")
        self.frames = frames if rows is None else frames.iloc[list(rows)].reset_index(drop=True)
        self.transform = transform

    def __len__(self) -> int:
        return len(self.frames)

    def __getitem__(self, i: int) -> dict:
        row = self.frames.iloc[i]
        image = cv2.imread(str(self.folder / row["image"]), cv2.IMREAD_GRAYSCALE)
        bgr = cv2.imread(str(self.folder / row["mask"]), cv2.IMREAD_COLOR)
        if image is None or bgr is None:
            raise FileNotFoundError(f"{self.folder}: unreadable image or mask for frame {row['frame']}")
        mask = np.stack([bgr[..., 2], bgr[..., 1]], axis=-1)  # rim in R, center in G
        if self.transform is not None:
            aug = self.transform(image=image, mask=mask)
            image, mask = aug["image"], aug["mask"]
        return {**to_tensors(image, mask), "frame": int(row["frame"])}
