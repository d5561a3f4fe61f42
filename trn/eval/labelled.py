"""Scoring detections against labelled images: label files in three formats, the one-to-one matching rule of
the DeepMoon / PyCDA evaluations, precision / recall / F1 by size, centre and radius errors, and the NASA
Lunar Crater Detection Challenge's ellipse score.

Label formats (one file per image, or one CSV with an image column), all read into x, y, a, b, theta_deg:
- CraterDANet boxes: header `ID,X,Y,W,H,C_X,CY` (comma or tab): box corner X, Y and size W, H, centre C_X, CY;
  a circle of radius (W + H) / 4 at the centre.
- NASA challenge ellipses (also trn's own `detections.csv`): ellipseCenterX(px), ellipseCenterY(px),
  ellipseSemimajor(px), ellipseSemiminor(px), ellipseRotation(deg), inputImage[, score].

Matching rule (`match_craters`): a label of radius r is found by a detection whose centre lies within
`center_frac` x r of its centre and whose radius is within `radius_frac` x r of r; one-to-one, labels taken
largest first, each taking the nearest unused detection that qualifies. Scored: labels and detections with
r_min <= r <= r_max (both sides filtered before matching). Precision = matched detections / detections in the
window; recall = matched labels / labels in it.

NASA challenge score (`challenge_score`): the Gaussian-angle distance between ellipses (Christian, Derksen &
Watkins 2021, "Lunar crater identification in digital images"), the angle between the two ellipses seen as
unnormalised Gaussians exp(-x^T Y x / 2), Y = R diag(a^-2, b^-2) R^T:
    d_GA = arccos( 4 sqrt(|Y_i||Y_j|) / |Y_i + Y_j| * exp(-1/2 dy^T Y_i (Y_i + Y_j)^-1 Y_j dy) ).
A prediction matches a label when xi^2 = d_GA^2 / sigma^2 < 13.277 (the chi-square 99 % point for 4 degrees of
freedom), with sigma = 0.85 / sqrt(a b) x 0.07 min(a, b) (the first-order d_GA spread of a label whose centre
is uncertain by 7 % of its semi-minor axis). Per image: sum over matches of (1 - d_GA / pi) / N_pred x
min(1, TP / min(10, N_label)); averaged over images, x 100.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import numpy as np
import pandas as pd

from trn.data.catalog.loaders import NASA_COLUMNS

ELLIPSE = ["x", "y", "a", "b", "theta_deg"]
BOX_COLUMNS = ["ID", "X", "Y", "W", "H", "C_X", "CY"]
XI2_THRESHOLD = 13.277
NASA_SIGMA_FRACTION = 0.07


class LabelFormatError(ValueError):
    """A label file that cannot be read; names the file, row and column."""


def _check_numeric(df: pd.DataFrame, cols: Sequence[str], path: Path, first_line: int = 2) -> None:
    for c in cols:
        v = pd.to_numeric(df[c], errors="coerce")
        bad = np.flatnonzero(v.isna().to_numpy() | ~np.isfinite(v.to_numpy(dtype=float, na_value=np.nan)))
        if len(bad):
            row = int(bad[0])
            raise LabelFormatError(f"{path}: line {row + first_line}, column {c!r}: not a finite number "
                                   f"({df[c].iloc[row]!r}); {len(bad)} bad row(s) in that column")  # fmt: skip


def read_labels(path: str | Path) -> pd.DataFrame:
    """Craters of one label file (either format) as x, y, a, b, theta_deg (+ image, score when present)."""
    path = Path(path)
    try:
        head = path.read_text(errors="replace").splitlines()[:1]
    except OSError as exc:
        raise LabelFormatError(f"{path}: unreadable ({exc})") from exc
    if not head:
        raise LabelFormatError(f"{path}: empty file (expected a header line)")
    sep = "\t" if "\t" in head[0] else ","
    try:
        df = pd.read_csv(path, sep=sep, dtype=str, skipinitialspace=True)
    except Exception as exc:  # pandas' parser errors name the line
        raise LabelFormatError(f"{path}: not a CSV table ({exc})") from exc
    df.columns = [c.strip() for c in df.columns]
    if set(BOX_COLUMNS) <= set(df.columns):
        _check_numeric(df, ["W", "H", "C_X", "CY"], path)
        w, h = df["W"].astype(float), df["H"].astype(float)
        r = (w + h) / 4.0
        out = pd.DataFrame({"x": df["C_X"].astype(float), "y": df["CY"].astype(float), "a": r, "b": r,
                            "theta_deg": 0.0})  # fmt: skip
        bad = np.flatnonzero((w <= 0) | (h <= 0))
        if len(bad):
            raise LabelFormatError(f"{path}: line {int(bad[0]) + 2}: box width/height must be > 0")
        return out
    nasa = NASA_COLUMNS[:5]
    if set(nasa) <= set(df.columns):
        _check_numeric(df, nasa, path)
        out = pd.DataFrame({k: df[c].astype(float) for k, c in zip(ELLIPSE, nasa, strict=True)})
        if "inputImage" in df:
            out["image"] = df["inputImage"].astype(str)
        if "score" in df:
            out["score"] = pd.to_numeric(df["score"], errors="coerce")
        bad = np.flatnonzero((out["a"] <= 0) | (out["b"] <= 0))
        if len(bad):
            raise LabelFormatError(f"{path}: line {int(bad[0]) + 2}: semi-axes must be > 0")
        return out
    raise LabelFormatError(f"{path}: unknown label format: header {list(df.columns)}; expected the CraterDANet "
                           f"box columns {BOX_COLUMNS} or the NASA ellipse columns {nasa}")  # fmt: skip


def radius(df: pd.DataFrame) -> np.ndarray:
    """A crater's radius (px): the mean of its semi-axes."""
    return 0.5 * (df["a"].to_numpy(float) + df["b"].to_numpy(float))


