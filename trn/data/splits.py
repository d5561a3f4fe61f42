"""The dataset splits of ``data.datasets`` (train, test, trajectory, characterization): each rendered and
labelled once into a folder (see ``trn.data.dataset_folder``) named by the hash of everything that decides
its content, and reused until that config changes."""

from __future__ import annotations

from pathlib import Path

from hydra.utils import instantiate
from omegaconf import DictConfig, OmegaConf

from trn.data.cache import cached_folder
from trn.data.catalog.index import CraterIndex
from trn.data.dataset_folder import write_dataset


def dataset_key(cfg: DictConfig, split: str) -> dict:
    """Everything that decides a dataset's content; its hash names the cache folder."""
    pick = lambda node: OmegaConf.to_container(node, resolve=True)  # noqa: E731
    return {
        "split": split,
        "frames": pick(cfg.data.datasets[split]),
        "camera": pick(cfg.camera),
        "map": pick(cfg.map),
        "catalog": pick(cfg.catalog),
        "labels": pick(cfg.data.labels),
        "dem": pick(cfg.data.dem) if isinstance(cfg.data.get("dem"), DictConfig) else cfg.data.get("dem"),
        "normalize": pick(cfg.data.normalize),
    }


def terrain_heights(cfg: DictConfig, world_map):
    """The DEM the labels measure crater relief on (`data.dem`): `auto` -- the world's own DEM when the map
    is a synthetic world, else none; null -- none (every catalog crater labelled); or a map config, e.g. a
    LOLA DEM GeoTIFF beside the real WAC mosaic."""
    spec = cfg.data.get("dem", "auto")
    if spec is None:
        return None
    if spec == "auto":
        world_map = getattr(world_map, "source", world_map)  # seen through a sensor (map=world_sensed): its source
        if hasattr(world_map, "dem"):  # shaded from the world's DEM per patch (map=world_dem_sun)
            return world_map.dem
        if getattr(world_map, "world", None) is not None:  # a layer of a world (map=world_shaded): its dem layer
            return type(world_map)(world_map.world, "dem")
        return None
    if isinstance(spec, str):
        raise ValueError(f"data.dem={spec!r}: expected auto, null or a map config (_target_: ...)")
    return instantiate(spec)


def dataset_folder(cfg: DictConfig, split: str, world_map=None, index=None, camera=None) -> tuple[Path, bool]:
    """The cached folder of a dataset split, built first if absent (the maps and catalog are opened only
    then, unless given). Returns (folder, was_cached)."""
    if split not in cfg.data.datasets:
        raise KeyError(f"dataset split {split!r} is not in data.datasets: {list(cfg.data.datasets)}")

    def build(tmp: Path) -> None:
        m = world_map if world_map is not None else instantiate(cfg.map)
        idx = index if index is not None else CraterIndex(instantiate(cfg.catalog))
        cam = camera if camera is not None else instantiate(cfg.camera)
        frames = instantiate(cfg.data.datasets[split])
        dem = terrain_heights(cfg, m)
        write_dataset(tmp, frames, m, idx, cam, dict(cfg.data.labels), dict(cfg.data.normalize), desc=split,
                      dem_map=dem)  # fmt: skip

    return cached_folder(Path(cfg.paths.cache_dir) / "datasets", split, dataset_key(cfg, split), build)
