"""The synthetic Moon: its crater statistics, real craters in place, seamless deterministic tiles,
illumination, and lazy building."""

from __future__ import annotations

import cv2
import numpy as np
import pandas as pd
import pytest
import rasterio

from trn.data.catalog import CraterIndex
from trn.data.dem_sun import DemSunMap
from trn.data.maps import GeoTiffMap
from trn.geo.cameras import OrthoCamera, nadir_pose
from trn.geo.constants import R_MOON
from trn.geo.frames import latlon_to_unit, latlonalt_to_xyz, unit_to_latlon
from trn.world import World, WorldMap, world_catalog
from trn.world.production import cumulative_density, cumulative_slope, sample_diameters
from trn.world.shading import cast_shadows
from trn.world.tiles import _highlandness, build_tile


@pytest.fixture(scope="module")
def world(tmp_path_factory) -> World:
    """The default world's configuration, in a cache of this test module."""
    w = World(cache_dir=tmp_path_factory.mktemp("worlds"), n_jobs=2)
    w.prepare()
    return w


def pose_at(lat, lon):
    return nadir_pose(latlonalt_to_xyz(np.radians(lat), np.radians(lon), 100e3))


def test_production_function_sampler_follows_its_slope():
    rng = np.random.default_rng(0)
    d = sample_diameters(200_000, 2.0, 5.0, rng)
    grid = np.geomspace(2.0, 4.0, 8)
    counts = np.array([(d >= g).sum() for g in grid])
    expected = (cumulative_density(grid, 1) - cumulative_density(5.0, 1)) / (
        cumulative_density(2.0, 1) - cumulative_density(5.0, 1)
    )
    np.testing.assert_allclose(counts / len(d), expected, rtol=0.03)
    assert cumulative_slope(2.0, 5.0) == pytest.approx(-2.22, abs=0.01)


def test_catalog_follows_the_production_function_on_a_region(world):
    """Acceptance: fitted cumulative slope over 2-5 km and density per km^2 within 10% of the model."""
    craters = world.craters()
    box = dict(lat=(-40.0, 40.0), lon=(90.0, 180.0))  # mostly far-side highlands
    sel = craters[craters["lat"].between(*box["lat"]) & craters["lon"].between(*box["lon"])]
    d = sel.loc[sel["source"] == "npf", "diameter_km"].to_numpy()
    # Slope: least squares of log N(>= D) over 2-5 km (N counted below 5 km only, as drawn).
    grid = np.geomspace(2.0, 4.5, 10)
    n_ge = np.array([(d >= g).sum() for g in grid]) + 0.0
    model = cumulative_density(grid, 1.0) - cumulative_density(5.0, 1.0)
    fit = np.polyfit(np.log10(grid), np.log10(n_ge), 1)[0]
    expected_slope = np.polyfit(np.log10(grid), np.log10(model), 1)[0]
    assert fit == pytest.approx(expected_slope, rel=0.10)
    # Density: the count against the terrain-weighted model integrated over the box.
    lat = np.linspace(*box["lat"], 161)[:-1] + 0.25
    lon = np.linspace(*box["lon"], 181)[:-1] + 0.25
    la, lo = np.meshgrid(lat, lon, indexing="ij")
    with GeoTiffMap(world.prepare().base_albedo) as albedo:
        h = _highlandness(albedo.sample(la, lo))
    cell_km2 = (np.radians(0.5) * R_MOON / 1e3) ** 2 * np.cos(np.radians(la))
    n1 = world.small["n1_mare"] + (world.small["n1_highland"] - world.small["n1_mare"]) * h
    expected_n = float((cell_km2 * n1).sum() * (cumulative_density(2.0, 1) - cumulative_density(5.0, 1)))
    assert len(d) == pytest.approx(expected_n, rel=0.10)