def match_craters(labels: pd.DataFrame, dets: pd.DataFrame, center_frac: float = 0.5, radius_frac: float = 0.5,
                  ) -> tuple[np.ndarray, np.ndarray]:  # fmt: skip
    """One-to-one matches (label index, detection index) under the rule in the module docstring."""
    if not len(labels) or not len(dets):
        return np.zeros(0, int), np.zeros(0, int)
    from scipy.spatial import cKDTree

    lx, ly, lr = labels["x"].to_numpy(float), labels["y"].to_numpy(float), radius(labels)
    dx, dy, dr = dets["x"].to_numpy(float), dets["y"].to_numpy(float), radius(dets)
    tree = cKDTree(np.c_[dx, dy])
    used = np.zeros(len(dets), bool)
    li, di = [], []
    for i in np.argsort(-lr, kind="stable"):
        cand = np.asarray(tree.query_ball_point([lx[i], ly[i]], center_frac * lr[i]), int)
        if not len(cand):
            continue
        cand = cand[~used[cand] & (np.abs(dr[cand] - lr[i]) <= radius_frac * lr[i])]
        if not len(cand):
            continue
        j = cand[np.argmin(np.hypot(dx[cand] - lx[i], dy[cand] - ly[i]))]
        used[j] = True
        li.append(i)
        di.append(j)
    return np.asarray(li, int), np.asarray(di, int)


def _ellipse_matrix(a, b, theta_deg) -> np.ndarray:
    t = np.radians(theta_deg)
    c, s = np.cos(t), np.sin(t)
    R = np.stack([np.stack([c, -s], -1), np.stack([s, c], -1)], -2)
    D = np.zeros(np.shape(a) + (2, 2))
    D[..., 0, 0], D[..., 1, 1] = 1.0 / np.square(a), 1.0 / np.square(b)
    return R @ D @ np.swapaxes(R, -1, -2)


def gaussian_angle(e1: pd.DataFrame | dict, e2: pd.DataFrame | dict) -> np.ndarray:
    """d_GA (radians) between ellipses e1[i] and e2[i] (columns x, y, a, b, theta_deg; broadcastable)."""
    Y1 = _ellipse_matrix(np.asarray(e1["a"], float), np.asarray(e1["b"], float), np.asarray(e1["theta_deg"], float))
    Y2 = _ellipse_matrix(np.asarray(e2["a"], float), np.asarray(e2["b"], float), np.asarray(e2["theta_deg"], float))
    d = np.stack([np.asarray(e1["x"], float) - np.asarray(e2["x"], float),
                  np.asarray(e1["y"], float) - np.asarray(e2["y"], float)], -1)  # fmt: skip
    S = Y1 + Y2
    coef = 4.0 * np.sqrt(np.linalg.det(Y1) * np.linalg.det(Y2)) / np.linalg.det(S)
    M = Y1 @ np.linalg.solve(S, Y2)
    quad = np.einsum("...i,...ij,...j->...", d, M, d)
    return np.arccos(np.clip(coef * np.exp(-0.5 * quad), -1.0, 1.0))


