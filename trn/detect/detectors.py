"""Detectors behind one interface (config group `detector`): `detect(images, truths) -> [detections]`,
detections being DataFrames of x, y, a, b, theta_deg, score in pixels.

- `cnn`: the trained U-Net++ (a checkpoint);
- `hough`: OpenCV's Hough circles, the classical baseline;
- `simulated`: the catalog's own projections plus Gaussian noise, misses and false alarms -- for filter
  and characterization studies where the detector's statistics are the thing being varied.
"""

from __future__ import annotations

import inspect
from collections.abc import Sequence
from functools import partial
from pathlib import Path

import numpy as np
import pandas as pd

from trn.detect.extract import COLUMNS, extract_craters
from trn.detect.hough import hough_craters
from trn.detect.peaks import extract_peaks


def _keywords(fn) -> set[str]:
    return set(inspect.signature(fn).parameters)


#: what each head's extractor takes besides its maps (and center_threshold / rim_threshold, set apart)
EXTRACTION_KEYS = {
    "masks": _keywords(extract_craters) - {"rim_prob", "center_prob", "rim_threshold", "center_threshold"},
    "centernet": _keywords(extract_peaks) - {"heat", "log_radius", "rim", "offset", "center_threshold", "verify"},
}


#: detector.precision of a CNN detector: its float network, its int8 copy (trn.detect.quantize), or a bfloat16
#: copy of its weights (`CraterDetector.use_bf16`)
PRECISIONS = ("fp32", "int8", "bf16")
#: the precision of a config without the key: the detections' caches and the lean calibrations leave it out of
#: their keys, so those made before the key existed still serve
DEFAULT_PRECISION = "fp32"


class CnnDetector:
    """A trained U-Net++ checkpoint of either head: `masks` (rim + center masks -> `extract_craters`) or
    `centernet` (heatmap + log-radius -> `extract_peaks`); `extraction` holds the rest of the settings of
    that head's extractor, checked by name at start-up and against the checkpoint's head when it loads."""

    needs_truth = False
    #: Trace and freeze the network (trn.detect.model.CraterDetector.inference_net): for thousands of
    #: frames of one size (the Monte Carlo's render + detect path turns it on), not for a few images.
    frozen_inference = False

    def __init__(self, checkpoint: str | Path, rim_threshold: float = 0.5, center_threshold: float = 0.5,
                 batch_size: int = 8, extraction: dict | None = None, tta: str = "none",
                 radius_scale: float = 1.0, precision: str = DEFAULT_PRECISION, verifier: dict | None = None,
                 lean: str | Path | None = None):  # fmt: skip
        from trn.detect.model import check_tta  # torch: imported when a CNN detector is configured, not before

        check_tta(tta)
        if precision not in PRECISIONS:
            raise ValueError(f"detector.precision={precision!r}: expected one of {PRECISIONS}")
        # int8: the network's int8 copy saved beside the checkpoint (trn.detect.quantize), on the CPU
        self.precision = precision
        self.checkpoint, self._model = Path(checkpoint), None  # loaded on first use
        self.rim_threshold, self.center_threshold = rim_threshold, center_threshold
        # tta: test-time augmentation (trn.detect.model.CraterDetector.probabilities). radius_scale: reported
        # radii x this -- a labelling convention (e.g. boxes drawn around a crater's outer rim), not geometry.
        self.tta, self.radius_scale = str(tta), checked_radius_scale(radius_scale)
        self.extraction = dict(extraction or {})
        unknown = sorted(set(self.extraction) - set().union(*EXTRACTION_KEYS.values()))
        if unknown:
            raise ValueError(f"detector.extraction: unknown key(s) {unknown}; expected some of "
                             f"{sorted(set().union(*EXTRACTION_KEYS.values()))}")  # fmt: skip
        self.batch_size = batch_size
        # verifier: {path, min_ratio} -- a second look at each peak (trn.detect.verify), loaded with the network
        self.verifier = dict(verifier) if verifier else None
        if self.verifier is not None:
            unknown = sorted(set(self.verifier) - {"path", "min_ratio"})
            if unknown or "path" not in self.verifier:
                raise ValueError(f"detector.verifier: expected keys path and min_ratio, got {sorted(self.verifier)}")
        self._verifier = None
        # lean: the file of this detector's measured centre lean by size and sun (trn.eval.lean.LeanCalibration,
        # `+experiment=fit_lean`). Not applied here: the Monte Carlo subtracts it at its map's sun from the
        # detections the filter is given (trn.sim.setup.lean_correction), after the detections' cache.
        self.lean = None if lean is None else Path(lean)

    @property
    def model(self):
        if self._model is None:
            from trn.detect.model import load_detector

            model = load_detector(self.checkpoint)
            wrong = sorted(set(self.extraction) - EXTRACTION_KEYS[model.head])
            if wrong:
                raise ValueError(f"detector.extraction: key(s) {wrong} do not apply to {self.checkpoint} (head "
                                 f"{model.head!r}, whose extractor takes "
                                 f"{sorted(EXTRACTION_KEYS[model.head])})")  # fmt: skip
            if self.precision == "int8":
                from trn.detect.quantize import load_int8

                model.use_int8(load_int8(model.net, self.checkpoint))
            elif self.precision == "bf16":
                model.use_bf16()
            self._model = model
            self._load_verifier()
        self._model.frozen_inference = bool(self.frozen_inference)
        return self._model

    def _load_verifier(self) -> None:
        if self.verifier is None:
            return
        from trn.detect.verify import load_verifier

        if self._model.head != "centernet":
            raise ValueError(f"detector.verifier: reads a centernet head's maps; {self.checkpoint} has the "
                             f"{self._model.head!r} head")  # fmt: skip
        verifier = load_verifier(self.verifier["path"])
        if self.center_threshold < verifier.candidate_threshold - 1e-9:
            raise ValueError(f"detector.center_threshold={self.center_threshold}: below the candidate threshold "
                             f"{verifier.candidate_threshold} that {self.verifier['path']} was fitted on")  # fmt: skip
        self._verifier = verifier

    @property
    def thresholds(self) -> dict:
        """The extractor's keyword arguments for the loaded checkpoint's head (with its verifier's `verify`)."""
        base = {"center_threshold": self.center_threshold}
        if self.model.head == "masks":
            base["rim_threshold"] = self.rim_threshold
        if self._verifier is not None:
            base["verify"] = partial(self._verifier.keep, min_ratio=float(self.verifier.get("min_ratio", 1.0)))
        return {**base, **self.extraction}

    def detect(self, images: Sequence[np.ndarray], truths=None, keys=None) -> list[pd.DataFrame]:
        out = self.model.detect(list(images), batch_size=self.batch_size, tta=self.tta, **self.thresholds)
        return [scale_radii(d, self.radius_scale) for d in out]


