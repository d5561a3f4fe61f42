"""Samplers, labels, and the dataset folders built by `+experiment=make_datasets`, with their cache."""

from __future__ import annotations

from pathlib import Path

import cv2
import numpy as np
import pandas as pd
import pytest

from tests.conftest import run_trn
from trn.data.catalog import CraterIndex
from trn.data.labels import CENTER, RIM, crater_labels
from trn.data.samplers import uniform_sphere
from trn.geo.cameras import OrthoCamera, PinholeCamera, nadir_pose
from trn.geo.constants import GM_MOON, R_MOON
from trn.geo.frames import latlonalt_to_xyz
from trn.nav.dynamics import truth_orbit


def test_uniform_sphere_does_not_cluster_at_the_poles():
    frames = uniform_sphere(40_000, (-90, 90), seed=0)
    polar = (frames["lat"].abs() > 60).mean()
    assert polar == pytest.approx(1 - np.sin(np.radians(60)), abs=0.01)  # area fraction, not 1/3
    band = uniform_sphere(1000, (-30, 10), seed=1)
    assert band["lat"].between(-30, 10).all() and np.allclose(band["alt_km"], 100.0)


def test_the_truth_orbit_keeps_altitude_and_speed_and_its_velocity_is_the_positions_derivative():
    frames = truth_orbit(200, dt_s=2.0, altitude_km=100.0, moon_rotation=False)
    assert np.allclose(frames["alt_km"], 100.0) and np.allclose(np.diff(frames["t"]), 2.0)
    speed = np.linalg.norm(frames[["vx", "vy", "vz"]].to_numpy(), axis=1)
    assert np.allclose(speed, np.sqrt(GM_MOON / (R_MOON + 1e5)))
    # Velocity is the derivative of position (central difference).
    r = frames[["x", "y", "z"]].to_numpy()
    v_fd = (r[2:] - r[:-2]) / 4.0
    np.testing.assert_allclose(v_fd, frames[["vx", "vy", "vz"]].to_numpy()[1:-1], rtol=1e-4)
    rot = truth_orbit(200, dt_s=2.0, moon_rotation=True)
    r = rot[["x", "y", "z"]].to_numpy()
    np.testing.assert_allclose((r[2:] - r[:-2]) / 4.0, rot[["vx", "vy", "vz"]].to_numpy()[1:-1], rtol=1e-4)


@pytest.mark.parametrize("camera", [OrthoCamera(), PinholeCamera()], ids=["ortho", "pinhole"])
def test_labels_put_center_and_rim_where_the_camera_projects_the_crater(camera):
    lat0, lon0 = 5.0, 179.95
    cat = pd.DataFrame({"id": ["A", "B"], "lat": [lat0, lat0 + 0.3], "lon": [lon0, -179.7], "diameter_km": [20.0, 8.0]})
    index = CraterIndex(cat)
    pose = nadir_pose(latlonalt_to_xyz(np.radians(lat0), np.radians(lon0), 100e3))
    target, table = crater_labels(index, camera, pose, min_diameter_km=1.0)
    assert list(table["crater_id"]) == ["A", "B"]
    a = table.iloc[0]
    # The center disk is centred on the projected center (intensity centroid, sub-pixel).
    v, u = np.mgrid[0:256, 0:256]
    win = (np.abs(u - a.x) < 5) & (np.abs(v - a.y) < 5)
    w = target[..., CENTER] * win
    assert np.hypot((w * u).sum() / w.sum() - a.x, (w * v).sum() / w.sum() - a.y) < 0.1
    # The rim ring passes at the crater's radius: 10 km over the pixel size.
    gsd = camera.gsd if isinstance(camera, OrthoCamera) else 100e3 / camera.f  # pinhole: at 100 km
    expected_r = 10e3 / gsd
    assert a.a == pytest.approx(expected_r, rel=0.03) and a.b == pytest.approx(expected_r, rel=0.03)
    ring = target[..., RIM] > 128
    radii = np.hypot(u[ring] - a.x, v[ring] - a.y)
    assert np.median(radii[radii < expected_r * 1.5]) == pytest.approx(expected_r, abs=1.0)


