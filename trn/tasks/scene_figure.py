"""``python -m trn.run task=scene_figure``: training scenes beside real labelled crops at matched crater sizes,
written to experiments/world/real_vs_synthetic.png (the figure behind the claim that the scenes look lunar), and
the three kinds of image -- training scenes, the default world's patches (what the Monte Carlo's detector sees),
real crops -- by their texture and shading statistics (`trn.eval.image_stats`): real_vs_synthetic_stats.png and
image_stats.csv beside it."""

from __future__ import annotations

from pathlib import Path

import numpy as np
from omegaconf import DictConfig

from trn.detect.scenes import SceneDataset, check_render_keys, scene_bank_folder
from trn.eval.image_stats import image_stats, power_spectrum
from trn.eval.labelled import labelled_images, radius, read_labels

STATS = ("spectral_slope", "fine_power_fraction", "dark_fraction", "relative_contrast")


def run(cfg: DictConfig, tracker, images: str | None = None, scene_bank: dict | None = None, n: int = 4,
        crop: int = 256, seed: int = 0, output: str | None = None, world_patches: int = 30,
        stats_crops: int = 60, scene_render: dict | None = None) -> dict[str, float]:  # fmt: skip
    import cv2
    import matplotlib.pyplot as plt

    if not images or not Path(images).is_dir():
        raise FileNotFoundError(f"task.images={images}: no such folder of labelled images")
    rng = np.random.default_rng(seed)
    bank = SceneDataset(scene_bank_folder(cfg, dict(scene_bank or {})), **check_render_keys(scene_render))
    pool = rng.choice(len(bank), size=min(len(bank), 60), replace=False)
    rendered = [bank.render(int(i), np.random.default_rng([seed, int(i)])) for i in pool]
    scene_r = np.array([np.median(c[c.relief >= 0.35].r) if (c.relief >= 0.35).any() else 0 for _, c in rendered])
    pairs = labelled_images(images)
    fig, axes = plt.subplots(2, n, figsize=(3 * n, 6.4))
    medians, used = [], []
    for k in range(n):
        img_path, lab_path = pairs[int(rng.integers(len(pairs)))]
        real = cv2.imread(str(img_path), cv2.IMREAD_GRAYSCALE)
        y0, x0 = (int(rng.integers(0, max(1, s - crop))) for s in real.shape)
        lab = read_labels(lab_path)
        inside = lab[(lab.x >= x0) & (lab.x < x0 + crop) & (lab.y >= y0) & (lab.y < y0 + crop)]
        r_real = float(np.median(radius(inside))) if len(inside) else 5.0
        j = int(np.argmin(np.abs(scene_r - r_real) + 1e9 * np.isin(np.arange(len(scene_r)), used)))
        used.append(j)
        medians.append((r_real, float(scene_r[j])))
        axes[0, k].imshow(rendered[j][0], cmap="gray")
        axes[0, k].set_title(f"synthetic, median r {scene_r[j]:.1f} px", fontsize=9)
        axes[1, k].imshow(real[y0 : y0 + crop, x0 : x0 + crop], cmap="gray")
        axes[1, k].set_title(f"{img_path.name[:11]}, median label r {r_real:.1f} px", fontsize=9)
    for ax in axes.ravel():
        ax.set_xticks([])
        ax.set_yticks([])
    fig.suptitle("Training scenes (top, random sun and sensor) beside real LRO NAC crops (bottom)", fontsize=10)
    fig.tight_layout()
    out = Path(output) if output else Path(cfg.paths.root_dir) / "experiments" / "world" / "real_vs_synthetic.png"
    out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(out, dpi=100)
    tracker.log_figure(fig, out.name)
    plt.close(fig)
    print(f"wrote {out}")
    metrics = {"median_r_real_px": float(np.mean([a for a, _ in medians])),
               "median_r_synthetic_px": float(np.mean([b for _, b in medians]))}  # fmt: skip
    kinds = {
        "training scenes": [img for img, _ in rendered],
        # their own streams: the real crops are the same whatever the other kinds' counts
        "default world patches": _world_patches(cfg, world_patches, np.random.default_rng([seed, 2])),
        "real NAC crops": _real_crops(pairs, stats_crops, crop, np.random.default_rng([seed, 1])),
    }
    metrics.update(_stats_figure(kinds, out.with_name(out.stem + "_stats.png"), tracker))
    return metrics


