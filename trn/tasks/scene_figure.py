"""``python -m trn.run task=scene_figure``: training scenes beside real labelled crops at matched crater sizes,
written to experiments/world/real_vs_synthetic.png (the figure behind the claim that the scenes look lunar)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
from omegaconf import DictConfig

from trn.detect.scenes import SceneDataset, scene_bank_folder
from trn.eval.labelled import labelled_images, radius, read_labels


def run(cfg: DictConfig, tracker, images: str | None = None, scene_bank: dict | None = None, n: int = 4,
        crop: int = 256, seed: int = 0, output: str | None = None) -> dict[str, float]:  # fmt: skip
    import cv2
    import matplotlib.pyplot as plt

    if not images or not Path(images).is_dir():
        raise FileNotFoundError(f"task.images={images}: no such folder of labelled images")
    rng = np.random.default_rng(seed)
    bank = SceneDataset(scene_bank_folder(cfg, dict(scene_bank or {})))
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
    return {"median_r_real_px": float(np.mean([a for a, _ in medians])),
            "median_r_synthetic_px": float(np.mean([b for _, b in medians]))}  # fmt: skip