def test_patches_hold_the_crater_density_of_their_terrain(world):
    """Acceptance: catalog craters >= 3 km per 100 km patch, on average, as the densities imply for the
    patch's terrain (maria vs highlands): production-function craters of 3-5 km at the configured
    N(>= 1 km), plus the real LROC/Head craters >= 5 km at their density on that terrain, measured here
    from the real catalogs alone. Terrain is averaged over each patch's footprint."""
    cat = world_catalog(world)
    index, camera = CraterIndex(cat), OrthoCamera()
    rng = np.random.default_rng(5)
    lat = np.degrees(np.arcsin(rng.uniform(-np.sin(np.radians(55)), np.sin(np.radians(55)), 400)))
    lon = rng.uniform(-180, 180, 400)
    v, u = np.mgrid[0:256:9j, 0:256:9j]
    grid = np.stack([u.ravel(), v.ravel()], axis=-1)
    with GeoTiffMap(world.prepare().base_albedo) as albedo:

        def terrain(lat_deg, lon_deg):
            return _highlandness(albedo.sample(lat_deg, lon_deg))

        h_patch = []
        for a, b in zip(lat, lon, strict=True):
            pts, _ = camera.rays_to_surface(pose_at(a, b), grid)
            h_patch.append(terrain(*[np.degrees(x) for x in unit_to_latlon(pts)]).mean())
        h_patch = np.array(h_patch)
        real = world.craters().query("source in ['lroc', 'head'] and abs(lat) < 60")
        h_real = terrain(real["lat"].to_numpy(), real["lon"].to_numpy())
        g_la, g_lo = np.meshgrid(np.arange(-59.75, 60, 0.5), np.arange(-179.75, 180, 0.5), indexing="ij")
        h_grid = terrain(g_la, g_lo)
    cell = (np.radians(0.5) * R_MOON / 1e3) ** 2 * np.cos(np.radians(g_la))
    rho = {k: (h_real[m_r].size / cell[m_g].sum()) for k, m_r, m_g in
           (("mare", h_real < 0.2, h_grid < 0.2), ("highland", h_real > 0.8, h_grid > 0.8))}  # fmt: skip
    rho_real = rho["mare"] + (rho["highland"] - rho["mare"]) * h_patch  # real craters >= 5 km per km^2
    n1 = world.small["n1_mare"] + (world.small["n1_highland"] - world.small["n1_mare"]) * h_patch
    expected = (n1 * (cumulative_density(3.0, 1.0) - cumulative_density(5.0, 1.0)) + rho_real) * 100.0 * 100.0
    counts = np.array(
        [len(index.in_view(camera, pose_at(a, b), min_diameter_km=3.0)[0]) for a, b in zip(lat, lon, strict=True)]
    )
    for name, sel in (("mare", h_patch < 0.25), ("highland", h_patch > 0.75)):
        assert sel.sum() > 20, name
        assert counts[sel].mean() == pytest.approx(expected[sel].mean(), rel=0.15), name


def test_copernicus_is_where_the_real_catalog_puts_it(world):
    """A named real crater (Copernicus, 93 km, 9.62 N 20.08 W) is a deep bowl in the rendered patch."""
    cat = world.craters()
    cop = cat.iloc[int(np.argmin(np.hypot(cat["lat"] - 9.62, cat["lon"] + 20.08) + (cat["diameter_km"] < 80) * 99))]
    assert cop["diameter_km"] == pytest.approx(93, abs=5)
    camera = OrthoCamera()
    pose = pose_at(cop["lat"], cop["lon"])
    with WorldMap(world, "dem") as dem:
        z = dem.render(camera, pose)
    v, u = np.mgrid[0:256, 0:256]
    r = np.hypot(u - 127.5, v - 127.5) * camera.gsd / (cop["diameter_km"] * 500)  # in rim radii
    floor, rim = np.nanmean(z[r < 0.3]), np.nanmean(z[(r > 0.95) & (r < 1.05)])
    assert rim - floor > 1000.0  # km-deep, as a 93 km complex crater is (less when degraded)
    with WorldMap(world, "shaded") as shaded:
        img = shaded.render(camera, pose)
    # Sun from the east: the inner west wall faces it (bright), the inner east wall is in shade.
    west, east = (r > 0.6) & (r < 0.9) & (u < 100), (r > 0.6) & (r < 0.9) & (u > 155)
    assert np.nanmean(img[west]) > 1.3 * np.nanmean(img[east])


