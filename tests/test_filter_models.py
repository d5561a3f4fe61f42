"""The filter's models of what it does not know: the Gauss-Markov acceleration states (unmodelled gravity),
the misalignment's consider term (and its velocity sensitivity), the catalog error's track inflation."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest

from tests.test_nav import _monte_carlo, _state
from trn.geo.constants import GM_MOON
from trn.geo.frames import local_axes
from trn.nav import dynamics
from trn.nav import gravity as sh
from trn.sim.montecarlo import run_trials
from trn.sim.summary import nees_band, per_frame


@pytest.mark.parametrize("integrator", ["rk4", "kinematic"])
def test_the_nine_state_transition_matches_finite_differences(integrator):
    x = np.concatenate([_state(), [3e-4, -2e-4, 1e-4]])
    F = dynamics.transition_jacobian(x, 1.0, integrator=integrator, acceleration_time_s=200.0)
    num = np.zeros((9, 9))
    for j in range(9):
        h = 1.0  # f is linear in v and a_u; in r, 1 m is small against 1,800 km
        d = np.zeros(9)
        d[j] = h
        f = [dynamics.propagate(x + s * d, 1.0, integrator=integrator, acceleration_time_s=200.0) for s in (1, -1)]
        num[:, j] = (f[0] - f[1]) / (2 * h)
    np.testing.assert_allclose(F, num, rtol=1e-6, atol=1e-9)
    assert F[6, 6] == pytest.approx(np.exp(-1.0 / 200.0))


def test_gauss_markov_noise_is_the_exact_discretisation():
    dt, sigma_acc, sigma_u, tau = 2.0, 1e-5, 3e-4, 150.0
    Q = dynamics.gauss_markov_noise(dt, sigma_acc, sigma_u, tau)
    assert np.allclose(Q, Q.T) and np.linalg.eigvalsh(Q).min() > -1e-30
    phi = np.exp(-dt / tau)
    np.testing.assert_allclose(np.diag(Q)[6:], sigma_u**2 * (1 - phi**2), rtol=1e-9)  # stationary variance kept
    # Without the Gauss-Markov part it is the white-acceleration Q
    Q0 = dynamics.gauss_markov_noise(dt, sigma_acc, 0.0, tau)
    np.testing.assert_allclose(Q0[:6, :6], dynamics.process_noise(dt, sigma_acc), rtol=1e-9, atol=1e-30)
    # The stationary covariance of the 9-state linear model is reproduced by F P F' + Q (a_u block)
    F = np.eye(9)
    F[6:, 6:] *= phi
    P = np.diag([0] * 6 + [sigma_u**2] * 3)
    np.testing.assert_allclose((F @ P @ F.T + Q)[6:, 6:], P[6:, 6:], rtol=1e-9)


def test_the_gauss_markov_fit_recovers_sigma_and_tau_of_a_synthetic_process():
    rng = np.random.default_rng(0)
    dt, sigma, tau = 1.0, 2e-4, 40.0
    phi = np.exp(-dt / tau)
    arcs = []
    for _ in range(60):
        a = np.empty((600, 3))
        a[0] = rng.normal(0, sigma, 3)
        for k in range(1, 600):
            a[k] = phi * a[k - 1] + rng.normal(0, sigma * np.sqrt(1 - phi**2), 3)
        arcs.append(a)
    fit = sh.gauss_markov_fit(arcs, dt)
    assert fit["sigma_per_axis_mps2"] == pytest.approx(sigma, rel=0.08)
    assert fit["tau_s"] == pytest.approx(tau, rel=0.2)
    # A constant vector never decorrelates: tau is the arcs' duration
    assert sh.gauss_markov_fit([np.tile([1e-4, 0, 0], (100, 1))], dt)["tau_s"] == pytest.approx(99.0)


def test_the_misalignment_consider_term_moves_the_velocity_as_an_offset_that_turns_with_the_orbit():
    """An along-track offset that moves with the spacecraft is the same orbit a little ahead: rotating the
    state about the orbit normal by theta moves r by b = theta n x r and v by theta n x v. The consider
    sensitivity S maps b to that whole state offset."""
    x = _state()
    r, v = x[3:], x[:3]
    n = np.cross(r, v) / np.linalg.norm(np.cross(r, v))
    theta = 40.0 / np.linalg.norm(r)  # 40 m along track
    b = theta * np.cross(n, r)
    mc = _monte_carlo(sigma_px=0.5, n=2)
    nav = mc.navigator
    nav.consider_sigma_m = 1.0
    C = nav.reported_covariance(x, np.zeros((6, 6)))  # = S S' for sigma 1
    # S S' b_hat b_hat' ... check S b through the covariance of the offset direction: C = S S', S = [W H; H]
    up = r / np.linalg.norm(r)
    H = np.eye(3) - np.outer(up, up)
    S = np.vstack([np.cross(np.cross(r, v) / (r @ r), H.T).T, H])
    np.testing.assert_allclose(C, S @ S.T, atol=1e-15)
    dx = S @ b
    np.testing.assert_allclose(dx[3:], b, rtol=1e-9)
    np.testing.assert_allclose(dx[:3], theta * np.cross(n, v), rtol=1e-3, atol=1e-6)


@pytest.mark.slow  # 22 s: two 8-trial Monte Carlos; +experiment=mc_5km_white is the full check
def test_gauss_markov_states_make_the_filter_consistent_on_a_harmonic_truth(tmp_path):
    """The truth in GRGM900C to degree 20, the filter a point mass: white Q alone cannot describe the slowly
    varying 2e-4 m/s^2 it leaves out; three Gauss-Markov states fitted to it along the trajectory can."""
    truth = dynamics.truth_orbit(n=300, inclination_deg=85.0, raan_deg=165.0, gravity_degree=20)
    r = truth[["x", "y", "z"]].to_numpy()
    fit = sh.gauss_markov_fit([sh.unmodelled_acceleration(r, sh.truth_gravity(20), GM_MOON)], 1.0)
    n_trials, lo_hi = 8, nees_band(8)
    inside = {}
    for name, kw in (("white", {}), ("gauss-markov", {"acceleration_sigma": fit["sigma_per_axis_mps2"],
                                                     "acceleration_time_s": fit["tau_s"]})):  # fmt: skip
        mc = _monte_carlo(sigma_px=0.1, sigma_acc=1e-5, adaptive=False, truth=truth, nav=kw)
        table, _ = run_trials(mc, n_trials, tmp_path / name, n_jobs=1, progress=False)
        stats = per_frame(table)
        inside[name] = float(((stats["nees"] >= lo_hi[0]) & (stats["nees"] <= lo_hi[1])).mean())
    assert inside["gauss-markov"] >= 0.85, inside
    assert inside["white"] < inside["gauss-markov"] - 0.2, inside


def test_the_unmodelled_gravity_of_the_default_orbit_is_mostly_a_pull_along_track():
    """What `python -m trn.nav.gravity +experiment=mc_5km` prints: GRGM900C to degree 20 less the point mass
    along the default 100 km, 85 deg orbit over the held-out band is mostly a near-constant along-track pull
    (mean ~ rms), above the per-axis sigma of the filter's isotropic Gauss-Markov fit."""
    truth = dynamics.truth_orbit(n=300, inclination_deg=85.0, raan_deg=165.0, gravity_degree=20)
    field = sh.truth_gravity(20)
    local = sh.local_components(truth, field, GM_MOON)
    (up, along, cross), mean = local["rms_mps2"], local["mean_mps2"]
    r = truth[["x", "y", "z"]].to_numpy()
    sigma = sh.gauss_markov_fit([sh.unmodelled_acceleration(r, field, GM_MOON)], 1.0)["sigma_per_axis_mps2"]
    assert np.sqrt((up**2 + along**2 + cross**2) / 3) == pytest.approx(sigma, rel=1e-9)
    assert along > 1.3 * sigma and along > 2 * max(up, cross) and abs(mean[1]) > 0.9 * along