@pytest.mark.slow  # 40-65 s: three dataset builds in subprocesses; `make test-slow` (CI runs it)
def test_make_datasets_builds_caches_and_rebuilds_on_change(outdir: Path):
    sizes = [
        "data.datasets.train.n=6",
        "data.datasets.test.n=3",
        "data.datasets.trajectory.n=4",
        "data.datasets.characterization.n=5",
    ]
    args = ["+experiment=make_datasets", "world=synthetic_tiny", "logger=none", *sizes]
    first = run_trn(*args, output_dir=outdir)
    assert first.returncode == 0, first.stderr
    folders = sorted((outdir / "cache" / "datasets").iterdir())
    assert [f.name.split("-")[0] for f in folders] == ["characterization", "test", "train", "trajectory"]
    train = next(f for f in folders if f.name.startswith("train"))
    frames = pd.read_parquet(train / "frames.parquet")
    craters = pd.read_parquet(train / "craters.parquet")
    assert len(frames) == 6 and len(list((train / "images").glob("*.png"))) == 6
    assert {"lat", "lon", "alt_km", "x", "y", "z", "t", "image", "mask", "n_craters"} <= set(frames.columns)
    assert {"frame", "crater_id", "diameter_km", "x", "y", "a", "b", "theta_deg"} <= set(craters.columns)
    assert len(craters) == frames["n_craters"].sum() > 0
    mask = cv2.imread(str(train / frames["mask"].iloc[0]))
    image = cv2.imread(str(train / frames["image"].iloc[0]), cv2.IMREAD_UNCHANGED)
    assert mask.shape == (256, 256, 3) and image.shape == (256, 256) and image.dtype == np.uint8
    trajectory = pd.read_parquet(next(f for f in folders if f.name.startswith("trajectory")) / "frames.parquet")
    assert np.allclose(np.diff(trajectory["t"]), 1.0)

    again = run_trn(*args, output_dir=outdir)
    assert again.returncode == 0 and again.stdout.count("[cached]") == 4
    changed = run_trn(*args, "data.labels.rim_width_px=3", "task.splits=[train]", output_dir=outdir)
    assert changed.returncode == 0 and "[built" in changed.stdout
    assert len(list((outdir / "cache" / "datasets").glob("train-*"))) == 2


def test_unknown_split_is_named(outdir: Path):
    proc = run_trn("+experiment=make_datasets", "world=synthetic_tiny", "logger=none", "task.splits=[tran]",
                   output_dir=outdir)  # fmt: skip
    assert proc.returncode != 0 and "task.splits names ['tran']" in proc.stderr


def _slow_build_into_cache(args: tuple[str, str]) -> str:
    """One sweep job asking for a dataset folder nobody has built: its build writes 20 files slowly and
    records that it ran."""
    import os
    import time

    from trn.data.cache import cached_folder

    root, log = args

    def build(tmp: Path) -> None:
        with open(log, "a") as f:
            f.write(f"{os.getpid()}\n")
        for i in range(20):
            (tmp / f"{i}.txt").write_text(str(i) * 1000)
            time.sleep(0.01)

    folder, _ = cached_folder(root, "characterization", {"n": 20}, build)
    return str(folder)


def test_jobs_wanting_the_same_dataset_at_once_build_it_once_and_all_read_it(tmp_path):
    # A joblib sweep's characterize shards on a fresh cache (2026-12-24): both built the characterization split
    # into one '.partial' folder, and one job read the other's half-written craters.parquet.
    import multiprocessing as mp

    from trn.data.cache import cached_folder

    root, log = tmp_path / "datasets", tmp_path / "builds.log"
    (root / "characterization-stale.partial").mkdir(parents=True)  # another world's leftover: not touched
    with mp.get_context("spawn").Pool(3) as pool:
        folders = pool.map(_slow_build_into_cache, [(str(root), str(log))] * 3)
    assert len(set(folders)) == 1
    assert len(log.read_text().split()) == 1, "the folder was built more than once"
    folder = Path(folders[0])
    assert (folder / ".complete").is_file() and sorted(p.name for p in folder.glob("*.txt")) == sorted(
        f"{i}.txt" for i in range(20)
    )
    assert all((folder / f"{i}.txt").read_text() == str(i) * 1000 for i in range(20))
    assert not list(root.glob(folder.name + ".partial*")) and (root / "characterization-stale.partial").is_dir()
    assert not list(root.glob("*.lock")), "a lock file was left beside the folders"
    # a job that died mid-build left its scratch folder: the next build clears it and completes
    (root / (folder.name + ".partial-99999")).mkdir()
    import shutil

    shutil.rmtree(folder)
    again, cached = cached_folder(root, "characterization", {"n": 20}, lambda tmp: (tmp / "x").write_text("1"))
    assert not cached and again == folder and (folder / "x").is_file()
    assert not list(root.glob(folder.name + ".partial*"))
