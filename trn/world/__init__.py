"""The synthetic Moon: real craters and terrain from data/, small craters from the production
function, published crater morphology, lunar photometry with cast shadows. See ``World``."""

from __future__ import annotations

from trn.world.world import World, WorldMap


def world_map(world: World, layer: str = "shaded") -> WorldMap:
    """`map=world_shaded` (WAC-like uint8 mosaic) or a raw layer (`dem`, `albedo`)."""
    return WorldMap(world, layer)


def world_dem_sun(
    world: World,
    sun_azimuth_deg: float = 90.0,
    sun_elevation_deg: float = 20.0,
    lunar_lambert_L: float = 0.7,
    margin_px: int = 64,
    fill: float | None = None,
    penumbra_px: float = 0.0,
):
    """`map=world_dem_sun`: the world's DEM and albedo shaded per patch for any sun direction."""
    from trn.data.dem_sun import DemSunMap

    return DemSunMap(
        WorldMap(world, "dem"),
        WorldMap(world, "albedo"),
        sun_azimuth_deg,
        sun_elevation_deg,
        lunar_lambert_L,
        margin_px,
        fill,
        penumbra_px,
    )


def world_catalog(world: World, cache_dir: str | None = None, min_diameter_km: float = 0.0):
    """`catalog=world`: the world's catalog, read back through the Robbins 2018 loader."""
    from trn.data.catalog import read_robbins

    return read_robbins(world.catalog_csv, cache_dir=cache_dir, min_diameter_km=min_diameter_km)


__all__ = ["World", "WorldMap", "world_catalog", "world_dem_sun", "world_map"]