def test_tiles_are_deterministic_and_meet_without_seams(world, tmp_path):
    spec = world.prepare()
    other = World(cache_dir=tmp_path, n_jobs=1)
    other_spec = other.prepare()
    build_tile(spec, 8, 17)
    build_tile(spec, 8, 18)
    build_tile(other_spec, 8, 18)

    def read(s, layer, tc):
        with rasterio.open(s.tile_path(layer, 8, tc)) as ds:
            return ds.read(1).astype(float)

    np.testing.assert_array_equal(read(spec, "dem", 18), read(other_spec, "dem", 18))
    left, right = read(spec, "dem", 17), read(spec, "dem", 18)
    across = np.abs(right[:, 0] - left[:, -1])
    inside = np.abs(np.diff(right[:, :40], axis=1)).ravel()
    assert np.median(across) < 2.0 * np.median(inside) + 1.0


def test_rendering_builds_only_the_tiles_it_needs(world):
    before = sum(world.built(*t) for t in world.all_tiles())
    with WorldMap(world, "shaded") as m:
        img = m.render(OrthoCamera(), pose_at(-35.0, 123.0))
    after = sum(world.built(*t) for t in world.all_tiles())
    assert np.isfinite(img).all()
    assert 1 <= after - before <= 4 and after < 20


def test_cast_shadow_length_is_height_over_tan_elevation():
    dem = np.zeros((5, 400))
    dem[:, 200] = 1000.0  # a 1 km wall; sun due east, 1 px = 100 m
    for el in (10.0, 30.0):
        shadow = cast_shadows(dem, (1.0, 0.0), 100.0, el, max_steps=300, radius=1e12)
        length = shadow[2, :200].sum() * 100.0
        assert length == pytest.approx(1000.0 / np.tan(np.radians(el)), abs=150.0)
        assert not shadow[2, 201:].any()


def test_dem_sun_lower_sun_casts_more_shadow(world):
    with WorldMap(world, "dem") as dem, WorldMap(world, "albedo") as albedo:
        frac = []
        for el in (5.0, 40.0):
            img = DemSunMap(dem, albedo, sun_azimuth_deg=45.0, sun_elevation_deg=el).render(
                OrthoCamera(), pose_at(-35.0, 123.0)
            )
            frac.append(float((img < 0.05).mean()))
    assert frac[0] > frac[1] + 0.02


def test_dem_sun_soft_shadows_are_lit_and_their_edges_graded(world):
    pose = pose_at(-35.0, 123.0)
    with WorldMap(world, "dem") as dem, WorldMap(world, "albedo") as albedo:

        def shade(**kw):
            sun = DemSunMap(dem, albedo, sun_azimuth_deg=120.0, sun_elevation_deg=8.0, **kw)
            return sun.render(OrthoCamera(), pose)

        hard, lit, soft = shade(), shade(fill=0.3), shade(fill=0.3, penumbra_px=1.0)
    dark = hard < 0.05
    assert dark.mean() > 0.02  # a low sun: cast shadows to light
    # the shadows' cores sit at fill x the mean sunlit radiance, not at the hard 3 %-of-albedo floor
    core = cv2.erode(dark.astype(np.uint8), np.ones((5, 5), np.uint8)) > 0
    assert np.median(lit[core]) == pytest.approx(0.3 * hard[~dark].mean(), rel=0.05)
    assert np.median(hard[core]) < 0.5 * np.median(lit[core])  # brighter than the hard floor
    # graded edges: the step across a shadow's border is spread over the penumbra
    edge = dark & ~(cv2.erode(dark.astype(np.uint8), np.ones((3, 3), np.uint8)) > 0)
    step = [np.hypot(*np.gradient(img.astype(float)))[edge].mean() for img in (lit, soft)]
    assert step[1] < 0.8 * step[0]
    with pytest.raises(ValueError, match="fill=1.5"):
        DemSunMap(None, None, fill=1.5)


