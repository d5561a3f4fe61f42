"""Detectors behind one interface (config group `detector`): `detect(images, truths) -> [detections]`,
detections being DataFrames of x, y, a, b, theta_deg, score in pixels.

- `cnn`: the trained U-Net++ (a checkpoint);
- `hough`: OpenCV's Hough circles, the classical baseline;
- `simulated`: the catalog's own projections plus Gaussian noise, misses and false alarms -- for filter
  and characterization studies where the detector's statistics are the thing being varied.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import numpy as np
import pandas as pd

from trn.detect.extract import COLUMNS


class CnnDetector:
    needs_truth = False

    def __init__(self, checkpoint: str | Path, rim_threshold: float = 0.5, center_threshold: float = 0.5,
                 batch_size: int = 8):  # fmt: skip
        self.checkpoint, self._model = Path(checkpoint), None  # loaded on first use
        self.thresholds = {"rim_threshold": rim_threshold, "center_threshold": center_threshold}
        self.batch_size = batch_size

    @property
    def model(self):
        if self._model is None:
            from trn.detect.model import load_detector

            self._model = load_detector(self.checkpoint)
        return self._model

    def detect(self, images: Sequence[np.ndarray], truths=None) -> list[pd.DataFrame]:
        return self.model.detect(list(images), batch_size=self.batch_size, **self.thresholds)


class HoughDetector:
    needs_truth = False

    def __init__(self, **params):
        self.params = params

    def detect(self, images: Sequence[np.ndarray], truths=None) -> list[pd.DataFrame]:
        from trn.eval.hough import hough_craters

        return [hough_craters(im, **self.params) for im in images]


class SimulatedDetector:
    """Truth + N(0, sigma_px) per axis; each crater missed with miss_rate; false alarms at
    false_alarm_rate per true crater, uniform over the image."""

    needs_truth = True

    def __init__(self, sigma_px: float = 0.4285, miss_rate: float = 0.0, false_alarm_rate: float = 0.0,
                 min_diameter_px: float = 0.0, seed: int = 0, width: int = 256, height: int = 256):  # fmt: skip
        self.sigma, self.miss, self.fa = float(sigma_px), float(miss_rate), float(false_alarm_rate)
        self.min_diameter_px, self.size = float(min_diameter_px), (int(width), int(height))
        self.rng = np.random.default_rng(seed)

    def detect(self, images: Sequence[np.ndarray] | None, truths: Sequence[pd.DataFrame]) -> list[pd.DataFrame]:
        if truths is None:
            raise ValueError("detector=simulated needs the true crater table of each image")
        out = []
        for truth in truths:
            t = truth[2 * truth["a"] >= self.min_diameter_px]
            t = t[self.rng.uniform(size=len(t)) >= self.miss]
            det = pd.DataFrame({"x": t["x"].to_numpy() + self.rng.normal(0, self.sigma, len(t)),
                                "y": t["y"].to_numpy() + self.rng.normal(0, self.sigma, len(t)),
                                "a": t["a"].to_numpy(), "b": t["b"].to_numpy(),
                                "theta_deg": t["theta_deg"].to_numpy(), "score": 1.0})  # fmt: skip
            n_fa = self.rng.poisson(self.fa * len(truth))
            if n_fa:
                r = self.rng.uniform(3, 20, n_fa)
                fa = pd.DataFrame({"x": self.rng.uniform(0, self.size[0] - 1, n_fa),
                                   "y": self.rng.uniform(0, self.size[1] - 1, n_fa), "a": r, "b": r,
                                   "theta_deg": 0.0, "score": 0.5})  # fmt: skip
                det = pd.concat([det, fa], ignore_index=True)
            out.append(det[COLUMNS])
        return out
