"""Monte Carlo speed, side by side in one run: trials/s (500 frames each) of trn's EKF against the same
loop with the Kalman predict/update done by filterpy's `ExtendedKalmanFilter` on the same inputs (same
matcher, gating, detections and seeds), then the full 500-trial `mc_1km_500` in `simulated` mode on all
cores, against the issue's 2-minute target."""

from __future__ import annotations

import os
import shutil
import tempfile
import time
from pathlib import Path

import numpy as np

from trn.nav.ekf import Innovation, innovation, symmetrize
from trn.nav.navigator import CraterNavigator


class FilterpyNavigator(CraterNavigator):
    """trn's navigator with filterpy doing the Kalman arithmetic (the reference implementation)."""

    def __init__(self, *args, **kwargs):
        from filterpy.kalman import ExtendedKalmanFilter

        super().__init__(*args, **kwargs)
        self.kf = ExtendedKalmanFilter(dim_x=6, dim_z=2)
        self.kf.predict_x = lambda u=0: setattr(self.kf, "x", self.f(self.kf.x))

    def predict(self, x, P):
        kf = self.kf
        kf.x, kf.P, kf.F, kf.Q = x.copy(), P.copy(), self.F(x), self.process_noise(x)
        kf.predict()
        return kf.x, symmetrize(kf.P)

    def kalman_update(self, x, P, z, hx, H, R, adaptive):
        inn = innovation(x, P, z, hx, H, R)
        if adaptive and len(z):
            inn.scale = max(1.0, inn.nis / len(z))
            R = R * inn.scale
        kf = self.kf
        kf.x, kf.P = x.copy(), P.copy()
        kf.update(z, HJacobian=lambda _x: H, Hx=lambda _x: hx, R=R)
        return kf.x, symmetrize(kf.P), Innovation(y=inn.y, S=kf.S, nis=inn.nis, scale=inn.scale)


def _compose(overrides: list[str]):
    from hydra import compose, initialize_config_dir

    from trn.config import register_resolvers

    register_resolvers()
    conf = Path(__file__).resolve().parents[2] / "conf"
    with initialize_config_dir(config_dir=str(conf), version_base="1.3"):
        return compose("run", overrides=overrides)


def run(n_trials: int = 6, full_trials: int = 500) -> dict[str, float]:
    from trn.sim.montecarlo import run_trials
    from trn.sim.setup import build_monte_carlo, setup_of

    cfg = _compose(["+experiment=mc_1km_500", "measurement=simulated", "logger=none"])
    mc, _ = build_monte_carlo(cfg, **setup_of(cfg.task), bounds=False)
    mc_ref, _ = build_monte_carlo(cfg, **setup_of(cfg.task), navigator_cls=FilterpyNavigator, bounds=False)
    mc.run_trial(0), mc_ref.run_trial(0)  # warm-up (imports, caches)
    rates, finals = {}, {}
    for name, m in (("trn", mc), ("filterpy", mc_ref)):
        start = time.perf_counter()
        runs = [m.run_trial(i) for i in range(1, 1 + n_trials)]
        rates[name] = n_trials / (time.perf_counter() - start)
        finals[name] = np.array([r["err_pos"].iloc[-1] for r in runs])
    same = float(np.abs(finals["trn"] - finals["filterpy"]).max())
    print(f"navigation: Monte Carlo trials of {len(mc.x_true)} frames (mc_1km_500, measurement=simulated), one core")
    print(f"  trn EKF             {rates['trn']:6.2f} trials/s")
    ratio = rates["trn"] / rates["filterpy"]
    print(f"  filterpy EKF step   {rates['filterpy']:6.2f} trials/s   trn / filterpy = {ratio:.2f}x"
          f"   (max |final error difference| {same:.2e} m)")  # fmt: skip
    out = {"trn_trials_per_s": rates["trn"], "filterpy_trials_per_s": rates["filterpy"]}
    if full_trials:
        folder = Path(tempfile.mkdtemp(prefix="trn-bench-mc-"))
        try:
            start = time.perf_counter()
            run_trials(mc, full_trials, folder, n_jobs=-1, progress=False)
            seconds = time.perf_counter() - start
        finally:
            shutil.rmtree(folder, ignore_errors=True)
        print(f"  {full_trials} trials on {os.cpu_count()} cores: {seconds:.0f} s (target: under 120 s; "
              f"{120 / seconds:.2f}x the target rate)")  # fmt: skip
        out["full_seconds"] = seconds
    return out