def test_a_sensed_map_is_noisy_blurred_8_bit_and_repeats_per_frame(world):
    from trn.world.sensor import SensorMap

    pose, other = pose_at(-35.0, 123.0), pose_at(-35.0, 123.5)
    with WorldMap(world, "dem") as dem, WorldMap(world, "albedo") as albedo:
        source = DemSunMap(dem, albedo, sun_azimuth_deg=120.0, sun_elevation_deg=15.0, fill=0.05, penumbra_px=0.6)
        sensed = SensorMap(source, {"psf_sigma_px": 0.7, "full_well_e": 2000.0, "read_noise_e": 20.0}, seed=4)
        a, b, c = (
            sensed.render(OrthoCamera(), pose),
            sensed.render(OrthoCamera(), pose),
            sensed.render(OrthoCamera(), other),
        )
        clean = source.render(OrthoCamera(), pose)
    assert a.dtype == np.uint8 and a.shape == clean.shape
    assert np.array_equal(a, b)  # the same frame renders the same (caches stay valid)
    assert not np.array_equal(a, c)
    # shot noise: the residual about the blurred radiance, scaled to counts, is ~sqrt(signal) in electrons
    ref = cv2.GaussianBlur(clean, (0, 0), 0.7)
    gain = 0.7 * 2000.0 / np.percentile(ref, 99.5)  # electrons per unit radiance
    resid_e = (a.astype(float) / 255.0 * 2000.0) - ref * gain
    bright = ref * gain > 800
    expected = np.sqrt(np.mean(ref[bright] * gain) + 20.0**2 + (2000 / 255) ** 2 / 12)  # shot, read, quantisation
    assert np.std(resid_e[bright]) == pytest.approx(expected, rel=0.25)
    with pytest.raises(ValueError, match=r"map.sensor: unknown key\(s\) \['psf'\]"):
        SensorMap(source, {"psf": 1.0})


def test_a_randomised_sensed_map_draws_its_sun_and_sensor_per_frame_and_repeats(world):
    from trn.world.sensor import SensorMap

    pose, other = pose_at(-35.0, 123.0), pose_at(-35.0, 123.5)
    with WorldMap(world, "dem") as dem, WorldMap(world, "albedo") as albedo:
        source = DemSunMap(dem, albedo, sun_azimuth_deg=120.0, sun_elevation_deg=15.0, fill=0.05, penumbra_px=0.6)
        ranges = {"sun_azimuth_deg": [0, 360], "sun_elevation_deg": [5, 45], "sensor": False}
        sensed = SensorMap(source, {"psf_sigma_px": 0.7}, seed=4, randomize=ranges)
        draws = [sensed.draw(sensed.frame_rng(pose_at(-35.0, 123.0 + 0.01 * k)))[0] for k in range(200)]
        a, b = sensed.render(OrthoCamera(), pose), sensed.render(OrthoCamera(), pose)
        sun = sensed.draw(sensed.frame_rng(pose))[0]
        # the frame is the fixed-sun rendering for the sun this frame drew, exposed with the fixed sensor
        fixed = SensorMap(source, {"psf_sigma_px": 0.7}, seed=4)
        lit = fixed.render(OrthoCamera(), pose)
        source.sun_azimuth_deg, source.sun_elevation_deg, source.fill = (
            sun[k] for k in ("sun_azimuth_deg", "sun_elevation_deg", "fill")
        )
        # (the noise differs: the frame's draws come from one generator, the sun's first)
        same_sun = np.abs(a.astype(float) - fixed.render(OrthoCamera(), pose)).mean()
        assert same_sun < 0.3 * np.abs(a.astype(float) - lit).mean()
        c = sensed.render(OrthoCamera(), other)
        with pytest.raises(ValueError, match=r"map.randomize: unknown key\(s\) \['sun'\]"):
            SensorMap(source, randomize={"sun": 1})
        with pytest.raises(ValueError, match="sun_elevation_deg"):
            SensorMap(source, randomize={"sun_elevation_deg": [0, 30]})
        with pytest.raises(ValueError, match="has none to set"):
            SensorMap(dem, randomize={})
    assert np.array_equal(a, b) and not np.array_equal(a, c)
    az = np.array([d["sun_azimuth_deg"] for d in draws])
    el = np.array([d["sun_elevation_deg"] for d in draws])
    assert az.min() < 30 and az.max() > 330 and el.min() >= 5 and el.max() <= 45
    assert np.median(el) < 25  # low suns favoured (power 1.3): the median sits below the middle of the range


