"""``+experiment=eval_detector``: the detector (and the Hough baseline) on the held-out `test` dataset --
terrain never seen in training -- beside the paper's numbers. Two scores: the headline one for the craters
an image can show -- >= 10 px, whole rim in the frame (the challenge's "fully observable" rule, which the
paper supervises with) and keeping >= 20 % of a fresh crater's relief (the labels' `min_relief`) -- and,
as `catalog_*`, the same for every catalog crater >= 10 px, seen or not, and as `catalog_in_frame_*` for every
one whose whole rim is in the frame (any relief); with a catalog listing rule (`world.listing`), as
`drawn_in_frame_*` against every crater the world drew, listed or not. Where the misses of every catalog crater
in the frame are -- nested in a larger crater, found off-centre, faint -- as `anatomy_*` (trn.eval.anatomy)."""

from __future__ import annotations

import logging
import time

import cv2
import matplotlib.pyplot as plt
import numpy as np
import pandas as pd
from hydra.utils import instantiate
from omegaconf import DictConfig, OmegaConf

from trn.config import group_choice
from trn.data.catalog import write_nasa_csv
from trn.data.dataset_folder import read_dataset
from trn.data.splits import dataset_folder
from trn.detect.detectors import HoughDetector
from trn.eval.anatomy import anatomy_bins, anatomy_metrics, crater_anatomy
from trn.eval.metrics import DIAMETER_BINS_PX, crater_table, metrics_from_table, scored
from trn.workflow import publish as publishing

log = logging.getLogger(__name__)
PAPER = {"radial_mean_px": 0.8163, "radial_std_px": 0.4285}


def overlay(image: np.ndarray, truth: pd.DataFrame, det: pd.DataFrame):
    fig, ax = plt.subplots(figsize=(5, 5))
    ax.imshow(image, cmap="gray")
    for r in truth.itertuples():
        ax.add_patch(plt.Circle((r.x, r.y), r.a, fill=False, color="lime", lw=0.8))
    for r in det.itertuples():
        rad = r.a if np.isfinite(r.a) else 3.0
        ax.add_patch(plt.Circle((r.x, r.y), rad, fill=False, color="red", lw=0.8, ls="--"))
    ax.set_axis_off()
    ax.set_title("catalog (green) vs detections (red)", fontsize=8)
    fig.tight_layout()
    return fig


def scores(by_frame: dict, truth: pd.DataFrame, tau_px: float, min_diameter_px: float, rules: dict,
           size: tuple[int, int]):  # fmt: skip
    """Metrics under the scoring rules (and, as catalog_*, for every crater), recall by size, and the
    per-crater table."""
    table, counts = crater_table(by_frame, truth, tau_px, size, min_diameter_px)
    metrics, bins = metrics_from_table(table, counts, min_diameter_px, **rules)
    catalog, catalog_bins = metrics_from_table(table, counts, min_diameter_px)
    metrics.update({f"catalog_{k}": v for k, v in catalog.items()})
    # issue 15's synthetic-band target: every catalog crater >= the size with its whole rim in the frame, any relief
    framed, _ = metrics_from_table(table, counts, min_diameter_px, in_frame=True)
    metrics.update({f"catalog_in_frame_{k}": v for k, v in framed.items()})
    return metrics, pd.concat([bins, catalog_bins], axis=1, keys=["scored", "catalog"]), table