def test_a_filter_with_the_truths_field_propagates_the_truth():
    """filter.gravity_degree: the filter's RK4 step with the field's non-central terms follows the accurately
    integrated degree-20 truth; the point mass drifts from it (the unmodelled pull)."""
    truth = dynamics.truth_orbit(n=61, inclination_deg=85.0, raan_deg=165.0, gravity_degree=20)
    x0 = truth[["vx", "vy", "vz", "x", "y", "z"]].to_numpy()
    field = sh.truth_gravity(20)
    x_field, x_point = x0[0].copy(), x0[0].copy()
    for _ in range(60):
        x_field = dynamics.propagate(x_field, 1.0, field=field, mu=field.gm)
        x_point = dynamics.propagate(x_point, 1.0, mu=field.gm)
    assert np.linalg.norm(x_field[3:] - x0[-1][3:]) < 0.01  # m, after 60 s
    assert np.linalg.norm(x_point[3:] - x0[-1][3:]) > 0.1


def test_the_gauss_markov_fit_carries_only_what_the_filters_field_leaves_out():
    from trn.sim.setup import acceleration_model

    traj = {"_target_": "trn.nav.dynamics.truth_orbit", "n": 200, "dt_s": 1.0, "altitude_km": 100.0,
            "inclination_deg": 85.0, "raan_deg": 165.0, "arg_lat0_deg": 0.0, "gravity_degree": 20}  # fmt: skip
    from omegaconf import OmegaConf

    cfg = OmegaConf.create(traj)
    auto = {"acceleration_sigma": "auto", "acceleration_time_s": "auto"}

    def rms(kw):  # auto: one sigma per local axis
        sigma = acceleration_model(cfg, None, {**auto, **kw})["acceleration_sigma"]
        assert len(sigma) == 3
        return float(np.sqrt(np.mean(np.square(sigma))))

    point, ten, same = rms({}), rms({"gravity_degree": 10}), rms({"gravity_degree": 20})
    assert 0 < ten < point and same < 1e-3 * ten  # what is left: the two GM constants differ (~1e-8 m/s^2)


