"""Domain-randomised training data from local synthetic scenes (`trn.world.scene`).

A *scene bank* is a cached folder of height fields, albedo maps and crater tables (the slow part, built once
with a process pool and a progress bar). `SceneDataset` renders each bank scene anew every time it is drawn:
a random sun (any azimuth, low to moderate elevation), a random sensor (`trn.world.sensor`: blur, shot and
read noise, offset, gamma, 8 bits), the pipeline's percentile stretch, random flips. So the network never
sees the same image twice and cannot learn one illumination or one camera.

Targets (the `centernet` head of `trn.detect.model`): a rim mask, a centre heatmap (a Gaussian of
sigma = clip(sigma_frac x r, min_sigma, max_sigma) per crater, peak 1 at the sub-pixel centre; max_sigma caps
the width of a large crater's peak, whose broad default r / 5 leaves its centre loosely placed), the log-radius
at each crater's heatmap support, a loss weight that is 0 around ambiguous craters (relief between
`ignore_relief` and `min_relief`), which are neither craters to find nor background to suppress, and the
offset (dx, dy) from each pixel of that support to the crater's centre (CenterNet's offset regression, here
over the whole peak: a broad peak's maximum is a loose centre, the offset read around it a vote for the true one).
"""

from __future__ import annotations

import multiprocessing as mp
from dataclasses import replace
from pathlib import Path

import cv2
import numpy as np
import pandas as pd
import pytorch_lightning as pl
import torch
from torch.utils.data import DataLoader, Dataset
from tqdm import tqdm

from trn.data.maps import normalize_percentile
from trn.detect.datasets import to_tensors
from trn.world.scene import Scene, add_fresh_small_craters, make_scene, self_affine_surface, shade_scene
from trn.world.sensor import PSF_SIGMA_RANGE_PX, expose, random_sensor


def _make_one(args) -> None:
    folder, seed, size = args
    sc = make_scene(np.random.default_rng(seed), size=size)
    np.savez(folder / f"{seed:06d}.npz", height=sc.height.astype(np.float32), albedo=sc.albedo.astype(np.float16))
    sc.craters.assign(scale_m=sc.scale_m).to_parquet(folder / f"{seed:06d}.parquet")


def build_scene_bank(folder: str | Path, n: int, seed: int = 0, size: int = 256, workers: int = 2) -> Path:
    """Write n scenes (seeds seed .. seed + n - 1) into folder; scenes already there are kept (resumable)."""
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    todo = [(folder, s, size) for s in range(seed, seed + n) if not (folder / f"{s:06d}.parquet").is_file()]
    if todo:
        ctx = mp.get_context("spawn")
        with ctx.Pool(max(1, workers)) as pool:
            for _ in tqdm(pool.imap_unordered(_make_one, todo, chunksize=4), total=len(todo), desc="scene bank",
                          unit="scene"):  # fmt: skip
                pass
    return folder


def shadowed_fraction(shadow: np.ndarray, craters: pd.DataFrame) -> np.ndarray:
    """Fraction of each crater's rim circle (24 points at r, 1.15 r) in cast shadow."""
    if not len(craters):
        return np.zeros(0)
    H, W = shadow.shape
    ang = np.linspace(0, 2 * np.pi, 24, endpoint=False)
    x0, y0, r = (craters[c].to_numpy(float)[:, None] for c in ("x", "y", "r"))
    frac = []
    for k in (1.0, 1.15):
        px = np.clip(np.rint(x0 + k * r * np.cos(ang)), 0, W - 1).astype(int)
        py = np.clip(np.rint(y0 + k * r * np.sin(ang)), 0, H - 1).astype(int)
        frac.append(shadow[py, px].mean(axis=1))
    return np.maximum(*frac)


SCENE_VERSION = 1  # bump when trn.world.scene changes what a seed draws


def scene_bank_folder(cfg, bank: dict) -> Path:
    """The scene bank of a config (`task.scene_bank`: n, seed, size, workers), under paths.cache_dir/scenes keyed
    by its content, built if incomplete (resumable: finished scenes are kept). `folder`: use that bank as it is."""
    from trn.data.cache import config_hash

    n, seed, size = int(bank.get("n", 3000)), int(bank.get("seed", 0)), int(bank.get("size", 256))
    if bank.get("folder"):
        folder = Path(bank["folder"])
        if not any(folder.glob("*.parquet")):
            raise FileNotFoundError(f"task.scene_bank.folder={folder}: no scenes there")
        return folder
    key = config_hash({"n": n, "seed": seed, "size": size, "version": SCENE_VERSION})
    folder = Path(cfg.paths.cache_dir) / "scenes" / f"bank-{key}"
    if not (folder / ".complete").is_file():
        build_scene_bank(folder, n, seed, size, int(bank.get("workers", 2)))
        (folder / ".complete").write_text(f"{n} scenes, seed {seed}, size {size}, version {SCENE_VERSION}\n")
    return folder