def recall_figure(tables: dict[str, pd.DataFrame], min_diameter_px: float, min_relief: float | None,
                  anatomy: dict[str, pd.DataFrame] | None = None):  # fmt: skip
    """Recall by crater size (craters whose rim is in the frame) and by surviving relief (those >= the
    minimum size), one line per detector; the relief cut of the score marked. With `anatomy` (trn.eval.anatomy's
    tables), a third panel: recall by relief of the catalog craters nested in a larger one and of the rest."""
    fig, axes = plt.subplots(1, 3 if anatomy else 2, figsize=(15 if anatomy else 10, 3.8))
    edges = [min_diameter_px, *[b for b in DIAMETER_BINS_PX if b > min_diameter_px][:-1], 160.0]
    relief_edges = np.linspace(0.0, 1.0, 11)
    for name, t in tables.items():
        seen = t[scored(t, 0.0, min_relief, in_frame=True)]
        by_d = seen.groupby(pd.cut(seen["diameter_px"], edges), observed=False)["hit"].mean()
        axes[0].plot([np.sqrt(i.left * i.right) for i in by_d.index], by_d.to_numpy(), "o-", label=name)
        big = t[scored(t, min_diameter_px, None, in_frame=True)]
        by_r = big.groupby(pd.cut(big["relief"], relief_edges), observed=False)["hit"].mean()
        axes[1].plot([i.mid for i in by_r.index], by_r.to_numpy(), "o-", label=name)
    axes[0].set(xscale="log", xlabel="crater diameter (px)", ylabel="recall", ylim=(0, 1.02),
                title="visible craters, rim in the frame")  # fmt: skip
    axes[1].set(xlabel="surviving relief (fraction of a fresh crater's)", ylabel="recall", ylim=(0, 1.02),
                title=f"craters >= {min_diameter_px:g} px, rim in the frame")  # fmt: skip
    if min_relief is not None:
        axes[1].axvline(min_relief, color="grey", ls="--", lw=1)
    for line, (name, t) in zip(axes[1].get_lines(), (anatomy or {}).items(), strict=False):
        for nested, style in ((False, "o-"), (True, "s--")):
            part = t[t["nested"] == nested]
            by_r = part.groupby(pd.cut(part["relief"], relief_edges), observed=False)["hit"].mean()
            axes[2].plot([i.mid for i in by_r.index], by_r.to_numpy(), style, color=line.get_color(),
                         label=f"{name}, {'nested' if nested else 'not nested'}")  # fmt: skip
    if anatomy:
        axes[2].set(xlabel="surviving relief (fraction of a fresh crater's)", ylabel="recall", ylim=(0, 1.02),
                    title="the same, nested in a larger crater or not")  # fmt: skip
    for ax in axes:
        ax.axhline(0.9, color="grey", ls=":", lw=1)
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8)
    fig.tight_layout()
    return fig


def every_drawn_scores(cfg: DictConfig, split: str, frames: pd.DataFrame, by_frame: dict, tau_px: float,
                       min_diameter_px: float, size: tuple[int, int]) -> dict[str, float]:  # fmt: skip
    """`drawn_in_frame_*`: the detections scored against every crater the world drew, listed in its catalog or
    not (`world.listing`: the catalog leaves out craters whose rim younger ones erased) -- the same images, the
    labels of the dataset built with no listing rule. Empty when the map is no synthetic world or it lists
    every drawn crater."""
    world = cfg.get("world")
    if world is None or not world.get("listing") or world.listing.get("max_rim_erased") is None:
        return {}
    every = cfg.copy()
    OmegaConf.update(every, "world.listing.max_rim_erased", None)
    folder, _ = dataset_folder(every, split)
    frames_all, truth_all = read_dataset(folder)
    if not frames_all["image"].equals(frames["image"]) or len(frames_all) != len(frames):
        raise RuntimeError(f"{folder}: its frames are not those of the listed catalog's {split} set")
    table, counts = crater_table(by_frame, truth_all, tau_px, size, min_diameter_px)
    framed, _ = metrics_from_table(table, counts, min_diameter_px, in_frame=True)
    return {f"drawn_in_frame_{k}": v for k, v in framed.items()}


#: The threshold sweep's columns: the headline rule's and issue 15's band measure (every catalog crater in frame)
SWEEP_COLUMNS = ["recall", "precision", "f1", "catalog_in_frame_recall", "catalog_in_frame_precision",
                 "catalog_in_frame_f1", "radial_std_px", "dx_mean_px", "dy_mean_px"]  # fmt: skip