def test_over_the_default_spread_only_the_oblateness_pulls_every_pass_alike(tmp_path):
    """Why the truths spread and the filter carries degree 2 (conf/task/monte_carlo.yaml, conf/filter/ekf.yaml):
    along the planned arcs what a point mass leaves out pulls along track the same way on every pass (the
    zonal J2, over the same latitudes), and beyond degree 2 the pull takes either sign from pass to pass, as
    a zero-mean prior assumes; the fit over the spread is the rms over every arc, not one arc's. And why the
    sigma is per local axis: beyond degree 2 the pull is mostly radial over this band (the fit's up sigma
    well above the along- and cross-track ones), which an isotropic sigma underrates."""
    from omegaconf import OmegaConf

    from tests.test_experiments_compose import compose_experiment
    from trn.geo.constants import GM_MOON
    from trn.nav import gravity as sh
    from trn.nav.dynamics import truth_orbit
    from trn.sim.setup import PLAN_ARCS, acceleration_model
    from trn.sim.truths import TruthModel

    cfg = compose_experiment("mc_5km_white", tmp_path)
    nominal = OmegaConf.to_container(cfg.data.datasets.trajectory, resolve=True)
    model = TruthModel.from_config(OmegaConf.to_container(cfg.task.dispersions), None, None, None,
                                   OmegaConf.to_container(cfg.task.spread))  # fmt: skip
    specs = model.planning_arcs(nominal, 0, PLAN_ARCS)
    field = sh.truth_gravity(20, nominal["gravity_file"])
    oblate = sh.truth_gravity(2, nominal["gravity_file"])
    along = {0: [], 2: []}
    arcs = []
    for spec in specs:
        spec = {k: v for k, v in spec.items() if k != "_target_"}
        frames = truth_orbit(**{**spec, "n": 200, "dt_s": 2.5})
        arcs.append(frames)
        r, v = frames[["x", "y", "z"]].to_numpy(), frames[["vx", "vy", "vz"]].to_numpy()
        point = sh.unmodelled_acceleration(r, field, GM_MOON)
        for degree, a in ((0, point), (2, point - sh.non_central(r, oblate))):
            along[degree].append(np.einsum("nij,nj->ni", local_axes(v, r), a)[:, 1].mean())
    point_mass, beyond_2 = np.array(along[0]), np.array(along[2])
    assert abs(point_mass.mean()) > 2.0 * point_mass.std()  # one sign, pass after pass
    assert (beyond_2 > 0).sum() >= 3 and (beyond_2 < 0).sum() >= 3
    assert abs(beyond_2.mean()) < beyond_2.std()
    auto = {"acceleration_sigma": "auto", "acceleration_time_s": "auto", "gravity_degree": 2}
    spread = acceleration_model(cfg.data.datasets.trajectory, arcs, auto)["acceleration_sigma"]
    one = acceleration_model(cfg.data.datasets.trajectory, arcs[:1], auto)["acceleration_sigma"]
    local = np.concatenate([
        np.einsum("nij,nj->ni", local_axes(f[["vx", "vy", "vz"]].to_numpy(), f[["x", "y", "z"]].to_numpy()),
                  sh.unmodelled_acceleration(f[["x", "y", "z"]].to_numpy(), field, GM_MOON)
                  - sh.non_central(f[["x", "y", "z"]].to_numpy(), oblate))
        for f in arcs])  # fmt: skip
    np.testing.assert_allclose(spread, np.sqrt(np.mean(local**2, axis=0)), rtol=1e-9)  # rms per local axis
    assert spread != pytest.approx(one, rel=0.05)
    up, along_sigma, cross = spread
    assert up > 1.5 * along_sigma and up > 1.5 * cross


