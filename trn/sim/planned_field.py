"""What the filter's gravity leaves out of the truth's over a Monte Carlo's planned arcs, along the local axes.

`python -m trn.sim.planned_field +experiment=mc_5km` prints, over the arcs the Gauss-Markov fit uses (drawn like
the truths: `trn.sim.truths.TruthModel.planning_arcs`), what the truth's field (GRGM900C to
`data.datasets.trajectory.gravity_degree`) has beyond the filter's (`filter.gravity_degree`) along up, along
track and cross track: the mean and rms per axis (`filter.acceleration_sigma=auto` takes the rms) and the spread
of the arcs' means. And the along-track velocity error an unestimated mean radial pull g_up gives a filter whose
radius the altimeter holds: v^2 / r = g sets the speed, dv = r g_up / 2v (positive g_up: the truth is pulled down
less than the filter thinks, and the filter flies faster).
"""

from __future__ import annotations

import numpy as np
from omegaconf import DictConfig, OmegaConf

from trn import REPO_ROOT
from trn.geo.constants import GM_MOON
from trn.nav import gravity as sh
from trn.nav.dynamics import truth_orbit
from trn.sim.setup import PLAN_ARCS
from trn.sim.truths import TruthModel


def _plain(node):
    return OmegaConf.to_container(node, resolve=True) if node is not None else None


def planned_field(cfg: DictConfig) -> dict[str, np.ndarray | float | int]:
    """The truth's field beyond the filter's over the config's planned arcs: per local axis (up, along, cross)
    `mean_mps2`, `rms_mps2`, `arc_mean_std_mps2` (3,), the radial pull's along-track velocity error
    `along_velocity_error_mps` (r g_up / 2v), `arcs` and both degrees."""
    task, traj = cfg.task, cfg.data.datasets.trajectory
    degree = sh.truth_gravity_degree(traj)
    if degree < 2:
        raise ValueError("data.datasets.trajectory.gravity_degree: the truth is a point mass, nothing is left out")
    model = TruthModel.from_config(_plain(task.get("dispersions")), None, None, None, _plain(task.get("spread")))
    own_degree = int(cfg.get("filter", {}).get("gravity_degree") or 0)
    field = sh.truth_gravity(degree, traj.get("gravity_file"))
    own = sh.truth_gravity(own_degree, traj.get("gravity_file")) if own_degree >= 2 else None
    comps, speed, radius = [], [], []
    for spec in model.planning_arcs(_plain(traj), int(task.get("seed", 0)), PLAN_ARCS):
        frames = truth_orbit(**{k: v for k, v in spec.items() if k != "_target_"})
        comps.append(sh.left_out_along_local_axes(frames, field, float(traj.get("mu", GM_MOON)), own))
        speed.append(np.linalg.norm(frames[["vx", "vy", "vz"]].to_numpy(), axis=1).mean())
        radius.append(np.linalg.norm(frames[["x", "y", "z"]].to_numpy(), axis=1).mean())
    c = np.concatenate(comps)
    mean = c.mean(axis=0)
    return {"degree": degree, "filter_degree": own_degree, "arcs": len(comps), "mean_mps2": mean,
            "rms_mps2": np.sqrt(np.mean(c**2, axis=0)),
            "arc_mean_std_mps2": np.array([x.mean(axis=0) for x in comps]).std(axis=0),
            "along_velocity_error_mps": float(np.mean(radius) * mean[0] / (2.0 * np.mean(speed)))}  # fmt: skip


def main(argv: list[str] | None = None) -> dict:
    """`python -m trn.sim.planned_field [hydra overrides]` (a Monte Carlo experiment: it needs `task.spread`)."""
    import sys

    from hydra import compose, initialize_config_dir

    from trn.config import register_resolvers

    register_resolvers()
    with initialize_config_dir(config_dir=str(REPO_ROOT / "conf"), version_base="1.3"):
        cfg = compose("run", overrides=list(sys.argv[1:] if argv is None else argv))
    if "spread" not in cfg.get("task", {}):
        raise SystemExit("trn.sim.planned_field: not a Monte Carlo config (no task.spread); try +experiment=mc_5km")
    out = planned_field(cfg)
    own = f"degree {out['filter_degree']}" if out["filter_degree"] >= 2 else "point mass"
    print(f"over {out['arcs']} planned arcs (task.spread), degree {out['degree']} minus the filter's {own}, "
          "along (up, along track, cross track):")  # fmt: skip
    for name in ("mean_mps2", "rms_mps2", "arc_mean_std_mps2"):
        print(f"  {name:18s} " + ", ".join(f"{v:+.2e}" for v in out[name]) + " m/s^2")
    print(f"  a mean radial pull left unestimated, the radius held: along-track velocity error "
          f"{out['along_velocity_error_mps']:+.3f} m/s")  # fmt: skip
    return out


if __name__ == "__main__":
    main()