def scene_targets(craters: pd.DataFrame, shape: tuple[int, int], min_relief: float = 0.35,
                  ignore_relief: float = 0.15, max_shadowed: float = 0.6, min_radius: float = 2.5,
                  min_sigma: float = 1.0, sigma_frac: float = 0.2, max_sigma: float | None = None,
                  ) -> dict[str, np.ndarray]:  # fmt: skip
    """Rim mask, centre heatmap, log-radius, loss weight and centre offset (dx, dy: from each pixel to the
    centre of the crater whose Gaussian is largest there, in pixels) -- float32 (H, W) each -- for a crater
    table (x, y, r, relief) in pixels. The heatmap's Gaussians have sigma = clip(sigma_frac x r, min_sigma,
    max_sigma)."""
    H, W = shape
    heat = np.zeros(shape, np.float32)
    logr = np.zeros(shape, np.float32)
    dx, dy = np.zeros(shape, np.float32), np.zeros(shape, np.float32)
    weight = np.ones(shape, np.float32)
    rim = np.zeros(shape, np.uint8)
    c = craters[craters["r"] >= min_radius]
    dark = c["shadowed"].to_numpy() > max_shadowed if "shadowed" in c else np.zeros(len(c), bool)
    labelled = c[(c["relief"] >= min_relief) & ~dark]  # a crater whose rim lies in a cast shadow is unseen
    for row in c[(c["relief"] >= ignore_relief) & ((c["relief"] < min_relief) | dark)].itertuples():
        cv2.circle(weight, (int(round(row.x)), int(round(row.y))), int(max(2, row.r / 2)), 0.0, -1)
    if len(labelled):  # all Gaussians at once: (pixel, value, log r) triples, assigned in increasing value
        x, y, r = (labelled[k].to_numpy(float) for k in ("x", "y", "r"))
        sigma = np.clip(sigma_frac * r, min_sigma, np.inf if max_sigma is None else max_sigma)
        half = np.ceil(3 * sigma).astype(int)
        idx, val, lr, ox_, oy_ = [], [], [], [], []
        for w in np.unique(half):
            sel = half == w
            oy, ox = np.mgrid[-w : w + 1, -w : w + 1]
            px = np.rint(x[sel])[:, None].astype(int) + ox.ravel()[None, :]
            py = np.rint(y[sel])[:, None].astype(int) + oy.ravel()[None, :]
            g = np.exp(-((px - x[sel][:, None]) ** 2 + (py - y[sel][:, None]) ** 2) / (2 * sigma[sel][:, None] ** 2))
            ok = (px >= 0) & (px < W) & (py >= 0) & (py < H)
            idx.append((py * W + px)[ok])
            val.append(g[ok])
            lr.append(np.broadcast_to(np.log(r[sel])[:, None], g.shape)[ok])
            ox_.append((x[sel][:, None] - px)[ok])
            oy_.append((y[sel][:, None] - py)[ok])
        idx, val, lr = np.concatenate(idx), np.concatenate(val).astype(np.float32), np.concatenate(lr)
        order = np.argsort(val, kind="stable")
        heat.ravel()[idx[order]] = val[order]  # the largest value at a pixel is assigned last and stays
        logr.ravel()[idx[order]] = lr[order]
        dx.ravel()[idx[order]] = np.concatenate(ox_)[order]
        dy.ravel()[idx[order]] = np.concatenate(oy_)[order]
        weight[heat > 0.05] = 1.0
        for row in labelled.itertuples():
            cv2.circle(rim, (int(round(row.x * 8)), int(round(row.y * 8))), int(round(row.r * 8)), 255, 1,
                       cv2.LINE_AA, 3)  # fmt: skip
    return {"rim": rim.astype(np.float32) / 255.0, "heat": heat, "logr": logr, "weight": weight, "dx": dx, "dy": dy}


