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


def gaussian_heatmap(shape: tuple[int, int], craters: pd.DataFrame, scale: float = 0.15, min_sigma: float = 1.5,
                     ) -> np.ndarray:  # fmt: skip
    """The NASA-challenge variant's center target: a Gaussian per crater (sigma = scale x its pixel radius,
    at least min_sigma px), peak 1 at the sub-pixel center, the maximum where craters overlap; uint8."""
    H, W = shape
    heat = np.zeros(shape, np.float32)
    for r in craters.itertuples():
        s = max(min_sigma, scale * float(r.a))
        x0, x1 = max(0, int(r.x - 4 * s)), min(W, int(r.x + 4 * s) + 2)
        y0, y1 = max(0, int(r.y - 4 * s)), min(H, int(r.y + 4 * s) + 2)
        if x0 >= x1 or y0 >= y1:
            continue
        v, u = np.mgrid[y0:y1, x0:x1]
        g = np.exp(-((u - r.x) ** 2 + (v - r.y) ** 2) / (2 * s * s))
        heat[y0:y1, x0:x1] = np.maximum(heat[y0:y1, x0:x1], g)
    return np.rint(heat * 255).astype(np.uint8)


class CraterSegmentationDataset(Dataset):
    """Samples {image, mask, frame} from a dataset folder; rows picks a subset of frames.parquet.
    `center_target="heatmap"` replaces the center disk with `gaussian_heatmap` (the challenge variant)."""

    def __init__(self, folder: str | Path, rows: Sequence[int] | None = None, transform: A.Compose | None = None,
                 center_target: str = "disk"):  # fmt: skip
        if center_target not in ("disk", "heatmap"):
            raise ValueError(f"center_target={center_target!r}: expected 'disk' or 'heatmap'")
        self.folder = Path(folder)
        frames = pd.read_parquet(self.folder / "frames.parquet")
        self.frames = frames if rows is None else frames.iloc[list(rows)].reset_index(drop=True)
        self.transform = transform
        self.center_target = center_target
        if center_target == "heatmap":
            craters = pd.read_parquet(self.folder / "craters.parquet")
            if "labelled" in craters:  # the craters the masks draw (degradation-aware labels)
                craters = craters[craters["labelled"]]
            self.craters = {int(f): g for f, g in craters.groupby("frame")}

    def __len__(self) -> int:
        return len(self.frames)

    def __getitem__(self, i: int) -> dict:
        row = self.frames.iloc[i]
        image = cv2.imread(str(self.folder / row["image"]), cv2.IMREAD_GRAYSCALE)
        bgr = cv2.imread(str(self.folder / row["mask"]), cv2.IMREAD_COLOR)
        if image is None or bgr is None:
            raise FileNotFoundError(f"{self.folder}: unreadable image or mask for frame {row['frame']}")
        center = bgr[..., 1]  # rim in R, center in G
        if self.center_target == "heatmap":
            center = gaussian_heatmap(
                center.shape, self.craters.get(int(row["frame"]), pd.DataFrame(columns=["x", "y", "a"]))
            )
        mask = np.stack([bgr[..., 2], center], axis=-1)
        if self.transform is not None:
            aug = self.transform(image=image, mask=mask)
            image, mask = aug["image"], aug["mask"]
        return {**to_tensors(image, mask), "frame": int(row["frame"])}