def test_world_catalog_is_in_robbins_format(world):
    raw = pd.read_csv(world.catalog_csv, nrows=1000)
    assert list(raw.columns[:3]) == ["CRATER_ID", "LAT_CIRC_IMG", "LON_CIRC_IMG"]
    assert raw["LON_CIRC_IMG"].between(0, 360).all()
    cat = world_catalog(world)
    assert cat["diameter_km"].min() >= world.small["min_diameter_km"] - 1e-6 or cat["id"].str[0].ne("S").all()
    assert len(cat) == len(world.craters())
    sub = cat[cat["id"].str.startswith("L")]
    assert len(sub) > 19_000  # the real LROC craters are in it, at their real places
    u = latlon_to_unit(np.radians(sub["lat"].to_numpy()[:5]), np.radians(sub["lon"].to_numpy()[:5]))
    assert np.allclose(np.linalg.norm(u, axis=1), 1.0)


def test_bad_world_configs_are_refused(tmp_path):
    with pytest.raises(ValueError, match="tile_deg"):
        World(tile_deg=7, cache_dir=tmp_path)
    with pytest.raises(ValueError, match="azimuth_deg must be 90"):
        World(sun={"azimuth_deg": 45.0}, cache_dir=tmp_path)
    with pytest.raises(FileNotFoundError, match=r"world.inputs.dem: no such file .*nowhere.tif"):
        World(inputs={"dem": str(tmp_path / "nowhere.tif")}, cache_dir=tmp_path).prepare()


def _prepare_and_build_tiny(cache_dir: str) -> int:
    """One sweep job's first steps on a world nobody has built yet: its catalog, then a tile."""
    w = World(name="tiny", pixels_per_degree=8, tile_deg=30, small_craters={"min_diameter_km": 8.0},
              cache_dir=cache_dir, n_jobs=1)  # fmt: skip
    cat = world_catalog(w)
    w.build([(2, 5)])
    return len(cat)


def test_jobs_building_the_same_world_at_once_all_succeed(tmp_path):
    # A joblib sweep starts its jobs together on a fresh cache: they used to share one '.tmp' name per file, so
    # one job's replace took away the file another was writing (FileNotFoundError in world_catalog, seen in CI).
    import multiprocessing as mp

    with mp.get_context("spawn").Pool(3) as pool:
        sizes = pool.map(_prepare_and_build_tiny, [str(tmp_path)] * 3)
    assert len(set(sizes)) == 1 and sizes[0] > 1000
    folder = next(tmp_path.iterdir())
    assert not list(folder.rglob("*.tmp*")), "a scratch file was left behind"


def test_a_failed_cache_write_leaves_the_old_file_and_no_scratch(tmp_path):
    from trn.atomic import atomic_write

    path = tmp_path / "cache.parquet"
    path.write_text("old")
    with pytest.raises(RuntimeError), atomic_write(path) as tmp:
        tmp.write_text("half")
        raise RuntimeError("killed mid-write")
    assert path.read_text() == "old" and list(tmp_path.iterdir()) == [path]
    with atomic_write(path) as tmp:
        tmp.write_text("new")
    assert path.read_text() == "new" and list(tmp_path.iterdir()) == [path]