def checked_radius_scale(value) -> float:
    """`detector.radius_scale` as a float, refused unless > 0."""
    if not float(value) > 0:
        raise ValueError(f"detector.radius_scale={value}: expected > 0")
    return float(value)


def scale_radii(det: pd.DataFrame, scale: float) -> pd.DataFrame:
    """Detections with both semi-axes x `scale` (a labelling convention: `detector.radius_scale`)."""
    return det if scale == 1.0 else det.assign(a=det["a"] * scale, b=det["b"] * scale)


class MultiScaleDetector:
    """A detector run on each image at its own scale and enlarged by `zoom`: the enlarged pass reports the
    craters smaller than `split_radius_px` (in the image's pixels) -- which it sees at the sizes the network
    was trained to find best -- and the base pass the rest; duplicates across the split (centres within
    half the smaller radius, radii within 50 %) keep the higher score. An image pyramid of two levels."""

    needs_truth = False

    def __init__(self, detector, zoom: float = 2.0, split_radius_px: float = 10.0, radius_scale: float = 1.0):
        if zoom <= 1.0:
            raise ValueError(f"detector.zoom={zoom}: expected > 1 (the enlarged pass)")
        self.detector, self.zoom, self.split = detector, float(zoom), float(split_radius_px)
        # the reported radii x this, after the split and the duplicate suppression (as CnnDetector's)
        self.radius_scale = checked_radius_scale(radius_scale)

    def detect(self, images: Sequence[np.ndarray], truths=None, keys=None) -> list[pd.DataFrame]:
        import cv2

        z = self.zoom
        base = self.detector.detect(images)
        big = self.detector.detect([cv2.resize(im, None, fx=z, fy=z, interpolation=cv2.INTER_CUBIC) for im in images])
        out = []
        for b, e in zip(base, big, strict=True):
            e = e.assign(x=(e["x"] + 0.5) / z - 0.5, y=(e["y"] + 0.5) / z - 0.5, a=e["a"] / z, b=e["b"] / z)
            parts = [p for p in (e[e["a"] < self.split], b[b["a"] >= self.split]) if len(p)]  # empty: no warning
            both = pd.concat(parts, ignore_index=True) if parts else b.iloc[:0]
            kept = _suppress_duplicates(both.sort_values("score", ascending=False, ignore_index=True))
            out.append(scale_radii(kept, self.radius_scale))
        return out


