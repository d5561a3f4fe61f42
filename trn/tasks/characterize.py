"""``+experiment=characterize_6500`` (``make characterize``): the detector's error over the whole Moon,
beside the paper's numbers; its per-axis sigma is saved for the navigation experiments to use."""

from __future__ import annotations

import json
import logging
import time
from pathlib import Path

import cv2
import pandas as pd
from hydra.utils import instantiate
from omegaconf import DictConfig
from tqdm import tqdm

from trn.config import group_choice
from trn.data.cache import config_hash
from trn.data.dataset_folder import read_dataset
from trn.data.splits import dataset_folder
from trn.eval import characterize as ch
from trn.geo.cameras import nadir_pose
from trn.sim.setup import RENDER_VERSION, detector_files_key, detector_key
from trn.workflow.publish import publish

log = logging.getLogger(__name__)
PAPER = {"matches": 80293, "radial_mean_px": 0.8163, "radial_std_px": 0.4285}


def _work_folder(cfg: DictConfig, dataset: Path, n_images: int) -> Path:
    c = cfg.characterize
    det = detector_key(cfg.detector)
    key = {"dataset": dataset.name, "detector": det, "tau_px": c.get("wide_tau_px") or c.tau_px,
           "chunk_size": c.chunk_size, "n": n_images, "render": RENDER_VERSION}  # fmt: skip
    key.update(detector_files_key(det))
    return Path(cfg.paths.cache_dir) / "characterize" / f"{cfg.get('name', 'characterize')}-{config_hash(key)}"


def _detector_fn(cfg: DictConfig, folder: Path, truth: pd.DataFrame):
    detector = instantiate(cfg.detector)

    def detect(frames: pd.DataFrame) -> list[pd.DataFrame]:
        keys = frames["frame"].astype(int).tolist()
        if detector.needs_truth:
            truths = [truth[truth["frame"] == k] for k in keys]
            return detector.detect(None, truths, keys=keys)
        images = []
        for p in frames["image"]:
            im = cv2.imread(str(folder / p), cv2.IMREAD_GRAYSCALE)
            if im is None:
                raise FileNotFoundError(f"characterization image {folder / p} is missing or unreadable")
            images.append(im)
        return detector.detect(images, None, keys=keys)

    return detect


def _table(metrics: dict, seconds: float) -> pd.DataFrame:
    rows = [("matches (craters >= min size, within tau)", "matches"), ("mean radial error (px)", "radial_mean_px"),
            ("std of radial error (px)", "radial_std_px"), ("x bias (px)", "dx_mean_px"), ("y bias (px)", "dy_mean_px"),
            ("x std (px)", "dx_std_px"), ("y std (px)", "dy_std_px"), ("per-axis sigma (px)", "sigma_px"),
            ("recall", "recall"), ("false-detection rate", "false_detection_rate"), ("images", "images"),
            ("wide gate: matches", "ungated_matches"),
            ("wide gate: robust per-axis sigma (MAD, px)", "sigma_robust_px"),
            ("wide gate: per-axis RMS (px)", "sigma_ungated_px"),
            ("wide gate: beyond 2 px (fraction)", "beyond_tau_fraction"),
            ("held-out terrain: images", "held_out_images"),
            ("held-out: per-axis sigma, 2 px gate (px)", "held_out_sigma_px"),
            ("held-out: robust sigma, wide gate (px)", "held_out_sigma_robust_px"),
            ("held-out: beyond 2 px (fraction)", "held_out_beyond_tau_fraction"),
            ("held-out: recall", "held_out_recall")]  # fmt: skip
    table = pd.DataFrame([(label, metrics.get(k), PAPER.get(k, "")) for label, k in rows],
                         columns=["quantity", "trn", "paper"])  # fmt: skip
    table.loc[len(table)] = ("wall time this run (s)", seconds, "")
    return table


