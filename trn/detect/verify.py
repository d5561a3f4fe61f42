"""A second look at each heat peak: a small classifier that reads the network's maps around a candidate (its
heat, its radius, the rim probabilities along circles about it) and says whether it is a crater worth reporting.

The centre heatmap alone keeps or drops a peak by its height. On the default world that misses most 10-20 px
craters (their peaks reach ~0.2, under the 0.35 threshold) and keeps large false circles whose heat is high but
whose rim is not there (experiments/eval_detector). The rim head already says where rims are: a candidate whose
circle is ringed by rim probability is a crater whatever its heat, and one with no ring is not. A classifier on
such features, over the peaks above a low candidate threshold, is the classical two-stage detector (a proposal,
then a verifier on it: e.g. Viola & Jones 2001's cascade; for craters, Urbach & Stepinski 2009's candidate
classification), here on the CNN's own maps. It is fitted on labelled synthetic frames (`task=fit_verifier`),
never on the scored band nor on real images.

The classes are a candidate's match among the catalog craters: `false` (none within the match distance),
`small` (a crater below `min_diameter_px`) and `useful` (one at least that large). A candidate is kept when
p(useful) / p(false) >= min_ratio: a small crater counts for nothing either way, so the cut is between the
craters a user scores and navigates by and the peaks that are no crater at all."""

from __future__ import annotations

from pathlib import Path

import cv2
import numpy as np
import pandas as pd
import torch

#: the features `candidate_features` computes, in its column order
RING_SCALES = (0.5, 0.7, 0.85, 1.0, 1.15, 1.3, 1.6)
FEATURES = ("log_heat", "log_radius", *(f"ring_{s}" for s in RING_SCALES), "cover_0.2", "cover_0.4",
            "weakest_arc", "sharpness", "radius_spread", "rim_at_centre", "edge_radii")  # fmt: skip
CLASSES = ("false", "small", "useful")
_ANGLES = np.linspace(0.0, 2.0 * np.pi, 48, endpoint=False)


def _ring(rim: np.ndarray, x: np.ndarray, y: np.ndarray, R: np.ndarray) -> np.ndarray:
    """The rim probabilities (n, 48) along each circle (x, y, R), bilinear; the image's edge is extended."""
    xs = (R[:, None] * np.cos(_ANGLES) + x[:, None]).astype(np.float32)
    ys = (R[:, None] * np.sin(_ANGLES) + y[:, None]).astype(np.float32)
    return cv2.remap(rim, xs, ys, cv2.INTER_LINEAR, borderMode=cv2.BORDER_REPLICATE)


def candidate_features(det: pd.DataFrame, heat: np.ndarray, log_radius: np.ndarray, rim: np.ndarray) -> np.ndarray:
    """(n, len(FEATURES)) float32 for detections (x, y, a, score) read from their maps: the peak's log heat and log
    radius; the mean rim probability along circles of RING_SCALES x the radius (a crater's ring peaks near 1, its
    floor and the plain around it are low); on the best of the 0.85-1.15 circles, the fraction of it above 0.2 and
    0.4 and its second-weakest eighth (a whole ring, not an arc of another crater's); the peak's height over its
    3 x 3 mean; the log radius's spread there; the rim probability at the centre; the distance to the frame's edge
    in radii."""
    n = len(det)
    if n == 0:
        return np.zeros((0, len(FEATURES)), np.float32)
    rim = np.ascontiguousarray(rim, np.float32)
    x, y, r = (det[c].to_numpy(np.float64) for c in ("x", "y", "a"))
    H, W = heat.shape
    rings = {s: _ring(rim, x, y, s * r).mean(axis=1) for s in RING_SCALES}
    near = np.array([0.85, 1.0, 1.15])
    best = near[np.argmax(np.c_[rings[0.85], rings[1.0], rings[1.15]], axis=1)]
    ring = _ring(rim, x, y, best * r)
    eighths = np.sort(ring.reshape(n, 8, -1).mean(axis=2), axis=1)
    ix = np.clip(np.round(x).astype(int), 1, W - 2)
    iy = np.clip(np.round(y).astype(int), 1, H - 2)
    around = [(iy + dy, ix + dx) for dy in (-1, 0, 1) for dx in (-1, 0, 1)]
    heat9 = np.stack([heat[p] for p in around], axis=1)
    logr9 = np.stack([log_radius[p] for p in around], axis=1)
    columns = [np.log(np.maximum(det["score"].to_numpy(np.float64), 1e-6)), np.log(np.maximum(r, 1e-3)),
               *(rings[s] for s in RING_SCALES), (ring > 0.2).mean(axis=1), (ring > 0.4).mean(axis=1),
               eighths[:, 1], heat9[:, 4] - heat9.mean(axis=1), logr9.std(axis=1), rim[iy, ix],
               np.minimum.reduce([x, y, W - 1 - x, H - 1 - y]) / np.maximum(r, 1e-3)]  # fmt: skip
    return np.stack(columns, axis=1).astype(np.float32)