def _real_crops(pairs: list, n: int, crop: int, rng: np.random.Generator) -> list[np.ndarray]:
    import cv2

    images = [cv2.imread(str(p), cv2.IMREAD_GRAYSCALE) for p, _ in pairs]
    out = []
    for _ in range(n):
        img = images[int(rng.integers(len(images)))]
        y0, x0 = (int(rng.integers(0, max(1, s - crop))) for s in img.shape)
        out.append(img[y0 : y0 + crop, x0 : x0 + crop])
    return out


def _world_patches(cfg: DictConfig, n: int, rng: np.random.Generator) -> list[np.ndarray]:
    """`n` nadir patches of the configured map and camera (the default world's, as the Monte Carlo renders
    them) at places uniform over the sphere within 60 deg of the equator."""
    from hydra.utils import instantiate

    from trn.geo.cameras import nadir_pose
    from trn.geo.constants import R_MOON
    from trn.geo.frames import latlon_to_unit

    if n <= 0:
        return []
    world_map, camera = instantiate(cfg.map), instantiate(cfg.camera)
    lat = np.arcsin(rng.uniform(-np.sin(np.radians(60)), np.sin(np.radians(60)), n))
    lon = rng.uniform(-np.pi, np.pi, n)
    poses = [nadir_pose((R_MOON + 100e3) * u) for u in latlon_to_unit(lat, lon)]
    if hasattr(world_map, "prefetch"):
        world_map.prefetch(camera, poses)
    return [world_map.render(camera, p) for p in poses]


def _stats_figure(kinds: dict[str, list[np.ndarray]], out: Path, tracker) -> dict[str, float]:
    """Per kind of image: the statistics' histograms and the mean power spectrum; their medians to
    image_stats.csv beside the figure and returned as metrics."""
    import matplotlib.pyplot as plt
    import pandas as pd

    table = pd.DataFrame([{"kind": kind, **image_stats(img)} for kind, imgs in kinds.items() for img in imgs])
    fig, axes = plt.subplots(1, len(STATS) + 1, figsize=(3.2 * (len(STATS) + 1), 3.2))
    for kind, imgs in kinds.items():
        if not imgs:
            continue
        spectra = [power_spectrum(np.asarray(img, float) / max(float(np.mean(img)), 1e-9)) for img in imgs]
        n = min(len(f) for f, _ in spectra)
        axes[0].loglog(spectra[0][0][:n], np.mean([P[:n] for _, P in spectra], axis=0), label=f"{kind} ({len(imgs)})")
        for ax, stat in zip(axes[1:], STATS, strict=True):
            ax.hist(table.loc[table.kind == kind, stat].dropna(), bins=20, histtype="step", density=True, label=kind)
    axes[0].set_xlabel("cycles / px")
    axes[0].set_title("mean power spectrum (image / its mean)", fontsize=9)
    axes[0].legend(fontsize=7)
    for ax, stat in zip(axes[1:], STATS, strict=True):
        ax.set_title(stat.replace("_", " "), fontsize=9)
    fig.tight_layout()
    fig.savefig(out, dpi=100)
    tracker.log_figure(fig, out.name)
    plt.close(fig)
    medians = table.groupby("kind", sort=False)[list(STATS)].median()
    medians.to_csv(out.with_name("image_stats.csv"))
    print(medians.to_string(float_format=lambda v: f"{v:.3f}"))
    print(f"wrote {out} and {out.with_name('image_stats.csv')}")
    short = {"training scenes": "scenes", "default world patches": "world", "real NAC crops": "real"}
    return {f"{stat}_{short.get(kind, kind)}": float(medians.loc[kind, stat]) for kind in medians.index
            for stat in STATS}  # fmt: skip