def test_a_sigma_per_local_axis_follows_the_state_and_equals_the_isotropic_one_when_all_three_agree():
    """filter.acceleration_sigma as [up, along, cross]: the Gauss-Markov states' prior and Q are T' diag T at the
    current estimate (its local axes T), so equal sigmas are the isotropic filter; unequal ones put the
    variance on the local axes; a wrong length is refused, naming the key."""
    from trn.nav.navigator import CraterNavigator

    x = _state()
    mc = _monte_carlo(sigma_px=0.5, n=2)
    base = {"camera": mc.navigator.camera, "index": mc.navigator.index, "matcher": mc.navigator.matcher, "dt": 1.0,
            "sigma_acc": 1e-5, "acceleration_time_s": 250.0}  # fmt: skip
    fixed = CraterNavigator(**base, acceleration_sigma=2e-4)
    same = CraterNavigator(**base, acceleration_sigma=[2e-4, 2e-4, 2e-4])
    assert same.acceleration_axes == "local" and fixed.acceleration_axes == "fixed"
    P0 = np.eye(6)
    np.testing.assert_allclose(same.initial_covariance(P0, x), fixed.initial_covariance(P0), rtol=1e-12, atol=1e-20)
    np.testing.assert_allclose(same.process_noise(x), fixed.process_noise(x), rtol=1e-9, atol=1e-24)
    local = CraterNavigator(**base, acceleration_sigma=[3e-4, 1e-4, 5e-5])
    T = local_axes(x[:3], x[3:6])
    A = local.initial_covariance(P0, x)[6:9, 6:9]
    np.testing.assert_allclose(T @ A @ T.T, np.diag([3e-4, 1e-4, 5e-5]) ** 2, rtol=1e-9, atol=1e-20)
    Q = local.process_noise(x)
    np.testing.assert_allclose(Q, dynamics.gauss_markov_noise(1.0, 1e-5, A, 250.0), rtol=1e-9, atol=1e-24)
    # Q moves with the state: a quarter orbit on, the radial variance sits on another Moon-fixed axis
    later = np.concatenate([x[3:6] * -np.linalg.norm(x[:3]) / np.linalg.norm(x[3:6]), x[:3] * np.linalg.norm(
        x[3:6]) / np.linalg.norm(x[:3])])  # fmt: skip
    assert not np.allclose(local.process_noise(later), Q, rtol=1e-3, atol=0.0)
    # and a state is needed for it
    with pytest.raises(ValueError, match="per local axis"):
        local.initial_covariance(P0)
    with pytest.raises(ValueError, match="filter.acceleration_sigma"):
        CraterNavigator(**base, acceleration_sigma=[1e-4, 2e-4])


def test_a_first_frame_with_no_match_and_no_altimeter_leaves_the_filter_healthy():
    """The local-axis prior T' diag T is symmetric only up to round-off; a trial whose first frame matched
    nothing, with no altimeter, kept that P unsymmetrised and the health check stopped it at frame 0 (8 of
    mc_1km_500_guarded's 500 trials until 2026-12-18). For many states, the prior is exactly symmetric and such
    a frame leaves the filter healthy and unchanged."""
    from trn.nav.ekf import is_spd
    from trn.nav.navigator import CraterNavigator, Frame

    mc = _monte_carlo(sigma_px=0.5, n=2)
    nav = CraterNavigator(mc.navigator.camera, mc.navigator.index, mc.navigator.matcher, dt=1.0, sigma_acc=1e-5,
                          acceleration_sigma=[3.6e-4, 1.8e-4, 1.9e-4], acceleration_time_s=320.0)  # fmt: skip
    rng = np.random.default_rng(0)
    empty = pd.DataFrame(columns=["x", "y", "a", "b", "theta_deg"])
    for _ in range(50):
        x = nav.initial_state(_state() + np.concatenate([rng.normal(0, 10, 3), rng.normal(0, 1e3, 3)]))
        P = nav.initial_covariance(np.diag([100.0] * 3 + [1e6] * 3), x)
        assert np.array_equal(P, P.T) and is_spd(P)
        x1, P1, info = nav.update(x, P, Frame(detections=empty, C=None), 0)
        assert info.healthy and info.matched == 0 and np.array_equal(P1, P)