def kept_by_ratio(probabilities: np.ndarray, min_ratio: float) -> np.ndarray:
    """The verifier's rule on (n, 3) class probabilities: keep where p(useful) >= min_ratio x p(false)."""
    return probabilities[:, 2] >= min_ratio * probabilities[:, 0]


class CandidateVerifier(torch.nn.Module):
    """An MLP (two hidden layers) over standardised `candidate_features`, three classes (CLASSES). `mean`, `std`:
    the training features' moments; `candidate_threshold`: the heat its candidates were drawn from (a detector
    must draw its own from at least as high); `min_diameter_px`: the smallest `useful` crater it was fitted to."""

    def __init__(self, mean: np.ndarray, std: np.ndarray, hidden: int = 32, candidate_threshold: float = 0.12,
                 min_diameter_px: float = 10.0):  # fmt: skip
        super().__init__()
        k = len(FEATURES)
        self.register_buffer("mean", torch.as_tensor(np.asarray(mean, np.float32)).reshape(k))
        self.register_buffer("std", torch.as_tensor(np.asarray(std, np.float32)).reshape(k))
        self.hidden = int(hidden)
        self.candidate_threshold, self.min_diameter_px = float(candidate_threshold), float(min_diameter_px)
        self.net = torch.nn.Sequential(torch.nn.Linear(k, hidden), torch.nn.ReLU(), torch.nn.Linear(hidden, hidden),
                                       torch.nn.ReLU(), torch.nn.Linear(hidden, len(CLASSES)))  # fmt: skip

    def forward(self, features: torch.Tensor) -> torch.Tensor:  # logits (n, 3)
        return self.net((features - self.mean) / self.std)

    def train(self, mode: bool = True):
        self._layers = None  # the weights change: `probabilities` takes them afresh
        return super().train(mode)

    @torch.no_grad()
    def probabilities(self, features: np.ndarray) -> np.ndarray:
        """(n, 3) class probabilities for (n, len(FEATURES)) features. In numpy: a frame's ~100 candidates through
        three small layers take microseconds, where torch's per-call overhead (and its threads, beside a
        detector's own) took ~5 ms a layer on 2 busy cores."""
        if len(features) == 0:
            return np.zeros((0, len(CLASSES)), np.float32)
        if getattr(self, "_layers", None) is None:
            linear = [m for m in self.net if isinstance(m, torch.nn.Linear)]
            self._layers = [(m.weight.numpy().T.copy(), m.bias.numpy().copy()) for m in linear]
        z = (np.asarray(features, np.float32) - self.mean.numpy()) / self.std.numpy()
        for k, (W, b) in enumerate(self._layers):
            z = z @ W + b
            if k < len(self._layers) - 1:
                np.maximum(z, 0.0, out=z)
        z = np.exp(z - z.max(axis=1, keepdims=True))
        return z / z.sum(axis=1, keepdims=True)

    def keep(self, det: pd.DataFrame, heat: np.ndarray, log_radius: np.ndarray, rim: np.ndarray,
             min_ratio: float) -> np.ndarray:  # fmt: skip
        """Which detections to keep: p(useful) / p(false) >= min_ratio."""
        return kept_by_ratio(self.probabilities(candidate_features(det, heat, log_radius, rim)), min_ratio)

    def save(self, path: str | Path) -> Path:
        path = Path(path)
        path.parent.mkdir(parents=True, exist_ok=True)
        torch.save({"kind": "trn.candidate_verifier", "features": list(FEATURES), "classes": list(CLASSES),
                    "hidden": self.hidden, "candidate_threshold": self.candidate_threshold,
                    "min_diameter_px": self.min_diameter_px, "state_dict": self.state_dict()}, path)  # fmt: skip
        return path


