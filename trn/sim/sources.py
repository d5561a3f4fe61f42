"""Measurement sources: what the navigation camera reports at each frame of the truth trajectory.

Images depend only on the truth, so a source computes what it can once per truth (a Monte Carlo
realization: `trn.sim.truths`) -- the true craters in view of every frame (`simulated`), or the rendered
frames' CNN detections (`cnn`, cached on disk) -- and each trial on that truth draws its own noise.

One protocol: `kind` (`needs_images`: the frames must be rendered and detected first), one set-up call
`prepare(truth, detections)`, then `detections(k, rng)` per trial and `true_detections(k)` for the bound.
"""

from __future__ import annotations

import numpy as np
import pandas as pd

from trn.data.catalog.index import CraterIndex
from trn.detect.detectors import simulate_detections
from trn.geo.cameras import Camera, nadir_pose
from trn.nav.navigator import Frame


def truth_in_view(index: CraterIndex, camera: Camera, r: np.ndarray, poses: list | None = None
                  ) -> list[dict[str, np.ndarray]]:  # fmt: skip
    """Per frame: the catalog craters the camera sees from the true position (nadir, north up; or the true
    `poses`, e.g. with a pointing error), as a detection-like table (dict of arrays): catalog_row, x, y, a,
    b, theta_deg."""
    out = []
    for k, rk in enumerate(r):
        seen = index.seen_craters(camera, poses[k] if poses is not None else nadir_pose(rk))
        out.append({**seen, "b": seen["a"], "theta_deg": np.zeros(len(seen["a"]))})
    return out


class SimulatedSource:
    """Truth projections + N(0, sigma_px) per axis, misses and false alarms (config `measurement=simulated`).

    Faults for robustness studies: a constant `bias_px` (x, y), `dropouts` (runs of frames [start, length]
    with no detections), and `wrong_match_rate` (that fraction of true detections is given the position of
    another catalog crater's projection shifted into the image: a planted wrong association)."""

    kind = "simulated"
    needs_images = False

    def __init__(self, sigma_px: float = 0.4285, miss_rate: float = 0.0, false_alarm_rate: float = 0.0,
                 min_diameter_px: float = 10.0, bias_px: tuple[float, float] = (0.0, 0.0),
                 dropouts: list | None = None, wrong_match_rate: float = 0.0, width: int = 256,
                 height: int = 256):  # fmt: skip
        self.sigma_px, self.miss, self.fa = float(sigma_px), float(miss_rate), float(false_alarm_rate)
        self.min_diameter_px, self.bias = float(min_diameter_px), (float(bias_px[0]), float(bias_px[1]))
        self.dropouts = [(int(s), int(n)) for s, n in (dropouts or [])]
        self.wrong = float(wrong_match_rate)
        self.size = (int(width), int(height))
        self.truth: list[dict] = []

    def prepare(self, truth: list[dict], detections: list[pd.DataFrame] | None = None) -> None:
        """`truth`: the craters in view per frame (`truth_in_view`); the detections are drawn from it."""
        self.truth = truth

    def dropped(self, k: int) -> bool:
        return any(s <= k < s + n for s, n in self.dropouts)

    @property
    def detection_probability(self) -> float:
        return 1.0 - self.miss

    def detections(self, k: int, rng: np.random.Generator) -> dict[str, np.ndarray]:
        det = simulate_detections(self.truth[k], rng, self.sigma_px, self.miss, self.fa, self.min_diameter_px,
                                  self.size, self.bias)  # fmt: skip
        if self.dropped(k):
            return {c: v[:0] for c, v in det.items()}
        if self.wrong > 0 and len(det["x"]) > 2:
            real = np.flatnonzero(det["catalog_row"] >= 0)
            planted = real[rng.uniform(size=len(real)) < self.wrong]
            if len(planted):  # move each to a point 6-20 px away: a detection that matches the wrong place
                ang = rng.uniform(0, 2 * np.pi, len(planted))
                dist = rng.uniform(6, 20, len(planted))
                det["x"][planted] += dist * np.cos(ang)
                det["y"][planted] += dist * np.sin(ang)
                det["catalog_row"][planted] = -2  # wrong by construction
        return det

    def true_detections(self, k: int) -> dict[str, np.ndarray]:
        """The noise-free detections (for the Cramer-Rao bound)."""
        t = self.truth[k]
        keep = 2 * t["a"] >= self.min_diameter_px
        return {c: v[keep] for c, v in t.items()}


