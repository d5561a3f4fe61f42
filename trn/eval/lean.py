"""The detector's centre lean by crater size and sun, and what a correction for it would buy.

A shaded crater's detected centre leans with the light: by an amount that depends on the crater's size (the
network's heat peak and its rim-circle refinement lean apart) and turns with the sun's azimuth. A camera knows
its sun, so such a lean could be subtracted -- but only a measurement says whether that helps the score.
This fits, per detected-radius bin, x and y leans linear in (1, sin az, cos az) -- whatever the image's
azimuth convention, the sun's image-frame direction is a linear mix of those -- on some images, subtracts
them on the others, and reports the matched centres' bias, radial mean and radial std before and after.

    python -m trn.eval.lean RUN_DIR [RUN_DIR ...] [--figure lean.png] [--calibration lean.json]
    python -m trn.eval.lean FIT_LEAN_RUN/pairs.parquet

where each RUN_DIR is an `eval_detector` run (its `.hydra/config.yaml` and `detections.csv`), e.g. the four
of `python -m trn.run -m +experiment=eval_detector task.split=train data.datasets.train.n=100
data.datasets.train.seed=7 task.publish=false task.baseline=null '~task.also'
map.source.sun_azimuth_deg=30,120,210,300` (places outside the held-out band).

The fit, saved (`LeanCalibration`: `+experiment=fit_lean` writes models/unetpp_moon_cpu/lean.json), is the
detector's lean calibration: the Monte Carlo subtracts it, at its map's sun, from the detections the filter is
given (`detector.lean`; trn.sim.setup), as a navigation camera that knows its sun would subtract a measured bias.
"""

from __future__ import annotations

import argparse
import json
from dataclasses import dataclass
from functools import partial
from pathlib import Path

import numpy as np
import pandas as pd

from trn.data.cache import file_digest
from trn.eval.metrics import match, rim_in_frame

#: detected-radius bin edges (px): the heat-peak sizes below ~10 px, the rim-circle sizes above
RADIUS_EDGES_PX = (0.0, 6.0, 8.0, 10.0, 13.0, 17.0, 22.0, 30.0, 45.0, np.inf)
REFIT = "`python -m trn.run +experiment=fit_lean`"
#: pairs are taken within this wide gate so a correction can bring a detection inside the score's tau
WIDE_GATE_PX = 3.0


def matched_offsets(det: pd.DataFrame, truth: pd.DataFrame, size: tuple[int, int], min_diameter_px: float = 10.0,
                    gate_px: float = WIDE_GATE_PX) -> pd.DataFrame:  # fmt: skip
    """One image's matched pairs (one-to-one within `gate_px`) of craters >= min_diameter_px with the whole
    rim in the frame: r (the detection's radius), dx, dy (detection - truth, px)."""
    P, T = det[["x", "y"]].to_numpy(float), truth[["x", "y"]].to_numpy(float)
    i, j = match(P, T, gate_px)
    x, y, a = (truth[c].to_numpy(float)[j] for c in ("x", "y", "a"))
    keep = rim_in_frame(x, y, a, size) & (2 * a >= min_diameter_px)
    i, j = i[keep], j[keep]
    return pd.DataFrame({"r": det["a"].to_numpy(float)[i], "dx": P[i, 0] - T[j, 0], "dy": P[i, 1] - T[j, 1]})


def _design(table: pd.DataFrame) -> np.ndarray:
    az = np.radians(table["sun_azimuth_deg"].to_numpy(float))
    return np.c_[np.ones(len(table)), np.sin(az), np.cos(az)]


def _bins(table: pd.DataFrame, edges) -> np.ndarray:
    return np.digitize(table["r"].to_numpy(float), np.asarray(edges)[1:-1])


def fit_lean(table: pd.DataFrame, edges=RADIUS_EDGES_PX) -> dict[int, np.ndarray]:
    """Per radius bin (index into `edges`), the least-squares (3, 2) coefficients of (dx, dy) on
    (1, sin az, cos az). A bin with fewer distinct suns than terms gets the minimum-norm fit."""
    coef, b = {}, _bins(table, edges)
    for k in np.unique(b):
        g = table[b == k]
        coef[int(k)] = np.linalg.lstsq(_design(g), g[["dx", "dy"]].to_numpy(float), rcond=None)[0]
    return coef