def load_verifier(path: str | Path) -> CandidateVerifier:
    """A verifier saved by `CandidateVerifier.save`; a clear error naming the file when it is absent, not one, or
    was fitted on other features than this version's."""
    path = Path(path)
    if not path.is_file():
        raise FileNotFoundError(f"detector.verifier.path={path}: no such file (fit one with "
                                "`python -m trn.run +experiment=fit_verifier`)")  # fmt: skip
    try:
        blob = torch.load(path, map_location="cpu", weights_only=True)
    except Exception as err:  # noqa: BLE001 -- any unreadable file is the same error to a user
        raise ValueError(f"{path}: not a candidate verifier ({type(err).__name__}: {err})") from err
    if not isinstance(blob, dict) or blob.get("kind") != "trn.candidate_verifier":
        raise ValueError(f"{path}: not a candidate verifier (no 'kind: trn.candidate_verifier')")
    if blob["features"] != list(FEATURES) or blob["classes"] != list(CLASSES):
        raise ValueError(f"{path}: fitted on features {blob['features']} / classes {blob['classes']}; this trn "
                         f"computes {list(FEATURES)} / {list(CLASSES)}: refit it")  # fmt: skip
    k = len(FEATURES)
    model = CandidateVerifier(np.zeros(k), np.ones(k), blob["hidden"], blob["candidate_threshold"],
                              blob["min_diameter_px"])  # fmt: skip
    model.load_state_dict(blob["state_dict"])
    return model.eval()


def fit_verifier(features: np.ndarray, classes: np.ndarray, hidden: int = 32, epochs: int = 60, lr: float = 3e-3,
                 weight_decay: float = 1e-4, batch: int = 512, seed: int = 0, candidate_threshold: float = 0.12,
                 min_diameter_px: float = 10.0) -> tuple[CandidateVerifier, list[float]]:  # fmt: skip
    """A verifier fitted by Adam on cross-entropy over (features, classes); and the mean loss of each epoch."""
    features = np.asarray(features, np.float32)
    classes = np.asarray(classes, np.int64)
    if len(features) != len(classes) or features.ndim != 2 or features.shape[1] != len(FEATURES):
        raise ValueError(f"fit_verifier: features {features.shape} and classes {classes.shape} do not pair")
    missing = sorted(set(range(len(CLASSES))) - set(np.unique(classes).tolist()))
    if missing:
        raise ValueError(f"fit_verifier: no candidate of class(es) {[CLASSES[c] for c in missing]}: more frames")
    gen = torch.Generator().manual_seed(int(seed))
    torch.manual_seed(int(seed))
    model = CandidateVerifier(features.mean(axis=0), features.std(axis=0) + 1e-6, hidden, candidate_threshold,
                              min_diameter_px)  # fmt: skip
    X, y = torch.as_tensor(features), torch.as_tensor(classes)
    opt = torch.optim.Adam(model.parameters(), lr=lr, weight_decay=weight_decay)
    losses = []
    model.train()
    for _ in range(epochs):
        order, total = torch.randperm(len(X), generator=gen), 0.0
        for start in range(0, len(X), batch):
            idx = order[start : start + batch]
            loss = torch.nn.functional.cross_entropy(model(X[idx]), y[idx])
            opt.zero_grad()
            loss.backward()
            opt.step()
            total += float(loss.detach()) * len(idx)
        losses.append(total / len(X))
    return model.eval(), losses
