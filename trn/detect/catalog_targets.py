"""The centernet head's targets drawn from a dataset folder's catalog labels, and a data module that mixes
them with a scene bank (`task.data_source=scenes+dataset`).

Why: a detector trained on the domain-randomised scenes alone finds real craters but centres the synthetic
Moon's worse than the one trained on it (experiments/eval_detector_real: 0.44 px centre std, 71 % of its false
alarms a catalog crater found more than 2 px off). The world's `train` patches -- terrain outside the held-out
band, labelled from the catalog the navigation matches against -- teach that convention beside the scenes.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import cv2
import numpy as np
import pandas as pd
import pytorch_lightning as pl
import torch
from torch.utils.data import ConcatDataset, DataLoader, Dataset

from trn.detect.datamodule import holdout_split
from trn.detect.scenes import SceneDataModule, centernet_sample, scene_targets


class CatalogTargetsDataset(Dataset):
    """Samples {image (3, H, W), mask (6, H, W): rim, heat, logr, weight, dx, dy} from a dataset folder: its images
    as rendered, targets by `scene_targets` from its crater table (radius: the ellipse's semi-major axis a).
    A crater is a target from `min_relief` of a fresh crater's relief (the labels' rule, `data.labels`); from
    half that up to it the loss ignores it, like the scenes' ambiguous craters. Random flips when training."""

    def __init__(self, folder: str | Path, rows: Sequence[int] | None = None, min_relief: float = 0.2,
                 augment: bool = False, seed: int = 0, targets: dict | None = None):  # fmt: skip
        self.folder = Path(folder)
        frames_file, craters_file = self.folder / "frames.parquet", self.folder / "craters.parquet"
        for f in (frames_file, craters_file):
            if not f.is_file():
                raise FileNotFoundError(f"{f}: not a dataset folder (expected frames.parquet and craters.parquet)")
        frames = pd.read_parquet(frames_file)
        self.frames = frames if rows is None else frames.iloc[list(rows)].reset_index(drop=True)
        craters = pd.read_parquet(craters_file)
        missing = sorted({"frame", "x", "y", "a", "relief"} - set(craters.columns))
        if missing:
            raise ValueError(f"{craters_file}: missing column(s) {missing}")
        table = craters[["frame", "x", "y", "a", "relief"]].rename(columns={"a": "r"})
        # a crater of unknown relief (no DEM under it) is taken as seen: the labels draw it
        table = table.assign(relief=table["relief"].fillna(1.0))
        self.craters = {int(f): g for f, g in table.groupby("frame")}
        self.min_relief, self.augment, self.seed = float(min_relief), augment, seed
        self.targets = dict(targets or {})

    def __len__(self) -> int:
        return len(self.frames)

    def __getitem__(self, i: int) -> dict:
        row = self.frames.iloc[i]
        image = cv2.imread(str(self.folder / row["image"]), cv2.IMREAD_GRAYSCALE)
        if image is None:
            raise FileNotFoundError(f"{self.folder / row['image']}: unreadable image (frame {row['frame']})")
        craters = self.craters.get(int(row["frame"]), pd.DataFrame(columns=["x", "y", "r", "relief"]))
        t = scene_targets(craters, image.shape, self.min_relief, 0.5 * self.min_relief, **self.targets)
        rng = np.random.default_rng([self.seed, i, torch.randint(0, 2**31 - 1, ()).item()]) if self.augment else None
        return centernet_sample(image, t, rng)


class MixedDataModule(pl.LightningDataModule):
    """A scene bank's data module with a dataset folder's patches added to both of its parts: the folder's
    seeded `val_fraction` hold-out joins the scenes' validation set, the rest their training set -- or, with
    `max_patches`, that many of the rest (a seeded choice): how much of each epoch the world's patches weigh
    against the scenes (a fine-tune that keeps what the scenes taught needs fewer)."""

    def __init__(self, scenes: SceneDataModule, folder: str | Path, val_fraction: float = 0.05,
                 min_relief: float = 0.2, seed: int = 0, max_patches: int | None = None):  # fmt: skip
        super().__init__()
        if max_patches is not None and int(max_patches) < 1:
            raise ValueError(f"task.dataset_patches={max_patches}: expected >= 1 (null: every patch)")
        self.scenes, self.folder, self.val_fraction = scenes, Path(folder), val_fraction
        self.min_relief, self.seed = min_relief, seed
        self.max_patches = None if max_patches is None else int(max_patches)

    def setup(self, stage: str | None = None) -> None:
        self.scenes.setup(stage)
        targets = self.scenes.relief.get("targets")
        n = len(pd.read_parquet(self.folder / "frames.parquet"))
        train_rows, val_rows = holdout_split(n, self.val_fraction, self.seed)
        train_rows = train_rows[: self.max_patches]  # holdout_split's rows are already in a seeded random order
        patches = CatalogTargetsDataset(self.folder, train_rows, self.min_relief, augment=True, seed=self.seed,
                                        targets=targets)  # fmt: skip
        held = CatalogTargetsDataset(self.folder, val_rows, self.min_relief, targets=targets)
        self.train_set = ConcatDataset([self.scenes.train_set, patches])
        self.val_set = ConcatDataset([self.scenes.val_set, held])

    def train_dataloader(self) -> DataLoader:
        n = self.scenes.num_workers
        return DataLoader(self.train_set, batch_size=self.scenes.batch_size, shuffle=True, drop_last=True,
                          num_workers=n, persistent_workers=n > 0)  # fmt: skip

    def val_dataloader(self) -> DataLoader:
        return DataLoader(self.val_set, batch_size=self.scenes.batch_size, num_workers=0)