def apply_lean(table: pd.DataFrame, coef: dict[int, np.ndarray], edges=RADIUS_EDGES_PX) -> pd.DataFrame:
    """The table with its fitted lean subtracted from dx, dy (bins the fit never saw are left alone)."""
    lean, b, A = np.zeros((len(table), 2)), _bins(table, edges), _design(table)
    for k, c in coef.items():
        lean[b == k] = A[b == k] @ c
    return table.assign(dx=table["dx"] - lean[:, 0], dy=table["dy"] - lean[:, 1])


def detector_identity(detector_cfg: dict) -> dict:
    """What a detector's lean depends on: its network's bytes, its test-time views, its extraction and, when
    not float32, its arithmetic (`precision`: bf16 moves peaks by hundredths of a pixel). A verifier, which keeps
    or drops peaks without moving them, and the speed settings do not count."""
    identity = {"checkpoint_sha256": file_digest(Path(detector_cfg["checkpoint"])),
                "tta": detector_cfg.get("tta", "none"),
                "extraction": dict(sorted((detector_cfg.get("extraction") or {}).items()))}  # fmt: skip
    from trn.detect.detectors import DEFAULT_PRECISION

    if detector_cfg.get("precision", DEFAULT_PRECISION) != DEFAULT_PRECISION:  # a float32 one's has no such key
        identity["precision"] = detector_cfg["precision"]
    return identity


#: a (radius bin, sun) cell of the calibration with fewer pairs than this is not corrected (its mean is noise)
MIN_PAIRS = 20


