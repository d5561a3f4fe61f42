"""``+experiment=calibrate_real``: choose a detector's centre threshold and radius scale on labelled images.

The detector runs once over the folder at the lowest threshold of the grid and radius scale 1
(`trn.eval.labelled.calibration_counts` then re-scores every grid point from those detections); the table,
a figure of F1 over the grid and the best point are printed and published. The radius scale absorbs a
labelling convention -- boxes drawn around a crater's outer rim report a larger radius than the rim
crest a synthetic scene labels -- and is a model-selection choice like the threshold: choosing both on the
images that are then scored makes those scores optimistic (say so beside them), and nothing here is a
gradient step. Copy the printed best into the detector's config."""

from __future__ import annotations

from pathlib import Path

import numpy as np
from hydra.utils import instantiate
from omegaconf import DictConfig

from trn.eval.labelled import calibration_counts, cross_validated, grid_scores, score_folder
from trn.workflow.publish import publish as publish_files


def _settings(detector):
    """(the object holding center_threshold: a CnnDetector, or the one a pyramid wraps; the outermost one
    holding radius_scale: the pyramid's, which scales its final output)."""
    d = detector
    while not hasattr(d, "center_threshold") and hasattr(d, "detector"):
        d = d.detector
    if not (hasattr(d, "center_threshold") and hasattr(detector, "radius_scale")):
        raise ValueError(f"task=calibrate: {type(detector).__name__} has no center_threshold / radius_scale "
                         "(use a CNN detector, e.g. detector=cnn_real_pyramid)")  # fmt: skip
    if detector is not d and d.radius_scale != 1.0:
        raise ValueError(f"task=calibrate: the pyramid's inner detector has radius_scale {d.radius_scale}: set the "
                         "scale on the pyramid (detector.radius_scale), which applies it after the split")  # fmt: skip
    return d, detector


def _figure(table, thresholds, scales, bins):
    import matplotlib.pyplot as plt

    f1 = table.pivot(index="radius_scale", columns="center_threshold", values="f1").loc[scales, thresholds]
    keys = [f"recall_r{lo:g}-{hi:g}" for lo, hi in zip(bins[:-1], bins[1:], strict=True)]
    fig, axes = plt.subplots(1, 2, figsize=(11, 4))
    im = axes[0].imshow(f1.to_numpy(), origin="lower", aspect="auto", cmap="viridis")
    axes[0].set_xticks(range(len(thresholds)), [f"{t:g}" for t in thresholds])
    axes[0].set_yticks(range(len(scales)), [f"{s:g}" for s in scales])
    axes[0].set_xlabel("centre threshold")
    axes[0].set_ylabel("radius scale")
    axes[0].set_title("F1")
    for (i, j), v in np.ndenumerate(f1.to_numpy()):
        axes[0].text(j, i, f"{v:.3f}", ha="center", va="center", fontsize=7, color="w")
    fig.colorbar(im, ax=axes[0])
    best_scale = table.loc[table["f1"].idxmax(), "radius_scale"]
    row = table[table["radius_scale"] == best_scale].sort_values("center_threshold")
    for k in ("precision", "recall", "f1", *keys):
        axes[1].plot(row["center_threshold"], row[k], marker="o", ms=3, label=k)
    axes[1].axhline(0.5, color="k", lw=0.6, ls=":")
    axes[1].set_xlabel("centre threshold")
    axes[1].set_title(f"at radius scale {best_scale:g}")
    axes[1].set_ylim(0, 1)
    axes[1].legend(fontsize=7)
    axes[1].grid(alpha=0.3)
    fig.tight_layout()
    return fig


def run(cfg: DictConfig, tracker, images: str | None, center_thresholds: list[float], radius_scales: list[float],
        r_min: float = 6.0, r_max: float = 60.0, center_frac: float = 0.5, radius_frac: float = 0.5,
        bins: list[float] | None = None, tile: int = 256, overlap: int = 128, merge_px: float = 3.0,
        folds: int = 2, publish_dir: str | None = None, publish: bool | None = None) -> dict[str, float]:  # fmt: skip
    if not images:
        raise ValueError("task=calibrate needs task.images=FOLDER (images with label files of the same name)")
    if not Path(images).is_dir():
        raise FileNotFoundError(f"task.images={images}: no such folder (point it at a folder of labelled images)")
    thresholds = sorted(float(t) for t in center_thresholds)
    scales = sorted(float(s) for s in radius_scales)
    if not thresholds or not scales:
        raise ValueError("task.center_thresholds and task.radius_scales: give at least one value each")
    bins = [float(b) for b in (bins or (6, 10, 20, 60))]
    detector = instantiate(cfg.detector)
    inner, outer = _settings(detector)
    configured = (float(inner.center_threshold), float(outer.radius_scale))
    inner.center_threshold, outer.radius_scale = thresholds[0], 1.0
    rule = dict(r_min=r_min, r_max=r_max, center_frac=center_frac, radius_frac=radius_frac, bins=bins)
    _, _, _, dets = score_folder(detector, images, 1.0, tile=tile, overlap=overlap, merge_px=merge_px,
                                 normalize=dict(cfg.data.normalize), progress=True, **rule)  # fmt: skip
    counts = calibration_counts(dets, images, thresholds, scales, **rule)
    table = grid_scores(counts, bins=bins).sort_values("f1", ascending=False, ignore_index=True)
    cv = cross_validated(counts, int(folds), bins) if folds else None
    keys = [f"recall_r{lo:g}-{hi:g}" for lo, hi in zip(bins[:-1], bins[1:], strict=True)]
    cols = ["center_threshold", "radius_scale", "f1", "precision", "recall", *keys]
    print(f"\n{images}: F1 by centre threshold and radius scale (the configured point: threshold "
          f"{configured[0]:g}, radius scale {configured[1]:g}); best 15:")  # fmt: skip
    print(table[cols].head(15).to_string(index=False, float_format=lambda v: f"{v:.3f}"))
    best = table.iloc[0]
    print(f"best: center_threshold={best['center_threshold']:g} radius_scale={best['radius_scale']:g} "
          f"(F1 {best['f1']:.3f}; chosen on these images: scores on them at this point are optimistic)")  # fmt: skip
    out = {f"best_{k}": float(best[k]) for k in ("center_threshold", "radius_scale", "f1", "precision", "recall")}
    out.update({f"best_{k}": float(best[k]) for k in keys})
    if cv is not None:
        m = cv["metrics"]
        points = ", ".join(f"{t:g} / {s:g}" for t, s in cv["chosen"])
        bins_text = ", ".join(f"{k} {m[k]:.3f}" for k in keys)
        print(f"held-out check ({folds} folds of images, each scored at the point best on the others: {points}): "
              f"F1 {m['f1']:.3f}, precision {m['precision']:.3f}, recall {m['recall']:.3f}; {bins_text}")  # fmt: skip
        out.update({f"cv_{k}": float(m[k]) for k in ("f1", "precision", "recall", *keys)})
    files = {"calibration.csv": table, "calibration.png": _figure(table, thresholds, scales, bins)}
    publish_files(tracker, publish_dir, files, flag=publish, flag_key="task.publish")
    return out