def _suppress_duplicates(det: pd.DataFrame) -> pd.DataFrame:
    """Greedy, in the given (score) order: drop a detection whose centre lies within half the smaller radius
    of a kept one of similar size (radii within 50 %)."""
    if len(det) < 2:
        return det
    x, y, a = (det[c].to_numpy(float) for c in ("x", "y", "a"))
    keep = np.ones(len(det), bool)
    for i in range(len(det)):
        if not keep[i]:
            continue
        j = np.arange(i + 1, len(det))
        j = j[keep[j]]
        small = np.minimum(a[i], a[j])
        dup = (np.hypot(x[j] - x[i], y[j] - y[i]) < 0.5 * small) & (np.abs(a[j] - a[i]) <= 0.5 * np.maximum(a[i], a[j]))
        keep[j[dup]] = False
    return det[keep].reset_index(drop=True)


class HoughDetector:
    needs_truth = False

    def __init__(self, **params):
        self.params = params

    def detect(self, images: Sequence[np.ndarray], truths=None, keys=None) -> list[pd.DataFrame]:
        return [hough_craters(im, **self.params) for im in images]


def simulate_detections(truth, rng: np.random.Generator, sigma_px: float = 0.4285, miss_rate: float = 0.0,
                        false_alarm_rate: float = 0.0, min_diameter_px: float = 0.0,
                        size: tuple[int, int] = (256, 256), bias_px: tuple[float, float] = (0.0, 0.0),
                        ) -> dict[str, np.ndarray]:  # fmt: skip
    """A detector with known statistics: each true crater (columns x, y, a, b, theta_deg of a DataFrame or
    a dict of arrays) >= the minimum size is seen with probability 1 - miss_rate at its true center + bias
    + N(0, sigma_px) per axis; Poisson(false_alarm_rate x craters) false alarms fall uniformly over the
    image. Other columns (e.g. the catalog row) are kept on true detections and are -1 on false alarms.
    Returns a dict of column arrays (cheap in the filter's loop; `pd.DataFrame(...)` of it for a table)."""
    cols = {k: np.asarray(v) for k, v in truth.items()}
    n = len(cols["x"])
    keep = (2 * cols["a"] >= min_diameter_px) & (rng.uniform(size=n) >= miss_rate)
    m = int(keep.sum())
    det = {k: v[keep] for k, v in cols.items()}
    det["x"] = det["x"] + bias_px[0] + rng.normal(0, sigma_px, m)
    det["y"] = det["y"] + bias_px[1] + rng.normal(0, sigma_px, m)
    det["score"] = np.ones(m)
    n_fa = rng.poisson(false_alarm_rate * n) if false_alarm_rate > 0 else 0
    if n_fa:
        r = rng.uniform(3, 20, n_fa)
        fa = {"x": rng.uniform(0, size[0] - 1, n_fa), "y": rng.uniform(0, size[1] - 1, n_fa), "a": r, "b": r,
              "theta_deg": np.zeros(n_fa), "score": np.full(n_fa, 0.5)}  # fmt: skip
        det = {k: np.concatenate([v, fa[k] if k in fa else np.full(n_fa, -1, v.dtype)]) for k, v in det.items()}
    return det


class SimulatedDetector:
    """`simulate_detections` behind the detector interface: one generator across the images, or -- given
    `keys` (e.g. frame numbers) -- one per image seeded [seed, key], so any subset of images (a shard)
    gets the same detections as in a full run."""

    needs_truth = True

    def __init__(self, sigma_px: float = 0.4285, miss_rate: float = 0.0, false_alarm_rate: float = 0.0,
                 min_diameter_px: float = 0.0, seed: int = 0, width: int = 256, height: int = 256):  # fmt: skip
        self.params = {"sigma_px": float(sigma_px), "miss_rate": float(miss_rate),
                       "false_alarm_rate": float(false_alarm_rate), "min_diameter_px": float(min_diameter_px),
                       "size": (int(width), int(height))}  # fmt: skip
        self.seed, self.rng = int(seed), np.random.default_rng(seed)

    def detect(self, images: Sequence[np.ndarray] | None, truths: Sequence[pd.DataFrame],
               keys: Sequence[int] | None = None) -> list[pd.DataFrame]:  # fmt: skip
        if truths is None:
            raise ValueError("detector=simulated needs the true crater table of each image")
        rngs = [np.random.default_rng([self.seed, int(k)]) for k in keys] if keys is not None else None
        return [pd.DataFrame(simulate_detections(t, rngs[i] if rngs else self.rng, **self.params))[COLUMNS]
                for i, t in enumerate(truths)]  # fmt: skip