@dataclass
class LeanCalibration:
    """A detector's measured lean as a table: the mean (dx, dy) of its matched pairs per detected-radius bin
    (`edges`, px) and sun azimuth it was measured under (`sun_azimuths_deg`), `lean` (bins, suns, 2) and `counts`
    (bins, suns); between the measured azimuths the lean is interpolated linearly, all round. Not `fit_lean`'s
    first harmonic in the azimuth: over eight suns the lean is not one (experiments/fit_lean). Also the sun
    elevation it was measured at and the detector it was measured on (`detector_identity`)."""

    lean: np.ndarray
    counts: np.ndarray
    edges: tuple[float, ...]
    sun_azimuths_deg: tuple[float, ...]
    sun_elevation_deg: float
    detector: dict
    min_pairs: int = MIN_PAIRS

    @classmethod
    def from_pairs(cls, table: pd.DataFrame, sun_elevation_deg: float, detector: dict, edges=RADIUS_EDGES_PX,
                   min_pairs: int = MIN_PAIRS) -> LeanCalibration:  # fmt: skip
        """The table of matched pairs' (r, dx, dy, sun_azimuth_deg) means per radius bin and sun."""
        suns = tuple(sorted(float(a) % 360.0 for a in table["sun_azimuth_deg"].unique()))
        lean, counts = np.zeros((len(edges) - 1, len(suns), 2)), np.zeros((len(edges) - 1, len(suns)), int)
        b = _bins(table, edges)
        for j, sun in enumerate(suns):
            at = (table["sun_azimuth_deg"].to_numpy(float) % 360.0) == sun
            for k in range(len(edges) - 1):
                cell = table[at & (b == k)]
                counts[k, j] = len(cell)
                if len(cell):
                    lean[k, j] = cell[["dx", "dy"]].mean().to_numpy()
        return cls(lean, counts, tuple(float(e) for e in edges), suns, float(sun_elevation_deg), dict(detector),
                   int(min_pairs))  # fmt: skip

    def lean_at(self, r: np.ndarray, sun_azimuth_deg: np.ndarray | float) -> np.ndarray:
        """The lean (n, 2: x, y in px) of detections of radius r under a sun at that azimuth."""
        r = np.asarray(r, float)
        az = np.broadcast_to(np.asarray(sun_azimuth_deg, float) % 360.0, r.shape)
        suns = np.asarray(self.sun_azimuths_deg)
        # the measured azimuths all round: the last one again 360 deg before the first, the first 360 after the last
        ring = np.r_[suns[-1] - 360.0, suns, suns[0] + 360.0]
        hi = np.searchsorted(ring, az, side="right").clip(1, len(ring) - 1)
        w = (az - ring[hi - 1]) / (ring[hi] - ring[hi - 1])
        cols = np.r_[len(suns) - 1, np.arange(len(suns)), 0]
        table = np.where((self.counts >= self.min_pairs)[..., None], self.lean, 0.0)
        k = np.digitize(r, np.asarray(self.edges)[1:-1])
        return (1.0 - w)[:, None] * table[k, cols[hi - 1]] + w[:, None] * table[k, cols[hi]]

    def correct(self, det: dict, sun_azimuth_deg: float) -> dict:
        """A frame's detections (a dict of arrays x, y, a, ...) with the lean at that sun subtracted."""
        out = dict(det)
        if len(det["x"]):
            lean = self.lean_at(np.asarray(det["a"], float), float(sun_azimuth_deg))
            out["x"] = np.asarray(det["x"], float) - lean[:, 0]
            out["y"] = np.asarray(det["y"], float) - lean[:, 1]
        return out

    def subtract(self, table: pd.DataFrame) -> pd.DataFrame:
        """A pairs table (r, dx, dy, sun_azimuth_deg) with the lean at each pair's sun subtracted."""
        lean = self.lean_at(table["r"].to_numpy(float), table["sun_azimuth_deg"].to_numpy(float))
        return table.assign(dx=table["dx"] - lean[:, 0], dy=table["dy"] - lean[:, 1])

    def check(self, path: str | Path, detector: dict) -> None:
        """Refuse a calibration measured on another detector (a stale file), naming the file."""
        if self.detector != detector:
            diff = sorted(k for k in set(self.detector) | set(detector) if self.detector.get(k) != detector.get(k))
            raise ValueError(f"detector.lean={path}: measured on another detector (differs in {diff}); refit "
                             f"it ({REFIT}) or fly without it (detector.lean=null)")  # fmt: skip

    def holds_at(self, sun_elevation_deg: float, tolerance_deg: float = 2.5) -> bool:
        """Whether it was measured at that sun elevation (within the tolerance): the lean grows as the sun sinks."""
        return abs(float(sun_elevation_deg) - self.sun_elevation_deg) <= tolerance_deg

    def save(self, path: str | Path) -> Path:
        path = Path(path)
        path.parent.mkdir(parents=True, exist_ok=True)
        blob = {"kind": "trn.detector_lean", "radius_edges_px": list(self.edges[1:-1]),
                "sun_azimuths_deg": list(self.sun_azimuths_deg), "sun_elevation_deg": self.sun_elevation_deg,
                "min_pairs": self.min_pairs, "lean_px": np.round(self.lean, 5).tolist(),
                "counts": self.counts.tolist(), "detector": self.detector}  # fmt: skip
        path.write_text(json.dumps(blob, indent=1) + "\n")
        return path


def load_lean(path: str | Path) -> LeanCalibration:
    """A calibration `LeanCalibration.save` wrote; a clear error naming the file when it is absent or not one."""
    path = Path(path)
    if not path.is_file():
        raise FileNotFoundError(f"detector.lean={path}: no such file (fit one with {REFIT}, or fly without "
                                "it: detector.lean=null)")  # fmt: skip
    try:
        blob = json.loads(path.read_text())
        if not isinstance(blob, dict) or blob.get("kind") != "trn.detector_lean":
            raise ValueError("no 'kind: trn.detector_lean'")
        edges = (0.0, *(float(e) for e in blob["radius_edges_px"]), np.inf)
        suns = tuple(float(a) for a in blob["sun_azimuths_deg"])
        lean = np.asarray(blob["lean_px"], float).reshape(len(edges) - 1, len(suns), 2)
        counts = np.asarray(blob["counts"], int).reshape(len(edges) - 1, len(suns))
        return LeanCalibration(lean, counts, edges, suns, float(blob["sun_elevation_deg"]), dict(blob["detector"]),
                               int(blob["min_pairs"]))  # fmt: skip
    except (ValueError, KeyError, TypeError, AttributeError) as err:
        raise ValueError(f"{path}: not a detector lean calibration ({type(err).__name__}: {err})") from err


