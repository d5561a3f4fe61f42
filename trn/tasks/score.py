"""``python -m trn.run task=score score.images=FOLDER``: score detectors on your own labelled images.

A folder of images, each with a label file of the same name (CraterDANet boxes or NASA-challenge ellipses,
see `trn.eval.labelled`); the configured `detector` runs on every image (tiled at `score.scale` x its own
resolution), or `score.detections=CSV` is scored as it is. Each detector of `score.compare` (e.g. the
Hough baseline, an earlier checkpoint) runs in the same job. Precision, recall and F1 pooled and by radius
bin, per image, centre and radius errors and the NASA challenge score; figures; all logged to MLflow.
`+experiment=eval_real` runs it on the labelled real NAC set.
"""

from __future__ import annotations

import logging
from pathlib import Path

import cv2
import numpy as np
import pandas as pd
from hydra.utils import instantiate
from omegaconf import DictConfig

from trn.config import job_dir
from trn.data.catalog import write_nasa_csv
from trn.eval.labelled import labelled_images, radius, read_labels, score_folder
from trn.workflow.publish import publish_target

log = logging.getLogger(__name__)


def _overlay(image_path: Path, labels: pd.DataFrame, det: pd.DataFrame, r_min: float, r_max: float) -> np.ndarray:
    """Labels in the scored window (green), detections in it (red)."""
    grey = cv2.imread(str(image_path), cv2.IMREAD_GRAYSCALE)
    rgb = cv2.cvtColor(grey, cv2.COLOR_GRAY2BGR)
    for df, colour in ((labels, (0, 200, 0)), (det, (0, 0, 255))):
        r = radius(df)
        for x, y, rr in zip(df["x"], df["y"], r, strict=True):
            if r_min <= rr <= r_max:
                cv2.circle(rgb, (int(round(x * 8)), int(round(y * 8))), int(round(rr * 8)), colour, 1, cv2.LINE_AA, 3)
    return rgb


def _by_size_figure(tables: dict[str, dict], bins):
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, 2, figsize=(10, 3.8))
    labels = [f"{lo:g}-{hi:g}" for lo, hi in zip(bins[:-1], bins[1:], strict=True)]
    w = 0.8 / max(1, len(tables))
    for k, (name, m) in enumerate(tables.items()):
        xs = np.arange(len(labels)) + k * w
        axes[0].bar(xs, [m.get(f"recall_r{b}", 0) for b in labels], w, label=name)
        axes[1].bar(xs, [m.get(f"precision_r{b}", 0) for b in labels], w, label=name)
    for ax, title in zip(axes, ("recall by label radius", "precision by detection radius"), strict=True):
        ax.set_xticks(np.arange(len(labels)) + 0.4 - w / 2, [f"{b} px" for b in labels])
        ax.set_ylim(0, 1)
        ax.set_title(title)
        ax.grid(axis="y", alpha=0.3)
    axes[0].legend(fontsize=8)
    fig.tight_layout()
    return fig


CONF_DIR = Path(__file__).resolve().parents[2] / "conf"


def _detector(cfg: DictConfig, spec, key: str):
    """A detector from a config node (or the detector Hydra built from it), or from the name of a `detector`
    group option (conf/detector/NAME.yaml), its interpolations (e.g. ${paths.root_dir}) resolved against this
    job's config."""
    from omegaconf import OmegaConf

    if hasattr(spec, "detect"):  # an inline config with a _target_, built already by the task's instantiation
        return spec
    if isinstance(spec, str):
        path = CONF_DIR / "detector" / f"{spec}.yaml"
        if not path.is_file():
            options = sorted(p.stem for p in (CONF_DIR / "detector").glob("*.yaml"))
            raise ValueError(f"{key}={spec!r}: no such detector config; expected one of {options}")
        spec = OmegaConf.load(path)
    if spec is None:
        raise ValueError(f"{key}: missing (a detector config or the name of one, e.g. hough_alt)")
    scratch = OmegaConf.create(OmegaConf.to_container(cfg, resolve=False))
    OmegaConf.set_struct(scratch, False)
    scratch["_scored_detector"] = spec
    return instantiate(scratch["_scored_detector"])