def run(cfg: DictConfig, tracker, shard: int | None = None, num_shards: int = 1) -> dict[str, float]:
    c = cfg.characterize
    start = time.perf_counter()
    ch.shard_chunks(0, shard, int(num_shards))  # a bad shard is refused before the dataset is built
    folder, _ = dataset_folder(cfg, c.split)
    frames, truth = read_dataset(folder)
    if c.images:
        frames = frames.iloc[: int(c.images)].reset_index(drop=True)
    work = _work_folder(cfg, folder, len(frames))
    work.mkdir(parents=True, exist_ok=True)
    spans = ch.chunks(len(frames), int(c.chunk_size))
    chunk_ids_all = ch.shard_chunks(len(spans), shard, int(num_shards))
    todo = [k for k in chunk_ids_all if not all(p.exists() for p in ch.chunk_paths(work, k))]
    log.info("characterization: %d images in %d chunks; this run: %d chunks (%d already done) -> %s",
             len(frames), len(spans), len(chunk_ids_all), len(chunk_ids_all) - len(todo), work)  # fmt: skip
    detect = _detector_fn(cfg, folder, truth)
    # Matched in the wide gate, scored in both: the tight one (the paper's 2 px, what R has used) and the wide.
    gate = float(c.get("wide_tau_px") or c.tau_px)
    for k in tqdm(todo, desc="characterize", unit="chunk"):
        s, e = spans[k]
        ch.run_chunk(work, k, frames.iloc[s:e], truth, detect, gate)
    seconds = time.perf_counter() - start
    loaded = ch.load_chunks(work, len(spans))
    tracker.set_tags({"characterize.work": str(work), "characterize.shard": f"{shard}/{num_shards}"})
    if loaded is None:
        have = sum(all(p.exists() for p in ch.chunk_paths(work, k)) for k in range(len(spans)))
        print(f"shard {shard}/{num_shards}: {len(chunk_ids_all)} chunks done; {have} of {len(spans)} chunks present. "
              "Run the other shards, or once without characterize.shard, to merge.")  # fmt: skip
        return {"chunks_done": float(have), "chunks_total": float(len(spans)), "seconds": seconds}

    wide_craters, wide_images = loaded
    craters, images = ch.gated(wide_craters, wide_images, float(c.tau_px))
    min_d = float(c.min_diameter_px)
    metrics = ch.statistics(craters, images, min_d)
    metrics.update(ch.ungated_statistics(wide_craters, min_d, float(c.tau_px)))
    metrics["wide_tau_px"] = gate
    # The same on the held-out terrain alone (no ground shared with a training image), beside the whole.
    train = instantiate(cfg.data.datasets[c.get("training_split", "train")])
    keep = ch.held_out(frames, train, instantiate(cfg.camera).footprint_radius(nadir_pose(frames[["x", "y", "z"]]
                                                                                .to_numpy(float)[0]))[1])  # fmt: skip
    held = set(frames.loc[keep, "frame"].astype(int))
    h_craters, h_images = (t[t["frame"].isin(held)] for t in (craters, images))
    held_metrics = ch.statistics(h_craters, h_images, min_d)
    held_metrics.update(ch.ungated_statistics(wide_craters[wide_craters["frame"].isin(held)], min_d, float(c.tau_px)))
    metrics.update({f"held_out_{k}": v for k, v in held_metrics.items()})
    metrics["seconds"] = seconds
    table = _table(metrics, seconds)
    which = group_choice("detector", "detector")
    print(f"\ncharacterization: {len(frames)} images, detector={which}, match within {c.tau_px} px, "
          f"craters >= {min_d:g} px")  # fmt: skip
    print(table.to_string(index=False, float_format=lambda v: f"{v:.4f}" if abs(v) < 100 else f"{v:,.0f}"))
    parts = ch.breakdowns(craters, images, frames, min_d)
    for name, df in parts.items():
        print(f"\nby {name}:\n" + df.to_string(float_format=lambda v: f"{v:.4f}"))
    fig = ch.error_figure(craters, min_d, f"sensor characterization: {len(frames):,} images")
    sigma = {"sigma_px": metrics["sigma_px"], "radial_mean_px": metrics["radial_mean_px"],
             "radial_std_px": metrics["radial_std_px"], "matches": int(metrics["matches"]),
             "images": int(metrics["images"]), "tau_px": float(c.tau_px), "min_diameter_px": min_d,
             "sigma_robust_px": metrics["sigma_robust_px"], "sigma_ungated_px": metrics["sigma_ungated_px"],
             "beyond_2px_fraction": metrics["beyond_tau_fraction"], "wide_tau_px": gate,
             "held_out_images": int(metrics["held_out_images"]), "held_out_sigma_px": metrics["held_out_sigma_px"],
             "held_out_sigma_robust_px": metrics["held_out_sigma_robust_px"],
             "held_out_beyond_2px_fraction": metrics["held_out_beyond_tau_fraction"],
             "error_correlation_time_s": "measured along navigation tracks: experiments/mc_5km/metrics.json",
             "mlflow_run_id": tracker.run_id, "work": work.name}  # fmt: skip
    files = {"summary.csv": table, **{f"by_{n}.csv": (df, {"index": True}) for n, df in parts.items()},
             "sigma.json": json.dumps(sigma, indent=2) + "\n", "errors.png": fig}  # fmt: skip
    publish(tracker, c.publish_dir, files, flag=c.get("publish"), flag_key="characterize.publish")
    return metrics