def centre_stats(table: pd.DataFrame, tau_px: float = 2.0) -> dict[str, float]:
    """The pairs within tau: how many, and their radial mean and std and x, y bias (eval_detector's rule)."""
    r = np.hypot(table["dx"], table["dy"]).to_numpy()
    m = r <= tau_px
    return {"matches": int(m.sum()), "radial_mean_px": float(r[m].mean()), "radial_std_px": float(r[m].std()),
            "dx_mean_px": float(table["dx"][m].mean()), "dy_mean_px": float(table["dy"][m].mean())}  # fmt: skip


def _per_sun(table: pd.DataFrame, subtract, tau_px: float, **label) -> list[dict]:
    """A row per sun of `table`'s pairs: the centre statistics before and after `subtract` (pairs -> pairs)."""
    rows = []
    for sun, g in table.groupby("sun_azimuth_deg"):
        before, after = centre_stats(g, tau_px), centre_stats(subtract(g), tau_px)
        rows.append({**label, "sun_azimuth_deg": sun, **{f"{k}_before": v for k, v in before.items()},
                     **{f"{k}_after": v for k, v in after.items()}})  # fmt: skip
    return rows


def _halves(table: pd.DataFrame, measure, tau_px: float) -> pd.DataFrame:
    """Two folds by image (even and odd frames): `measure` (pairs -> a subtract function) on one, its subtraction
    on the other; a row per (fold, sun) with the centre statistics before and after."""
    even = table["frame"].to_numpy() % 2 == 0
    rows = []
    for fold, (fit_on, test_on) in {"even->odd": (even, ~even), "odd->even": (~even, even)}.items():
        rows += _per_sun(table[test_on], measure(table[fit_on]), tau_px, fold=fold)
    return pd.DataFrame(rows)


def cross_validated(table: pd.DataFrame, edges=RADIUS_EDGES_PX, tau_px: float = 2.0) -> pd.DataFrame:
    """Two folds by image (even and odd frames): the lean fitted on one, subtracted on the other; a row per
    (fold, sun) with the centre statistics before and after."""
    return _halves(table, lambda fit_on: partial(apply_lean, coef=fit_lean(fit_on, edges), edges=edges), tau_px)


def calibration_cross_check(table: pd.DataFrame, tau_px: float = 2.0, min_pairs: int = MIN_PAIRS) -> pd.DataFrame:
    """`cross_validated` for the calibration table (`LeanCalibration.from_pairs`): measured on the even frames,
    subtracted on the odd ones, and the other way; a row per (fold, sun) with the centre statistics before and
    after."""
    return _halves(table, lambda fit_on: LeanCalibration.from_pairs(fit_on, 0.0, {}, min_pairs=min_pairs).subtract,
                   tau_px)  # fmt: skip


def offsets_from_run(run_dir: str | Path) -> pd.DataFrame:
    """An eval_detector run's matched pairs (frame, sun_azimuth_deg, r, dx, dy) against its dataset's labels."""
    import cv2
    from omegaconf import OmegaConf

    from trn.config import register_resolvers
    from trn.data.catalog.loaders import read_nasa_csv
    from trn.data.dataset_folder import read_dataset
    from trn.data.splits import dataset_folder

    run_dir = Path(run_dir)
    config, found = run_dir / ".hydra" / "config.yaml", run_dir / "detections.csv"
    for need in (config, found):
        if not need.is_file():
            raise FileNotFoundError(f"{need}: not found -- expected an eval_detector run folder")
    register_resolvers()
    cfg = OmegaConf.load(config)
    sun = OmegaConf.select(cfg, "map.source.sun_azimuth_deg")
    if sun is None:
        raise ValueError(f"{config}: no map.source.sun_azimuth_deg -- the run's map has no sun to fit a lean to")
    folder, _ = dataset_folder(cfg, cfg.task.split)
    frames, truth = read_dataset(folder)
    det = read_nasa_csv(found)
    h, w = cv2.imread(str(folder / frames["image"].iloc[0]), cv2.IMREAD_GRAYSCALE).shape
    frame_of = dict(zip(frames["image"], frames["frame"].astype(int), strict=True))
    parts = []
    for image, d in det.groupby("image"):
        f = frame_of[image]
        parts.append(matched_offsets(d, truth[truth["frame"] == f], (w, h)).assign(frame=f))
    return pd.concat(parts, ignore_index=True).assign(sun_azimuth_deg=float(sun))


