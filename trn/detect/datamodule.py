"""The LightningDataModule over a dataset folder: a seeded 10% hold-out for validation (the paper's),
augmentation on the training part only."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd
import pytorch_lightning as pl
from torch.utils.data import DataLoader

from trn.detect.datasets import CraterSegmentationDataset, train_augmentations


def holdout_split(n: int, val_fraction: float = 0.1, seed: int = 0) -> tuple[np.ndarray, np.ndarray]:
    """Row indices (train, validation) of a seeded hold-out of n frames; at least one validation frame."""
    order = np.random.default_rng(seed).permutation(n)
    n_val = max(1, int(round(val_fraction * n)))
    return order[n_val:], order[:n_val]


class CraterDataModule(pl.LightningDataModule):
    def __init__(self, folder: str | Path, val_fraction: float = 0.1, batch_size: int = 8, crop: int | None = None,
                 num_workers: int = 0, seed: int = 0, center_target: str = "disk"):  # fmt: skip
        super().__init__()
        self.folder, self.val_fraction, self.batch_size = Path(folder), val_fraction, batch_size
        self.crop, self.num_workers, self.seed = crop, num_workers, seed
        self.center_target = center_target

    def setup(self, stage: str | None = None) -> None:
        n = len(pd.read_parquet(self.folder / "frames.parquet"))
        train_rows, val_rows = holdout_split(n, self.val_fraction, self.seed)
        t = self.center_target
        self.train_set = CraterSegmentationDataset(self.folder, train_rows, train_augmentations(self.crop), t)
        self.val_set = CraterSegmentationDataset(self.folder, val_rows, center_target=t)

    def train_dataloader(self) -> DataLoader:
        return DataLoader(self.train_set, batch_size=self.batch_size, shuffle=True, num_workers=self.num_workers,
                          drop_last=len(self.train_set) > self.batch_size)  # fmt: skip

    def val_dataloader(self) -> DataLoader:
        return DataLoader(self.val_set, batch_size=self.batch_size, num_workers=self.num_workers)