def run(cfg: DictConfig, tracker, images: str | None = None, detections: str | None = None, scale: float = 1.0,
        r_min: float = 6.0, r_max: float = 60.0, center_frac: float = 0.5, radius_frac: float = 0.5,
        bins: list[float] | None = None, tile: int = 256, overlap: int = 128, merge_px: float = 3.0,
        compare: dict | None = None, references: dict | None = None, overlays: int = 2,
        publish_dir: str | None = None, name: str = "trn",
        publish: bool | None = None) -> dict[str, float]:  # fmt: skip
    if not images:
        raise ValueError("task=score needs score.images=FOLDER (images with label files of the same name)")
    folder = Path(images)
    if not folder.is_dir():
        raise FileNotFoundError(f"score.images={images}: no such folder (point it at a folder of labelled images)")
    items = labelled_images(folder)
    bins = [float(b) for b in (bins or (6, 10, 20, 60))]
    kw = dict(r_min=r_min, r_max=r_max, center_frac=center_frac, radius_frac=radius_frac, tile=tile,
              overlap=overlap, merge_px=merge_px, normalize=dict(cfg.data.normalize), bins=bins)  # fmt: skip
    given = None
    if detections:
        from trn.data.catalog import read_nasa_csv

        given = read_nasa_csv(detections)
    runs = {name: (None if given is not None else instantiate(cfg.detector), scale)}
    for other, spec in (compare or {}).items():
        if spec is None:  # `score.compare.NAME: null` drops an entry an experiment inherited
            continue
        runs[other] = (_detector(cfg, spec.get("detector"), f"score.compare.{other}.detector"),
                       float(spec.get("scale", 1.0)))  # fmt: skip
    results, per_image, dets = {}, [], {}
    for who, (detector, s) in runs.items():
        log.info("scoring %s on %d images of %s (scale %.2f)", who, len(items), folder, s)
        m, table, _, det = score_folder(detector, folder, s, detections=given if detector is None else None,
                                        progress=True, **kw)  # fmt: skip
        results[who], dets[who] = m, det
        per_image.append(table.assign(detector=who))
    out = job_dir()
    publish_dir = publish_target(publish_dir, publish, "score.publish")
    targets = [out] + ([publish_dir] if publish_dir else [])
    pooled = pd.DataFrame(results).T
    per_image_table = pd.concat(per_image, ignore_index=True)
    bin_keys = [f"recall_r{lo:g}-{hi:g}" for lo, hi in zip(bins[:-1], bins[1:], strict=True)]
    cols = ["f1", "precision", "recall", *bin_keys,
            "center_error_px_mean", "radius_error_rel_abs_mean", "challenge_score", "labels", "detections"]  # fmt: skip
    cols = [c for c in cols if c in pooled]
    print(f"\n{folder}: {len(items)} images, labels and detections with {r_min:g} <= r <= {r_max:g} px, match: centre "
          f"within {center_frac:g} r, radius within {radius_frac:.0%}")  # fmt: skip
    print(pooled[cols].to_string(float_format=lambda v: f"{v:.3f}"))
    for ref, value in (references or {}).items():
        print(f"reference: {ref}: {value}")
    figures = {"by_size.png": _by_size_figure(results, bins)}
    for folder_out in targets:
        folder_out.mkdir(parents=True, exist_ok=True)
        pooled.to_csv(folder_out / "scores.csv", index_label="detector")
        per_image_table.to_csv(folder_out / "per_image.csv", index=False)
        for fname, fig in figures.items():
            fig.savefig(folder_out / fname, dpi=110)
        for k, (img, lab) in enumerate(items[: max(0, int(overlays))]):
            panels = [_overlay(img, read_labels(lab), d[d["image"] == img.name], r_min, r_max) for d in dets.values()]
            cv2.imwrite(str(folder_out / f"overlay_{k}.png"), np.hstack(panels))
    for fname, fig in figures.items():
        tracker.log_figure(fig, fname)
    import matplotlib.pyplot as plt

    plt.close("all")
    for who, det in dets.items():
        path = write_nasa_csv(det, out / f"detections_{who}.csv")
        tracker.log_artifact(path)
    tracker.log_artifact(out / "scores.csv")
    tracker.log_artifact(out / "per_image.csv")
    if publish_dir:
        tracker.set_tags({"trn.published": "1", "trn.publish_dir": str(publish_dir)})
    metrics = {f"{k}": float(v) for k, v in results[name].items()}
    for who in list(results)[1:]:
        metrics.update({f"{who}_{k}": float(v) for k, v in results[who].items()})
    return metrics