def challenge_image_score(labels: pd.DataFrame, dets: pd.DataFrame) -> float:
    """The NASA challenge's per-image score in [0, 1] (see the module docstring)."""
    if not len(dets) or not len(labels):
        return 0.0
    fitted = dets[np.isfinite(dets[ELLIPSE].to_numpy(float)).all(axis=1)]  # a centre without an ellipse matches none
    if not len(fitted):
        return 0.0
    L = {k: labels[k].to_numpy(float)[:, None] for k in ELLIPSE}
    P = {k: fitted[k].to_numpy(float)[None, :] for k in ELLIPSE}
    dga = gaussian_angle(L, P)  # (labels, predictions)
    a, b = L["a"], L["b"]
    sigma = 0.85 / np.sqrt(a * b) * NASA_SIGMA_FRACTION * np.minimum(a, b)
    ok = (dga / sigma) ** 2 < XI2_THRESHOLD
    li, pj = np.nonzero(ok)
    order = np.argsort(dga[li, pj], kind="stable")
    used_l, used_p, quality = set(), set(), 0.0
    for k in order:  # greedy one-to-one, best d_GA first
        i, j = int(li[k]), int(pj[k])
        if i in used_l or j in used_p:
            continue
        used_l.add(i)
        used_p.add(j)
        quality += 1.0 - dga[i, j] / np.pi
    tp = len(used_l)
    return float(quality / len(dets) * min(1.0, tp / min(10, len(labels))))


DEFAULT_BINS = (6.0, 10.0, 20.0, 60.0)


def score_image(labels: pd.DataFrame, dets: pd.DataFrame, r_min: float = 6.0, r_max: float = 60.0,
                center_frac: float = 0.5, radius_frac: float = 0.5, bins: Sequence[float] = DEFAULT_BINS,
                challenge: bool = True) -> tuple[dict, pd.DataFrame]:  # fmt: skip
    """Counts for one image (tp, n_labels, n_dets, per radius bin, centre / radius errors of matches) and the
    matched pairs table (label and detection x, y, r). challenge=False: no NASA challenge score (NaN; it
    compares every label with every detection, the slow part of scoring many variants)."""
    lab = labels[(radius(labels) >= r_min) & (radius(labels) <= r_max)].reset_index(drop=True)
    det = dets[(radius(dets) >= r_min) & (radius(dets) <= r_max)].reset_index(drop=True)
    li, di = match_craters(lab, det, center_frac, radius_frac)
    lr, dr = radius(lab), radius(det)
    pairs = pd.DataFrame({"label_x": lab["x"].to_numpy()[li], "label_y": lab["y"].to_numpy()[li], "label_r": lr[li],
                          "det_x": det["x"].to_numpy()[di], "det_y": det["y"].to_numpy()[di],
                          "det_r": dr[di]})  # fmt: skip
    out = {"tp": len(li), "n_labels": len(lab), "n_dets": len(det)}
    edges = list(bins)
    for lo, hi in zip(edges[:-1], edges[1:], strict=True):
        in_l = (lr >= lo) & (lr < hi) if hi < edges[-1] else (lr >= lo) & (lr <= hi)
        in_d = (dr >= lo) & (dr < hi) if hi < edges[-1] else (dr >= lo) & (dr <= hi)
        key = f"{lo:g}-{hi:g}"
        out[f"labels_{key}"] = int(in_l.sum())
        out[f"found_{key}"] = int(in_l[li].sum())
        out[f"dets_{key}"] = int(in_d.sum())
        out[f"correct_{key}"] = int(in_d[di].sum())
    out["challenge_score"] = challenge_image_score(labels, dets) if challenge else float("nan")
    return out, pairs


