"""The training scenes' crater population against the equilibrium curve they cite, their targets, and the
sensor model's noise and blur measured on a rendered flat field and an edge."""

import numpy as np
import pandas as pd
import pytest

from trn.world.scene import EQUILIBRIUM_K, equilibrium_cumulative, make_scene, shade_scene
from trn.world.sensor import expose


def _inside(c, size=256):
    return (c.x >= 0) & (c.x < size) & (c.y >= 0) & (c.y < size)


def test_production_population_follows_the_cited_equilibrium_density():
    """Without degradation and clusters, craters >= D per px^2 are density x Trask's K D^-2 (Poisson)."""
    rng = np.random.default_rng(0)
    n8 = n16 = 0
    scenes = 8
    for _ in range(scenes):
        sc = make_scene(rng, density=1.0, diffusion_px=0.0, mare=False, clusters=0)
        d, inside = 2 * sc.craters.r, _inside(sc.craters)
        n8 += int(((d >= 8) & inside).sum())
        n16 += int(((d >= 16) & inside).sum())
    for n, d_min in ((n8, 8.0), (n16, 16.0)):
        expected = scenes * 256 * 256 * (equilibrium_cumulative(d_min) - equilibrium_cumulative(180.0))
        assert abs(n - expected) < 4 * np.sqrt(expected), (d_min, n, expected)
    assert pytest.approx(10**-1.1) == EQUILIBRIUM_K


def test_visible_highland_population_is_near_equilibrium():
    """After degradation, the craters that keep >= 35 % of their relief (the labelled ones) number within
    0.5-3 x the equilibrium density at D >= 8 px, as on the saturated real surface (nac_dev: ~1.3 x)."""
    rng = np.random.default_rng(1)
    visible = []
    for _ in range(6):
        c = make_scene(rng, mare=False).craters
        visible.append(int(((2 * c.r >= 8) & _inside(c) & (c.relief >= 0.35)).sum()))
    ratio = np.mean(visible) / (equilibrium_cumulative(8.0) * 256 * 256)
    assert 0.5 <= ratio <= 3.0, (visible, ratio)


def test_degradation_removes_relief_and_small_craters_first():
    rng = np.random.default_rng(2)
    fresh = make_scene(rng, density=1.0, diffusion_px=0.0, mare=False, clusters=0).craters
    old = make_scene(np.random.default_rng(2), density=1.0, diffusion_px=10.0, mare=False, clusters=0).craters
    assert fresh.relief.median() > 0.45
    assert old.relief.median() < 0.8 * fresh.relief.median()
    small, large = old[2 * old.r < 12], old[2 * old.r >= 30]
    assert small.relief.mean() < large.relief.mean()


def test_flat_field_noise_matches_the_photon_transfer_model():
    rng = np.random.default_rng(3)
    flat = np.ones((256, 256), np.float32)
    fw, fill, rn = 5000.0, 0.6, 15.0
    dn = expose(flat, rng, full_well_e=fw, fill_fraction=fill, read_noise_e=rn, psf_sigma_px=0.0, bits=12)
    scale = 4095.0 / fw  # DN per electron
    signal = fill * fw
    assert dn.mean() == pytest.approx(signal * scale, rel=0.01)
    expected_var = (signal + rn**2) * scale**2 + 1.0 / 12.0  # shot + read + quantisation
    assert dn.astype(float).var() == pytest.approx(expected_var, rel=0.06)


def test_edge_spread_gives_back_the_psf_sigma():
    rng = np.random.default_rng(4)
    edge = np.full((64, 128), 0.2, np.float32)
    edge[:, 64:] = 1.0
    for sigma in (0.6, 1.2):
        dn = expose(edge, rng, full_well_e=1e9, fill_fraction=0.9, read_noise_e=0.0, psf_sigma_px=sigma, bits=16)
        esf = dn.astype(float).mean(axis=0)
        lsf = np.diff(esf)[64 - 9 : 64 + 8]  # the line-spread function, +-8 px about the edge (noise beyond)
        x = np.arange(len(lsf)) + 0.5
        mu = (lsf * x).sum() / lsf.sum()
        measured = np.sqrt((lsf * (x - mu) ** 2).sum() / lsf.sum())
        assert measured == pytest.approx(sigma, abs=0.08), (sigma, measured)


def test_shading_and_targets_of_a_scene():
    from trn.detect.scenes import scene_targets, shadowed_fraction

    rng = np.random.default_rng(5)
    sc = make_scene(rng, mare=False)
    radiance, shadow = shade_scene(sc, 90.0, 10.0, return_shadow=True)
    assert radiance.shape == (256, 256) and 0.0 < shadow.mean() < 0.6
    low_sun = shade_scene(sc, 90.0, 10.0, return_shadow=True)[1].mean()
    high_sun = shade_scene(sc, 90.0, 50.0, return_shadow=True)[1].mean()
    assert high_sun < low_sun
    c = sc.craters.assign(shadowed=shadowed_fraction(shadow, sc.craters))
    t = scene_targets(c, (256, 256))
    labelled = c[(c.r >= 2.5) & (c.relief >= 0.35) & (c.shadowed <= 0.6)]
    inside = labelled[_inside(labelled)]
    peaks = t["heat"][np.clip(np.rint(inside.y).astype(int), 0, 255), np.clip(np.rint(inside.x).astype(int), 0, 255)]
    assert np.median(peaks) > 0.7  # every labelled crater has its Gaussian peak at its centre
    r_at = np.exp(t["logr"][np.rint(inside.y).astype(int).clip(0, 255), np.rint(inside.x).astype(int).clip(0, 255)])
    assert np.median(np.abs(r_at / inside.r - 1)) < 0.05
    assert (t["weight"] == 0).any() and t["rim"].max() > 0.5