class SceneDataset(Dataset):
    """Samples {image (3, H, W), mask (6, H, W): rim, heat, logr, weight, dx, dy} from a scene bank, each
    rendered under a fresh random sun and sensor (seeded by index and epoch draw, so runs repeat)."""

    def __init__(self, folder: str | Path, files: list[str] | None = None, elevation_deg: tuple = (5.0, 55.0),
                 min_relief: float = 0.35, ignore_relief: float = 0.15, seed: int = 0,
                 fixed: bool = False, fresh_probability: float = 0.8, elevation_power: float = 1.3,
                 fill: tuple = (0.01, 0.12), targets: dict | None = None, texture: tuple = (0.0, 0.0),
                 texture_hurst: float = 0.3, psf_sigma_px: tuple = PSF_SIGMA_RANGE_PX):  # fmt: skip
        self.folder = Path(folder)
        unknown = sorted(set(targets or {}) - TARGET_KEYS)
        if unknown:
            raise ValueError(f"task.scene_targets: unknown key(s) {unknown}; expected some of {sorted(TARGET_KEYS)}")
        self.targets = dict(targets or {})  # scene_targets' heatmap widths: sigma_frac, min_sigma, max_sigma
        self.files = sorted(p.stem for p in self.folder.glob("*.parquet")) if files is None else list(files)
        if not self.files:
            raise FileNotFoundError(f"{self.folder}: no scenes (build the bank with build_scene_bank)")
        lo, hi = (float(v) for v in elevation_deg)
        if not 0 < lo <= hi < 90:
            raise ValueError(f"elevation_deg={list(elevation_deg)}: expected 0 < low <= high < 90 (degrees)")
        if not 0 <= float(fill[0]) <= float(fill[1]) < 1:
            raise ValueError(f"fill={list(fill)}: expected 0 <= low <= high < 1 (shadow brightness, sky + terrain)")
        self.elevation_deg, self.min_relief, self.ignore_relief = (lo, hi), min_relief, ignore_relief
        self.seed, self.fixed, self.fresh_probability = seed, fixed, fresh_probability
        # elevation = low + (high - low) u^power: power > 1 draws low suns (long shadows) more often
        self.elevation_power, self.fill = float(elevation_power), (float(fill[0]), float(fill[1]))
        # texture: the RMS slope range (px/px) of a self-affine roughness of Hurst exponent texture_hurst added to
        # the height field at each rendering -- the texture under a few pixels (sub-resolution craters, regolith)
        # that the bank's height fields lack (experiments/world/README.md measures it); (0, 0): none
        self.texture, self.texture_hurst = (float(texture[0]), float(texture[1])), float(texture_hurst)
        if not 0 <= self.texture[0] <= self.texture[1]:
            raise ValueError(f"texture={list(texture)}: expected 0 <= low <= high (RMS slope, px/px)")
        if not 0 < self.texture_hurst < 1:
            raise ValueError(f"texture_hurst={texture_hurst}: expected a Hurst exponent in (0, 1)")
        self.psf_sigma_px = (float(psf_sigma_px[0]), float(psf_sigma_px[1]))  # the sensor's blur range (px)
        if not 0 <= self.psf_sigma_px[0] <= self.psf_sigma_px[1]:
            raise ValueError(f"psf_sigma_px={list(psf_sigma_px)}: expected 0 <= low <= high (px)")

    def __len__(self) -> int:
        return len(self.files)

    def render(self, i: int, rng: np.random.Generator) -> tuple[np.ndarray, pd.DataFrame]:
        stem = self.files[i]
        arrays = np.load(self.folder / f"{stem}.npz")
        craters = pd.read_parquet(self.folder / f"{stem}.parquet")
        sc = Scene(arrays["height"], arrays["albedo"].astype(np.float32), craters, float(craters["scale_m"].iloc[0])
                   if len(craters) else 100.0)  # fmt: skip
        if rng.uniform() < self.fresh_probability:  # young small craters, drawn anew at each rendering
            sc = add_fresh_small_craters(sc, rng, density=float(np.exp(rng.uniform(np.log(0.5), np.log(4.0)))))
        if self.texture[1] > 0:  # drawn only when asked: the default renderings stay as they were
            rough = self_affine_surface(rng, sc.height.shape[0], self.texture_hurst, rng.uniform(*self.texture))
            sc = replace(sc, height=sc.height + rough.astype(sc.height.dtype))
        lo, hi = self.elevation_deg
        el = lo + (hi - lo) * rng.uniform() ** self.elevation_power  # low sun more often: the strongest cue
        radiance, shadow = shade_scene(sc, rng.uniform(0, 360), el, fill=rng.uniform(*self.fill),
                                       penumbra_px=rng.uniform(0.3, 1.2), return_shadow=True)  # fmt: skip
        counts = expose(radiance, rng, **random_sensor(rng, self.psf_sigma_px))
        craters = craters.assign(shadowed=shadowed_fraction(shadow, craters))
        return normalize_percentile(counts.astype(np.float32)), craters

    def __getitem__(self, i: int) -> dict:
        if self.fixed:  # validation: the same rendering every time
            rng = np.random.default_rng([self.seed, i])
        else:
            rng = np.random.default_rng([self.seed, i, torch.randint(0, 2**31 - 1, ()).item()])
        image, craters = self.render(i, rng)
        t = scene_targets(craters, image.shape, self.min_relief, self.ignore_relief, **self.targets)
        return centernet_sample(image, t, None if self.fixed else rng)