def test_rim_erased_fraction_counts_only_younger_craters_large_enough():
    from trn.world.catalog import rim_erased_fraction

    km_per_deg = np.pi * R_MOON / 1e3 / 180.0
    # A 10 km crater at (0, 0); a younger 10 km one centred on its east rim covers ~1/3 of its rim; the same
    # crater older covers none; a younger 2 km one on the rim is too small to count.
    craters = pd.DataFrame({
        "id": ["a", "young", "old", "tiny"],
        "lat": [0.0, 0.0, 0.0, 5.0 / km_per_deg],
        "lon": [0.0, 5.0 / km_per_deg, -5.0 / km_per_deg, 0.0],
        "diameter_km": [10.0, 10.0, 10.0, 2.0],
        "age_rank": [1, 3, 0, 2],
    })  # fmt: skip
    f = rim_erased_fraction(craters, np.array([0]))
    # circles of equal radius, centre on the other's rim: the arc inside spans 2 * 60 deg of 360 (x 0.95 radius)
    assert 0.27 < f[0] < 1 / 3 + 0.01
    assert rim_erased_fraction(craters.assign(age_rank=[3, 1, 0, 2]), np.array([0]))[0] == 0.0
    assert rim_erased_fraction(craters.drop(index=1).reset_index(drop=True), np.array([0]))[0] == 0.0
    basin = craters.assign(diameter_km=[10.0, 400.0, 10.0, 2.0])  # the younger one a basin: not drawn
    assert rim_erased_fraction(basin, np.array([0]))[0] == 0.0


def test_a_listing_rule_drops_erased_craters_from_the_catalog_and_nothing_else(world, tmp_path):
    import shutil

    from trn.world.catalog import rim_erased_fraction

    # a listing rule keeps the world's folder (its tiles, drawn craters and the detections on them): only the
    # catalog file is derived anew
    every_world = World(cache_dir=tmp_path, n_jobs=1, listing={"max_rim_erased": None})
    listed = World(cache_dir=tmp_path, n_jobs=1, listing={"max_rim_erased": 0.5})
    assert listed.folder == every_world.folder and listed.folder.name == world.folder.name
    listed.folder.mkdir(parents=True)
    shutil.copytree(world.folder / "inputs", listed.folder / "inputs")
    shutil.copy(world.folder / "craters.parquet", listed.folder / "craters.parquet")
    listed.prepare()
    assert listed.catalog_csv != world.catalog_csv and listed.catalog_csv.parent == listed.folder
    drawn = pd.read_parquet(world.folder / "craters.parquet")
    erased = rim_erased_fraction(drawn)
    every = pd.read_csv(world.catalog_csv, usecols=["CRATER_ID"])["CRATER_ID"]
    kept = pd.read_csv(listed.catalog_csv, usecols=["CRATER_ID"])["CRATER_ID"]
    assert set(every) == set(drawn["id"])
    assert set(kept) == set(drawn["id"][erased <= 0.5]) and 0 < (erased > 0.5).sum() < 0.5 * len(drawn)
    with pytest.raises(ValueError, match="world.listing.max_rim_erased"):
        World(cache_dir=tmp_path, listing={"max_rim_erased": 1.5})


def test_tiles_carry_their_code_and_a_tile_built_by_other_code_is_reported(world, caplog):
    import logging

    from trn.world.tiles import tile_code, tile_code_digest

    spec = world.prepare()
    world.build([(9, 3)], n_jobs=1)
    path = spec.tile_path("shaded", 9, 3)
    assert tile_code(path) == tile_code_digest()
    again = World(cache_dir=world.folder.parent, n_jobs=1)  # the same world, checked afresh
    with caplog.at_level(logging.WARNING, logger="trn.world.world"):
        again.build([(9, 3)])
    assert not [r for r in caplog.records if "other tile code" in r.getMessage()]
    with rasterio.open(path, "r+") as ds:  # as if an older checkout had built it
        ds.update_tags(TRN_TILE_CODE="0123456789abcdef")
    again = World(cache_dir=world.folder.parent, n_jobs=1)
    with caplog.at_level(logging.WARNING, logger="trn.world.world"):
        again.build([(9, 3)])
    warned = [r.getMessage() for r in caplog.records if "other tile code" in r.getMessage()]
    assert len(warned) == 1 and "1 of the 1 cached tiles" in warned[0] and str(world.folder / "tiles") in warned[0]