def pooled_metrics(per_image: pd.DataFrame, pairs: pd.DataFrame, bins: Sequence[float] = DEFAULT_BINS) -> dict:
    """Precision, recall, F1 pooled over images (and per radius bin), centre / radius errors of the matches,
    and the challenge score averaged over images (x 100)."""

    def prf(tp_d, n_d, tp_l, n_l):
        p = tp_d / n_d if n_d else 0.0
        r = tp_l / n_l if n_l else 0.0
        return p, r, (2 * p * r / (p + r) if p + r > 0 else 0.0)

    tp, nl, nd = (float(per_image[c].sum()) for c in ("tp", "n_labels", "n_dets"))
    p, r, f1 = prf(tp, nd, tp, nl)
    m = {"precision": p, "recall": r, "f1": f1, "labels": nl, "detections": nd, "matched": tp}
    edges = list(bins)
    for lo, hi in zip(edges[:-1], edges[1:], strict=True):
        key = f"{lo:g}-{hi:g}"
        bp, br, bf = prf(*(float(per_image[f"{c}_{key}"].sum()) for c in ("correct", "dets", "found", "labels")))
        m.update({f"precision_r{key}": bp, f"recall_r{key}": br, f"f1_r{key}": bf})
    if len(pairs):
        err = np.hypot(pairs["det_x"] - pairs["label_x"], pairs["det_y"] - pairs["label_y"])
        rel = (pairs["det_r"] - pairs["label_r"]) / pairs["label_r"]
        m.update({"center_error_px_mean": float(err.mean()), "center_error_px_std": float(err.std(ddof=0)),
                  "center_error_rel_mean": float((err / pairs["label_r"]).mean()),
                  "radius_error_rel_mean": float(rel.mean()),
                  "radius_error_rel_abs_mean": float(rel.abs().mean())})  # fmt: skip
    m["challenge_score"] = 100.0 * float(per_image["challenge_score"].mean()) if len(per_image) else 0.0
    return m


LABEL_SUFFIXES = (".txt", ".csv", ".tsv")


def labelled_images(folder: str | Path) -> list[tuple[Path, Path]]:
    """(image, label file) pairs of a folder: each image with a label file of the same stem."""
    from trn.detect.user_images import SUFFIXES

    folder = Path(folder)
    if not folder.is_dir():
        raise FileNotFoundError(f"{folder}: no such folder of labelled images")
    pairs = []
    for img in sorted(p for p in folder.iterdir() if p.suffix.lower() in SUFFIXES):
        lab = next((img.with_suffix(s) for s in LABEL_SUFFIXES if img.with_suffix(s).is_file()), None)
        if lab is not None:
            pairs.append((img, lab))
    if not pairs:
        raise FileNotFoundError(f"{folder}: no image with a label file of the same name ({LABEL_SUFFIXES})")
    return pairs


def score_folder(detector, folder: str | Path, scale: float = 1.0, r_min: float = 6.0, r_max: float = 60.0,
                 center_frac: float = 0.5, radius_frac: float = 0.5, tile: int = 256, overlap: int = 128,
                 merge_px: float = 3.0, normalize: dict | None = None, detections: pd.DataFrame | None = None,
                 bins: Sequence[float] = DEFAULT_BINS, progress: bool = False,
                 ) -> tuple[dict, pd.DataFrame, pd.DataFrame, pd.DataFrame]:  # fmt: skip
    """Run `detector` (an object with .detect(tiles)) over every labelled image of a folder, at `scale` x the
    image's own resolution (tiled with overlap), or take `detections` (x, y, a, b, theta_deg, image), and
    score them. Returns (pooled metrics, per-image table, matched pairs, all detections)."""
    from tqdm import tqdm

    from trn.detect.user_images import detect_image, read_image

    rows, pairs, tables = [], [], []
    items = labelled_images(folder)
    for img_path, lab_path in tqdm(items, desc="score", unit="img", disable=not progress):
        labels = read_labels(lab_path)
        if detections is not None:
            det = detections[detections["image"].astype(str) == img_path.name][ELLIPSE].reset_index(drop=True)
        else:
            image = read_image(img_path)
            det, _ = detect_image(image, detector, 1.0, float(scale), tile, overlap, merge_px, normalize)
        o, p = score_image(labels, det, r_min, r_max, center_frac, radius_frac, bins)
        rows.append({"image": img_path.name, **o})
        pairs.append(p.assign(image=img_path.name))
        tables.append(det.assign(image=img_path.name))
    per_image = pd.DataFrame(rows)
    with np.errstate(invalid="ignore", divide="ignore"):
        per_image["precision"] = per_image["tp"] / per_image["n_dets"].replace(0, np.nan)
        per_image["recall"] = per_image["tp"] / per_image["n_labels"].replace(0, np.nan)
        p, r = per_image["precision"], per_image["recall"]
        per_image["f1"] = 2 * p * r / (p + r)
    all_pairs = pd.concat(pairs, ignore_index=True) if pairs else pd.DataFrame()
    all_det = pd.concat(tables, ignore_index=True) if tables else pd.DataFrame(columns=[*ELLIPSE, "image"])
    return pooled_metrics(per_image, all_pairs, bins), per_image, all_pairs, all_det