def centernet_sample(image: np.ndarray, targets: dict[str, np.ndarray], rng: np.random.Generator | None = None) -> dict:
    """{image (3, H, W), mask (6, H, W): rim, heat, logr, weight, dx, dy} from an image and its `scene_targets`;
    with rng, mirrored left-right and up-down, each with probability 1/2 (image and targets alike; a mirror
    also turns the offset's sign along its axis)."""
    target = np.stack([targets[k] for k in ("rim", "heat", "logr", "weight", "dx", "dy")])
    if rng is not None:
        if rng.uniform() < 0.5:
            image, target = image[:, ::-1], target[:, :, ::-1] * MIRROR_X
        if rng.uniform() < 0.5:
            image, target = image[::-1], target[:, ::-1] * MIRROR_Y
    out = to_tensors(np.ascontiguousarray(image))
    out["mask"] = torch.from_numpy(np.ascontiguousarray(target))
    return out


#: the sign each target channel takes under a left-right / up-down mirror (only the offset's own axis turns)
MIRROR_X = np.array([1, 1, 1, 1, -1, 1], np.float32)[:, None, None]
MIRROR_Y = np.array([1, 1, 1, 1, 1, -1], np.float32)[:, None, None]


RENDER_KEYS = {"elevation_deg", "elevation_power", "fill", "fresh_probability", "texture", "texture_hurst",
               "psf_sigma_px"}  # fmt: skip


def check_render_keys(render: dict | None) -> dict:
    """`task.scene_render` as SceneDataset keywords; an unknown key is named."""
    unknown = sorted(set(render or {}) - RENDER_KEYS)
    if unknown:
        raise ValueError(f"task.scene_render: unknown key(s) {unknown}; expected some of {sorted(RENDER_KEYS)}")
    return dict(render or {})


TARGET_KEYS = {"sigma_frac", "min_sigma", "max_sigma"}


class SceneDataModule(pl.LightningDataModule):
    """Lightning data module over a scene bank: a seeded `val_fraction` of the scenes, rendered once and
    the same every epoch, for validation; the rest rendered anew each draw."""

    def __init__(self, folder: str | Path, val_fraction: float = 0.05, batch_size: int = 8, num_workers: int = 0,
                 seed: int = 0, min_relief: float = 0.35, ignore_relief: float = 0.15,
                 render: dict | None = None, targets: dict | None = None):  # fmt: skip
        super().__init__()
        self.folder, self.val_fraction, self.batch_size = Path(folder), val_fraction, batch_size
        self.num_workers, self.seed = num_workers, seed
        # render: the sun, shadow, texture and blur draws (SceneDataset's keywords in RENDER_KEYS)
        self.relief = {"min_relief": min_relief, "ignore_relief": ignore_relief, **check_render_keys(render)}
        if targets:  # the heatmap's widths (scene_targets: sigma_frac, min_sigma, max_sigma)
            self.relief["targets"] = dict(targets)

    def setup(self, stage: str | None = None) -> None:
        files = sorted(p.stem for p in self.folder.glob("*.parquet"))
        if not files:
            raise FileNotFoundError(f"{self.folder}: an empty scene bank")
        order = np.random.default_rng(self.seed).permutation(len(files))
        n_val = max(1, int(round(self.val_fraction * len(files))))
        val = [files[i] for i in sorted(order[:n_val])]
        train = [files[i] for i in sorted(order[n_val:])]
        self.train_set = SceneDataset(self.folder, train, seed=self.seed, **self.relief)
        self.val_set = SceneDataset(self.folder, val, seed=self.seed + 1, fixed=True, **self.relief)

    def train_dataloader(self) -> DataLoader:
        return DataLoader(self.train_set, batch_size=self.batch_size, shuffle=True, drop_last=True,
                          num_workers=self.num_workers, persistent_workers=self.num_workers > 0)  # fmt: skip

    def val_dataloader(self) -> DataLoader:
        return DataLoader(self.val_set, batch_size=self.batch_size, num_workers=0)