def threshold_sweep(by_frame: dict, truth: pd.DataFrame, tau_px: float, min_diameter_px: float, rules: dict,
                    size: tuple[int, int], thresholds: list[float]) -> pd.DataFrame:  # fmt: skip
    """The detector's scores at each centre threshold t, from one run: its detections with a peak score >= t.
    For a one-scale CNN detector run at a threshold <= t that is what a run at t finds -- its non-maximum
    suppression lets only a stronger peak remove one -- so the knee is read off one pass of the network."""
    rows = {}
    for t in sorted(float(t) for t in thresholds):
        kept = {}
        for f, d in by_frame.items():
            if "score" not in d:
                raise ValueError(f"task.thresholds: the detector's detections have no score column (frame {f})")
            kept[f] = d[d["score"].to_numpy(float) >= t]
        m, _, _ = scores(kept, truth, tau_px, min_diameter_px, rules, size)
        rows[t] = {c: m[c] for c in SWEEP_COLUMNS}
    return pd.DataFrame.from_dict(rows, orient="index")


def run(cfg: DictConfig, tracker, split: str, tau_px: float, min_diameter_px: float, baseline: HoughDetector | None,
        min_relief: float | None, in_frame: bool, publish_dir: str | None,
        publish: bool | None = None, also: dict | None = None,
        thresholds: list[float] | None = None) -> dict[str, float]:  # fmt: skip
    # The settings and their defaults: conf/task/eval_detector.yaml; `baseline` is conf/detector/hough.yaml.
    folder, _ = dataset_folder(cfg, split)
    frames, truth = read_dataset(folder)
    images = [cv2.imread(str(folder / p), cv2.IMREAD_GRAYSCALE) for p in frames["image"]]
    detector = instantiate(cfg.detector)
    truths = [truth[truth["frame"] == f] for f in frames["frame"]]

    def timed(who):  # a detector's detections on every image, by frame, and the seconds they took
        start = time.perf_counter()
        found = who.detect(images, truths if who.needs_truth else None)
        return found, dict(zip(frames["frame"].astype(int), found, strict=True)), time.perf_counter() - start

    dets, by_frame, seconds = timed(detector)
    size = (images[0].shape[1], images[0].shape[0]) if images else (256, 256)
    rules = {"min_relief": min_relief, "in_frame": in_frame}
    if min_relief is not None and "relief" in truth and truth["relief"].isna().all():
        log.warning("%s: no crater relief in the labels (no DEM): every crater >= %g px is scored", folder,
                    min_diameter_px)  # fmt: skip
    name = group_choice("detector", "detector")
    runs = {name: (by_frame, seconds)}
    if baseline is not None and name != "hough":
        runs["hough"] = timed(baseline)[1:]
    for who, other in (also or {}).items():  # other detectors scored beside, on the same images, by their key
        if who in runs:
            raise ValueError(f"task.also.{who}: the name is taken by the detector or the baseline")
        runs[who] = timed(other)[1:]
    results, by_size, tables = {}, {}, {}
    for who, (by_frame, secs) in runs.items():
        results[who], by_size[who], tables[who] = scores(by_frame, truth, tau_px, min_diameter_px, rules, size)
        results[who]["images_per_s"] = len(images) / secs
    anatomy = {who: crater_anatomy(found, truth, tau_px, size, min_diameter_px) for who, (found, _) in runs.items()}
    for who, craters in anatomy.items():
        results[who].update({f"anatomy_{k}": v for k, v in anatomy_metrics(craters).items()})
    below = [t for t in thresholds or [] if t < getattr(detector, "center_threshold", -np.inf)]
    if below:
        log.warning("task.thresholds %s: below detector.center_threshold=%s, whose peaks alone were kept", below,
                    detector.center_threshold)  # fmt: skip
    sweep = threshold_sweep(runs[name][0], truth, tau_px, min_diameter_px, rules, size, thresholds or [])
    drawn = every_drawn_scores(cfg, split, frames, runs[name][0], tau_px, min_diameter_px, size)
    results[name].update(drawn)
    ours = results[name]
    table = pd.DataFrame(results).T
    # precision_sized: against the false alarms >= the scored size only, beside the precision over all of them
    cols = ["recall", "precision", "f1", "radial_mean_px", "radial_std_px", "precision_sized", "dx_mean_px",
            "dy_mean_px", "images_per_s"]  # fmt: skip
    rule = " and ".join(r for r, on in [("whole rim in the frame", in_frame),
                                         (f"relief >= {min_relief:g} of a fresh crater's", min_relief is not None)]
                        if on) or "all"  # fmt: skip
    fmt = lambda v: f"{v:.4f}"  # noqa: E731
    print(f"\n{split}: {len(images)} images, match within {tau_px:g} px")
    print(f"scored: {int(ours['truth'])} craters >= {min_diameter_px:g} px, {rule}")
    print(table[cols].to_string(float_format=fmt))
    print(f"\nevery catalog crater >= {min_diameter_px:g} px ({int(ours['catalog_truth'])}, seen or not):")
    print(table[[f"catalog_{c}" for c in cols[:5]]].rename(columns=lambda c: c[8:]).to_string(float_format=fmt))
    print(
        f"\nevery catalog crater >= {min_diameter_px:g} px with its whole rim in the frame "
        f"({int(ours['catalog_in_frame_truth'])}, any relief):"
    )
    print(table[[f"catalog_in_frame_{c}" for c in cols[:5]]].rename(columns=lambda c: c[17:])
          .to_string(float_format=fmt))  # fmt: skip
    if drawn:
        print(f"\nevery drawn crater >= {min_diameter_px:g} px with its whole rim in the frame, listed in the catalog "
              f"or not ({int(drawn['drawn_in_frame_truth'])}): recall {drawn['drawn_in_frame_recall']:.4f}, "
              f"precision {drawn['drawn_in_frame_precision']:.4f}")  # fmt: skip
    print(f"paper: radial mean {PAPER['radial_mean_px']} px, std {PAPER['radial_std_px']} px; "
          "targets: recall >= 0.90, precision >= 0.90, std <= 0.43 px")  # fmt: skip
    print(f"\n{name} recall by diameter (px):\n" + by_size[name].to_string(float_format=lambda v: f"{v:.3f}"))
    m = {k[8:]: v for k, v in ours.items() if k.startswith("anatomy_")}
    print(
        f"\n{name}, every catalog crater in the frame: {m['nested_fraction']:.3f} of them nested in a larger one "
        f"(recall {m['recall_nested']:.3f}; the rest {m['recall_not_nested']:.3f}); of the {int(m['misses'])} misses "
        f"{m['misses_nested_fraction']:.3f} nested, {m['misses_off_centre_fraction']:.3f} found off-centre (a free "
        f"detection within half a radius), {m['misses_unseen_fraction']:.3f} with none that near (misses.csv)"
    )
    if len(sweep):
        print(f"\n{name} at higher centre thresholds (its detections with a peak score >= t):\n"
              + sweep.to_string(float_format=fmt))  # fmt: skip
        results[name].update({f"at{t:.2f}_{c}": float(v) for t, row in sweep.iterrows() for c, v in row.items()})
    k = int(np.argmax(frames["n_craters"].to_numpy()))
    files = {"scores.csv": (table, {"index_label": "detector"}),
             "recall_by_size.csv": (pd.concat(by_size, names=["detector"]), {}),
             "misses.csv": (pd.concat({w: anatomy_bins(t) for w, t in anatomy.items()}, names=["detector"]), {}),
             "overlay.png": overlay(images[k], truth[truth["frame"] == frames["frame"].iloc[k]], dets[k]),
             "recall.png": recall_figure(tables, min_diameter_px, min_relief, anatomy)}  # fmt: skip
    if len(sweep):
        files["thresholds.csv"] = (sweep, {"index_label": "center_threshold"})
    out = publishing.publish(tracker, publish_dir, files, flag=publish)
    named = [d.assign(image=n) for d, n in zip(dets, frames["image"], strict=True) if len(d)]  # frames with some
    named = named or [dets[0].assign(image=frames["image"].iloc[0])]  # none anywhere: the empty table's columns
    tracker.log_artifact(write_nasa_csv(pd.concat(named, ignore_index=True), out / "detections.csv"))
    metrics = {f"{who}_{k}": v for who, res in results.items() for k, v in res.items()}
    return metrics