class CnnSource:
    """The trained detector on a truth's rendered frames: detections computed once per truth (cached) and
    identical in every trial that flies that truth. `sigma_px` is the detector's characterised noise, used only for the
    Cramer-Rao bound; `catalog_row` of each detection is the true crater within `truth_tol_px` (or -1).
    `min_diameter_px`: the smallest crater (apparent diameter, px) the filter predicts -- the bound and the fit
    of the detector's errors (`fit_gate_px`: the matches within it) count no smaller, since the detector's finds
    below it are never matched. `fit_on`: "fixes" fits the errors of the pairs the matcher takes at the true
    state (the measurements the filter is given), "detections" those of every detected crater."""

    kind = "cnn"
    needs_images = True

    def __init__(self, sigma_px: float = 0.4285, truth_tol_px: float = 2.0, min_diameter_px: float = 10.0,
                 fit_gate_px: float = 2.0, fit_on: str = "fixes"):  # fmt: skip
        self.sigma_px, self.truth_tol_px = float(sigma_px), float(truth_tol_px)
        self.min_diameter_px, self.fit_gate_px = float(min_diameter_px), float(fit_gate_px)
        if fit_on not in ("fixes", "detections"):
            raise ValueError(f"measurement.fit_on={fit_on!r}: expected 'fixes' (the pairs the matcher takes at the "
                             "truth) or 'detections' (every detected crater)")  # fmt: skip
        self.fit_on = fit_on
        self.frames: list[dict] = []
        self.truth: list[dict] = []

    def prepare(self, truth: list[dict], detections: list[dict] | None = None) -> None:
        """The true craters in view per frame (with `catalog_row`) and the detector's detections per frame
        (dicts of arrays, as `render_and_detect` gives them); labels each detection with the true crater it
        found."""
        if detections is None:
            raise ValueError("measurement=cnn needs the detector's detections of the rendered frames")
        self.truth, self.frames = truth, []
        for det, tru in zip(detections, truth, strict=True):
            det = {c: np.asarray(v) for c, v in det.items()}
            row = np.full(len(det["x"]), -1, np.int64)
            if len(row) and len(tru["x"]):
                d = np.hypot(det["x"][:, None] - tru["x"][None], det["y"][:, None] - tru["y"][None])
                j = d.argmin(axis=1)
                ok = d[np.arange(len(row)), j] <= self.truth_tol_px
                row[ok] = tru["catalog_row"][j[ok]]
            det["catalog_row"] = row
            self.frames.append(det)

    def detections(self, k: int, rng: np.random.Generator) -> dict[str, np.ndarray]:
        return self.frames[k]

    def true_detections(self, k: int) -> dict[str, np.ndarray]:
        """The true craters the detector found (at their exact positions) that the filter can use (2a >=
        min_diameter_px), for the Cramer-Rao bound."""
        t = self.truth[k]
        keep = np.isin(t["catalog_row"], self.frames[k]["catalog_row"]) & (2 * t["a"] >= self.min_diameter_px)
        return {c: v[keep] for c, v in t.items()}


def frame_at(source, k: int, rng: np.random.Generator, C: np.ndarray, altitude_m: float,
             altimeter_sigma_m: float | None) -> Frame:  # fmt: skip
    alt = None if not altimeter_sigma_m else altitude_m + rng.normal(0.0, altimeter_sigma_m)
    return Frame(detections=source.detections(k, rng), C=C, altitude_m=alt)