def calibration_check(table: pd.DataFrame, lean: LeanCalibration, tau_px: float = 2.0) -> pd.DataFrame:
    """A saved lean subtracted from pairs it was not fitted on: a row per sun with the centre statistics before
    and after (printed, and returned)."""
    result = pd.DataFrame(_per_sun(table, lean.subtract, tau_px))
    print("the saved lean subtracted, per sun:")
    print(result.to_string(index=False, float_format=lambda v: f"{v:.3f}"))
    return result


def lean_figure(table: pd.DataFrame, edges=RADIUS_EDGES_PX):
    """The mean x and y lean against the detected radius, one line per sun (bins with >= 5 pairs)."""
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, 2, figsize=(10, 3.8), sharey=True)
    b = _bins(table, edges)
    for sun, g in table.groupby("sun_azimuth_deg"):
        by = g.groupby(b[table["sun_azimuth_deg"] == sun])
        mean, n, r = by[["dx", "dy"]].mean(), by.size(), by["r"].median()
        ok = (n >= 5).to_numpy()
        for ax, c in zip(axes, ("dx", "dy"), strict=True):
            ax.plot(r[ok], mean[c][ok], "o-", label=f"sun {sun:g} deg")
    for ax, c in zip(axes, ("x", "y"), strict=True):
        ax.axhline(0, color="grey", lw=1)
        ax.set(xscale="log", xlabel="detected radius (px)", title=f"matched centre lean in image {c}")
        ax.grid(alpha=0.3)
    axes[0].set_ylabel("detection - truth (px), mean")
    axes[0].legend(fontsize=8)
    fig.tight_layout()
    return fig


def main(argv: list[str] | None = None) -> pd.DataFrame:
    parser = argparse.ArgumentParser(prog="python -m trn.eval.lean", description=__doc__.split("\n\n")[0])
    parser.add_argument("runs", nargs="+", help="eval_detector run folders, one sun each, or the pairs.parquet "
                        "of a fit_lean run (its pairs under every sun)")  # fmt: skip
    parser.add_argument("--tau-px", type=float, default=2.0, help="the score's match threshold (default 2)")
    parser.add_argument("--figure", type=Path, help="write the lean by radius and sun to this image file")
    parser.add_argument("--calibration", type=Path, help="a saved lean (fit_lean's lean.json): subtract it "
                        "from these runs' pairs, each sun before and after (not the halves' cross-check)")  # fmt: skip
    args = parser.parse_args(argv)
    table = pd.concat([pd.read_parquet(r) if str(r).endswith(".parquet") else offsets_from_run(r)
                       for r in args.runs], ignore_index=True)  # fmt: skip
    if args.calibration:
        return calibration_check(table, load_lean(args.calibration), args.tau_px)
    if args.figure:
        lean_figure(table).savefig(args.figure, dpi=120)
        print(f"figure: {args.figure}")
    b = pd.cut(table["r"], RADIUS_EDGES_PX)
    print("mean lean (px) by sun and detected radius:")
    print(table.groupby(["sun_azimuth_deg", b], observed=True)[["dx", "dy"]].agg(["mean", "count"]).round(3))
    result = cross_validated(table, tau_px=args.tau_px)
    print("\nfitted on one half of the images, subtracted on the other:")
    print(result.to_string(index=False, float_format=lambda v: f"{v:.3f}"))
    avg = result.mean(numeric_only=True)
    print(
        "\nmean over folds and suns: "
        + ", ".join(
            f"{k} {avg[f'{k}_before']:.3f} -> {avg[f'{k}_after']:.3f}" for k in ("radial_mean_px", "radial_std_px")
        )
    )
    return result


if __name__ == "__main__":
    main()