def test_the_field_bound_with_sigmas_per_local_axis():
    """The field-unknown bound (`acceleration_axes='local'`) equals the isotropic one when the three sigmas
    agree, and a larger radial sigma raises it."""
    from trn.sim.bound import simulated_system_bound

    truth = dynamics.truth_orbit(n=60, inclination_deg=85.0, raan_deg=165.0)
    mc = _monte_carlo(sigma_px=0.5, truth=truth)
    Phi = dynamics.truth_transition(mc.x_true, 1.0)

    def steady(sigma, axes):
        B = simulated_system_bound(mc, 0.5, dynamics.OMEGA_MOON, transitions=Phi, acceleration_sigma=sigma,
                                   acceleration_time_s=300.0, acceleration_axes=axes)  # fmt: skip
        return float(np.sqrt(np.trace(B[-10:, :3, :3], axis1=1, axis2=2)).mean())  # velocity, m/s

    iso = steady(2e-4, "fixed")
    assert steady(np.array([2e-4, 2e-4, 2e-4]), "local") == pytest.approx(iso, rel=1e-9)
    assert steady(np.array([8e-4, 2e-4, 2e-4]), "local") > steady(np.array([2e-4, 2e-4, 2e-4]), "local")


def test_what_the_filters_field_leaves_out_over_the_planned_arcs_is_mostly_a_radial_pull(capsys):
    """`python -m trn.sim.planned_field +experiment=mc_5km`: over the planned arcs beyond the filter's degree 2,
    the pull is mostly radial and of one sign (the mean up above its spread between arcs), the rms per axis is
    what `filter.acceleration_sigma=auto` fits, and the along-track velocity error such a pull gives, r g_up /
    2v, is the size of the CNN runs' bias (experiments/mc_5km)."""
    from trn.sim.planned_field import main

    out = main(["+experiment=mc_5km"])
    assert "along-track velocity error" in capsys.readouterr().out
    (up, along, cross), mean = out["rms_mps2"], out["mean_mps2"]
    assert out["filter_degree"] == 2 and out["arcs"] == 24
    assert mean[0] > out["arc_mean_std_mps2"][0] and up > 1.5 * max(along, cross)
    dv = out["along_velocity_error_mps"]
    assert dv == pytest.approx(mean[0] * (1737.4e3 + 100e3) / (2 * 1633.0), rel=0.05) and 0.05 < dv < 0.3


def test_the_fit_leaves_a_filter_without_acceleration_states_alone():
    """filter.acceleration_sigma=null with acceleration_time_s still auto (mc_5km_white_known_field): no states,
    and no error formatting a sigma that is not there; a number or three given by hand pass through."""
    from omegaconf import OmegaConf

    from trn.sim.setup import acceleration_model

    traj = {"_target_": "trn.nav.dynamics.truth_orbit", "n": 50, "dt_s": 1.0, "altitude_km": 100.0,
            "inclination_deg": 85.0, "raan_deg": 165.0, "arg_lat0_deg": 0.0, "gravity_degree": 20}  # fmt: skip
    cfg = OmegaConf.create(traj)
    assert acceleration_model(cfg, None, {"acceleration_sigma": None, "acceleration_time_s": "auto"})[
        "acceleration_sigma"] is None  # fmt: skip
    given = acceleration_model(cfg, None, {"acceleration_sigma": [3e-4, 2e-4, 1e-4], "acceleration_time_s": "auto"})
    assert given["acceleration_sigma"] == [3e-4, 2e-4, 1e-4] and given["acceleration_time_s"] > 0
    one = acceleration_model(cfg, None, {"acceleration_sigma": 2e-4, "acceleration_time_s": 100.0})
    assert one == {"acceleration_sigma": 2e-4, "acceleration_time_s": 100.0}