def test_fresh_small_craters_are_added_and_labelled():
    from trn.world.scene import add_fresh_small_craters

    sc = make_scene(np.random.default_rng(6), mare=True, diffusion_px=8.0)
    young = add_fresh_small_craters(sc, np.random.default_rng(7), density=2.0)
    new = young.craters[young.craters.epoch == -1]
    inside = new[_inside(new)]
    expected = 2.0 * EQUILIBRIUM_K * 256 * 256 * (4.0**-2 - 14.0**-2)  # recorded from 4 px up
    assert abs(len(inside) - expected) < 5 * np.sqrt(expected)
    assert (new.relief >= 0.35).mean() > 0.5  # crisp: most keep their relief
    assert np.abs(young.height - sc.height).max() > 0.1
    assert len(young.craters) >= len(sc.craters)


def test_scene_render_options_set_the_sun_and_are_checked(tmp_path):
    from trn.detect.scenes import SceneDataModule, SceneDataset, _make_one

    for seed in (0, 1):
        _make_one((tmp_path, seed, 128))
    low = SceneDataset(tmp_path, elevation_deg=(3.0, 4.0), fresh_probability=0.0)
    high = SceneDataset(tmp_path, elevation_deg=(60.0, 61.0), fresh_probability=0.0)
    shadowed = {}
    for name, ds in (("low", low), ("high", high)):
        frac = [ds.render(i, np.random.default_rng(i))[1]["shadowed"].mean() for i in range(len(ds))]
        shadowed[name] = float(np.mean(frac))
    assert shadowed["low"] > shadowed["high"] + 0.05, shadowed  # a low sun casts rims into shadow
    with pytest.raises(ValueError, match=r"elevation_deg=\[50.0, 10.0\]"):
        SceneDataset(tmp_path, elevation_deg=(50.0, 10.0))
    with pytest.raises(ValueError, match=r"task.scene_render: unknown key\(s\) \['elevation'\]"):
        SceneDataModule(tmp_path, render={"elevation": [3, 40]})
    dm = SceneDataModule(tmp_path, val_fraction=0.5, render={"elevation_deg": [3, 4], "elevation_power": 2.0})
    dm.setup()
    assert dm.train_set.elevation_deg == (3.0, 4.0) and dm.val_set.elevation_power == 2.0


def test_heatmap_width_is_capped_for_large_craters(tmp_path):
    from trn.detect.scenes import SceneDataset, _make_one, scene_targets

    craters = pd.DataFrame({"x": [60.3, 180.0], "y": [64.0, 150.6], "r": [30.0, 4.0], "relief": [1.0, 1.0]})

    def width(heat, x, y):  # the second moment of the Gaussian along a row through the centre
        row = heat[int(round(y)), :].astype(float)
        xs = np.arange(row.size)
        win = np.abs(xs - x) < 25
        w = row[win]
        return float(np.sqrt((w * (xs[win] - x) ** 2).sum() / w.sum()))

    broad = scene_targets(craters, (256, 256))["heat"]
    capped = scene_targets(craters, (256, 256), max_sigma=2.0)["heat"]
    assert width(broad, 60.3, 64.0) == pytest.approx(6.0, rel=0.1)  # r / 5
    assert width(capped, 60.3, 64.0) == pytest.approx(2.0, rel=0.1)
    assert width(broad, 180.0, 150.6) == pytest.approx(width(capped, 180.0, 150.6))  # small craters as they were
    _make_one((tmp_path, 0, 128))
    with pytest.raises(ValueError, match=r"task.scene_targets: unknown key\(s\) \['sigma'\]"):
        SceneDataset(tmp_path, targets={"sigma": 2.0})


def test_render_time_texture_and_a_sharper_sensor_add_fine_texture_and_leave_the_default_as_it_was(tmp_path):
    from trn.detect.scenes import SceneDataset, _make_one
    from trn.eval.image_stats import image_stats

    for seed in (0, 1, 2):
        _make_one((tmp_path, seed, 128))
    default = SceneDataset(tmp_path, fresh_probability=0.0)
    explicit = SceneDataset(tmp_path, fresh_probability=0.0, texture=(0.0, 0.0), psf_sigma_px=(0.3, 1.1))
    rough = SceneDataset(tmp_path, fresh_probability=0.0, texture=(0.3, 0.3), psf_sigma_px=(0.0, 0.2))
    fine = {}
    for name, ds in (("default", default), ("explicit", explicit), ("rough", rough)):
        images = [ds.render(i, np.random.default_rng([7, i]))[0] for i in range(len(ds))]
        fine[name] = np.mean([image_stats(im)["fine_power_fraction"] for im in images])
        if name == "default":
            first = images
        if name == "explicit":  # the options at their defaults draw nothing more: the same renderings
            assert all(np.array_equal(a, b) for a, b in zip(first, images, strict=True))
    assert fine["rough"] > 1.5 * fine["default"], fine
    with pytest.raises(ValueError, match=r"texture=\[0.3, 0.1\]"):
        SceneDataset(tmp_path, texture=(0.3, 0.1))
    with pytest.raises(ValueError, match=r"psf_sigma_px=\[-1.0, 0.5\]"):
        SceneDataset(tmp_path, psf_sigma_px=(-1.0, 0.5))
