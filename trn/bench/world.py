"""The default world's build (conf/run.yaml's `world`: world=moonlike since 2026-12-24): time and peak
memory on this machine against the targets (10 minutes, 8 GB). Builds a latitude-stratified sample -- 2 tiles of
every 10-degree tile row, so polar rows (the costliest) weigh as in the whole -- in a fresh cache, with the default
parallelism, and extrapolates to all tiles. `make world` prints the full build's own numbers."""

from __future__ import annotations

import tempfile
import time

from hydra.utils import instantiate

from trn.bench.navigation import _compose
from trn.world import World
from trn.world.tiles import peak_rss_mb

TARGET_S, TARGET_MB = 600.0, 8192.0


def run(columns: tuple[int, ...] = (3, 21)) -> dict[str, float]:
    with tempfile.TemporaryDirectory() as tmp:
        world: World = instantiate(_compose(["logger=none"]).world, cache_dir=tmp)
        start = time.perf_counter()
        world.prepare()
        prepare_s = time.perf_counter() - start
        nr, nc = world.prepare().n_tiles
        sample = [(r, c) for r in range(nr) for c in columns]
        report = world.build(sample)
        parent_mb = peak_rss_mb()  # includes what earlier bench sections held
        child_mb = report["worker_peak_mb"]
    full_s = prepare_s + report["seconds"] * (nr * nc) / len(sample)
    total_mb = parent_mb + world.n_jobs * child_mb
    print(
        f"world: the default world, {world.name} ({world.spec.width}x{world.spec.height} px, {nr * nc} tiles), "
        f"{world.n_jobs} worker processes"
    )
    print(
        f"  inputs + catalog {prepare_s:.1f} s; {len(sample)} sample tiles (2 per tile row) {report['seconds']:.1f} s"
    )
    print(
        f"  whole world, extrapolated: {full_s / 60:5.1f} min   target {TARGET_S / 60:.0f} min   "
        f"ratio {full_s / TARGET_S:.2f}"
    )
    print(
        f"  peak memory: {parent_mb:.0f} MB main + {world.n_jobs} x {child_mb:.0f} MB workers = {total_mb:.0f} MB"
        f"   target {TARGET_MB:.0f} MB   ratio {total_mb / TARGET_MB:.2f}"
    )
    return {"world_minutes": full_s / 60, "world_peak_mb": total_mb}