def calibration_counts(detections: pd.DataFrame, folder: str | Path, center_thresholds: Sequence[float],
                       radius_scales: Sequence[float], r_min: float = 6.0, r_max: float = 60.0,
                       center_frac: float = 0.5, radius_frac: float = 0.5, bins: Sequence[float] = DEFAULT_BINS,
                       ) -> pd.DataFrame:  # fmt: skip
    """Per image and (centre threshold, radius scale) pair, the counts of `score_image` for one detection run
    (x, y, a, b, score, image; made at the lowest threshold and radius scale 1): detections below the
    threshold dropped, radii x the scale. The peak extractor and the pyramid's duplicate suppression are
    greedy by score, so a higher threshold keeps exactly the detections a run at it would (tile merging,
    which ranks by distance to the tile edge, can differ slightly: confirm the chosen point with a run)."""
    from trn.detect.detectors import scale_radii

    if "score" not in detections:
        raise ValueError("calibration_counts: the detections have no score column")
    by_image = {str(name): d for name, d in detections.groupby(detections["image"].astype(str))}
    rows = []
    for img, lab_path in labelled_images(folder):
        lab, dets = read_labels(lab_path), by_image.get(img.name, detections.iloc[:0])
        for thr in center_thresholds:
            kept = dets[dets["score"] >= float(thr)]
            for s in radius_scales:
                o, _ = score_image(lab, scale_radii(kept, float(s)), r_min, r_max, center_frac, radius_frac, bins,
                                   challenge=False)  # fmt: skip
                rows.append({"center_threshold": float(thr), "radius_scale": float(s), "image": img.name, **o})
    return pd.DataFrame(rows)


def grid_scores(counts: pd.DataFrame, images: Sequence[str] | None = None,
                bins: Sequence[float] = DEFAULT_BINS) -> pd.DataFrame:  # fmt: skip
    """Pooled scores (`pooled_metrics`) per grid point of `calibration_counts`, over `images` (all: None)."""
    if images is not None:
        counts = counts[counts["image"].isin(list(images))]
    rows = []
    for (thr, s), per in counts.groupby(["center_threshold", "radius_scale"], sort=True):
        rows.append({"center_threshold": thr, "radius_scale": s, **pooled_metrics(per, pd.DataFrame(), bins)})
    return pd.DataFrame(rows)


def calibration_grid(detections: pd.DataFrame, folder: str | Path, center_thresholds: Sequence[float],
                     radius_scales: Sequence[float], r_min: float = 6.0, r_max: float = 60.0,
                     center_frac: float = 0.5, radius_frac: float = 0.5, bins: Sequence[float] = DEFAULT_BINS,
                     ) -> pd.DataFrame:  # fmt: skip
    """Pooled scores of one detection run at every (centre threshold, radius scale) pair (`calibration_counts`)."""
    counts = calibration_counts(detections, folder, center_thresholds, radius_scales, r_min, r_max, center_frac,
                                radius_frac, bins)  # fmt: skip
    return grid_scores(counts, bins=bins)


def cross_validated(counts: pd.DataFrame, folds: int = 2, bins: Sequence[float] = DEFAULT_BINS) -> dict:
    """Scores on held-out images: the images (sorted names) dealt round robin into `folds` groups, each
    scored at the grid point best (F1) on the other groups; counts pooled over the groups. Returns the
    pooled metrics and the point chosen for each group -- how far a choice made on some images carries."""
    names = sorted(counts["image"].unique())
    if folds < 2 or folds > len(names):
        raise ValueError(f"cross_validated: folds={folds} with {len(names)} images (expected 2 .. n images)")
    held_rows, chosen = [], []
    for k in range(folds):
        held = names[k::folds]
        rest = [n for n in names if n not in held]
        best = grid_scores(counts, rest, bins).sort_values("f1", ascending=False, kind="stable").iloc[0]
        point = (float(best["center_threshold"]), float(best["radius_scale"]))
        chosen.append(point)
        at = counts[(counts["center_threshold"] == point[0]) & (counts["radius_scale"] == point[1])]
        held_rows.append(at[at["image"].isin(held)])
    return {"metrics": pooled_metrics(pd.concat(held_rows), pd.DataFrame(), bins), "chosen": chosen}