def test_the_moonlike_world_draws_its_highlands_to_the_equilibrium_density_it_cites():
    """world=moonlike: on a wholly highland surface the small craters follow Trask's N(>= D) = 10^-1.1 D^-2
    per km^2 (the maria's production-shaped share plus the equilibrium-shaped excess), within 10 % from 1 to
    4 km; world=synthetic draws the production function, far below it at 4 km; the roughness is a quarter."""
    from trn.bench.navigation import _compose
    from trn.world.catalog import MOON_AREA_KM2, draw_craters
    from trn.world.scene import EQUILIBRIUM_K

    cfg, default = _compose(["world=moonlike"]).world, _compose(["world=synthetic"]).world
    assert cfg.roughness.amplitude_m == default.roughness.amplitude_m / 4
    highland = lambda lat, lon: np.ones_like(lat)  # noqa: E731

    def drawn_density(small, d):  # N(>= d) per km^2 of the craters drawn in [min, 5 km)
        craters = draw_craters(small.min_diameter_km, 5.0, small.n1_highland, small.n1_mare, highland,
                               np.random.default_rng(0), shape=small.get("shape", "production"))  # fmt: skip
        return (craters["diameter_km"].to_numpy() >= d).sum() / MOON_AREA_KM2

    for d in (1.0, 2.0, 4.0):  # plus the curve's own tail above 5 km (the real catalog's craters there)
        drawn = drawn_density(cfg.small_craters, d) + EQUILIBRIUM_K * 5.0**-2
        assert drawn == pytest.approx(EQUILIBRIUM_K * d**-2, rel=0.10)
    tail = cumulative_density(5.0, default.small_craters.n1_highland)
    assert drawn_density(default.small_craters, 4.0) + tail < 0.2 * EQUILIBRIUM_K * 4.0**-2
    with pytest.raises(ValueError, match="world.small_craters.shape='saturated'"):
        World(small_craters={"shape": "saturated"})


def test_the_world_figure_shows_the_map_the_experiments_fly_beside_the_mosaic(world, tmp_path):
    """make world's figure: a column for the default world's camera view (map=world_sensed), none for a world
    whose experiments fly its own mosaic; that column is the sensed map's image, not the mosaic's."""
    import matplotlib.pyplot as plt

    from trn.bench.navigation import _compose
    from trn.tasks.build_world import _flown_map, patches_figure
    from trn.world.sensor import SensorMap

    assert _flown_map(_compose(["world=synthetic"])) == (None, "")
    # the default world flies its sensed map; built here on the tiny world (in this test's cache): the default
    # world's 1.8 M-crater catalog would be drawn into the repo's outputs/ on a fresh clone
    assert _compose(["world=moonlike"]).map._target_ == "trn.world.sensor.SensorMap"
    flown, name = _flown_map(_compose(["world=synthetic_tiny", "map=world_sensed", f"paths.output_dir={tmp_path}"]))
    assert isinstance(flown, SensorMap) and "120° az 15° el" in name
    places, labels = [(-35.0, 123.0, "test")], {"min_diameter_km": 1.5}
    with WorldMap(world, "dem") as dem, WorldMap(world, "albedo") as albedo:
        source = DemSunMap(dem, albedo, sun_azimuth_deg=120.0, sun_elevation_deg=15.0)
        sensed = SensorMap(source, {"psf_sigma_px": 0.7}, seed=0)
        fig = patches_figure(world, OrthoCamera(), places, [10.0], labels, flown=sensed, flown_name="sensed")
        expected = sensed.render(OrthoCamera(), pose_at(-35.0, 123.0))
    axes = fig.get_axes()
    assert [a.get_title() for a in axes][1] == "as flown: sensed" and len(axes) == 4
    shown = axes[1].get_images()[0].get_array()
    assert np.corrcoef(np.asarray(shown, float).ravel(), expected.astype(float).ravel())[0, 1] > 0.99
    plt.close(fig)
    flown.close()