def test_the_boresight_rotation_state_recovers_a_turned_image():
    """filter.rotation_state: detections of the true craters turned by psi = 1e-3 rad about the image centre; the
    filter at the true state, updated frame after frame with them, estimates psi (one constant state) within
    its own 3 sigma and far inside its prior -- a turn is seen in the spread of a frame's craters, which no
    position offset imitates."""
    from trn.nav.navigator import CraterNavigator, Frame

    mc = _monte_carlo(sigma_px=0.2, n=2)
    base = {"camera": mc.navigator.camera, "index": mc.navigator.index, "matcher": mc.navigator.matcher, "dt": 1.0,
            "sigma_px": 0.2, "adaptive_r": False}  # fmt: skip
    nav = CraterNavigator(**base, rotation_state=True, rotation_sigma_rad=4e-3)
    assert nav.n_states == 7 and nav.rotation_index == 6
    x_true = mc.x_true[0]
    seen = nav.predicted_craters(x_true)
    assert len(seen["x"]) >= 5
    psi, (cx, cy) = 1e-3, nav.camera.center
    rng = np.random.default_rng(1)

    def frame():
        u, v = seen["x"] - cx, seen["y"] - cy
        det = {"x": cx + u - psi * v + rng.normal(0, 0.2, len(u)), "y": cy + v + psi * u + rng.normal(0, 0.2, len(u)),
               "a": seen["a"], "catalog_row": seen["catalog_row"]}  # fmt: skip
        return Frame(detections=det)

    x, P = nav.initial_state(x_true), nav.initial_covariance(np.diag([1.0] * 3 + [50.0**2] * 3))
    assert P[6, 6] == pytest.approx(4e-3**2)
    for k in range(30):
        x, P, info = nav.update(x, P, frame(), k)
        assert info.used == len(seen["x"])
    sigma = float(np.sqrt(P[6, 6]))
    assert abs(x[6] - psi) < 3 * sigma and sigma < 0.1 * 4e-3


def test_the_camera_scale_state_recovers_a_scaled_image():
    """filter.scale_state: detections of the true craters scaled by 1 + s (s = 2e-3) about the image centre,
    with the altitude fixed by the altimeter (else a scale is an altitude); the filter at the true state
    estimates s (one constant state after the turn) within its own 3 sigma and inside a tenth of its prior, and
    with no scale error it stays within 3 sigma of zero."""
    from trn.nav.navigator import CraterNavigator, Frame

    mc = _monte_carlo(sigma_px=0.2, n=2)
    base = {"camera": mc.navigator.camera, "index": mc.navigator.index, "matcher": mc.navigator.matcher, "dt": 1.0,
            "sigma_px": 0.2, "adaptive_r": False, "altimeter_sigma_m": 1.0}  # fmt: skip
    x_true = mc.x_true[0]
    altitude = float(np.linalg.norm(x_true[3:6]) - mc.navigator.radius)
    for s_true in (2e-3, 0.0):
        nav = CraterNavigator(**base, rotation_state=True, rotation_sigma_rad=4e-3, scale_state=True,
                              scale_sigma=1e-2)  # fmt: skip
        assert nav.n_states == 8 and (nav.rotation_index, nav.scale_index) == (6, 7)
        seen = nav.predicted_craters(x_true)
        (cx, cy), rng = nav.camera.center, np.random.default_rng(2)
        x, P = nav.initial_state(x_true), nav.initial_covariance(np.diag([1.0] * 3 + [50.0**2] * 3))
        assert P[7, 7] == pytest.approx(1e-2**2)
        for k in range(30):
            det = {"x": cx + (1 + s_true) * (seen["x"] - cx) + rng.normal(0, 0.2, len(seen["x"])),
                   "y": cy + (1 + s_true) * (seen["y"] - cy) + rng.normal(0, 0.2, len(seen["x"])),
                   "a": seen["a"], "catalog_row": seen["catalog_row"]}  # fmt: skip
            x, P, info = nav.update(x, P, Frame(detections=det, altitude_m=altitude), k)
            assert info.used == len(seen["x"])
        sigma = float(np.sqrt(P[7, 7]))
        assert abs(x[7] - s_true) < 3 * sigma and sigma < 0.1 * 1e-2
