"""Spherical-harmonic gravity of the Moon: the truth's field, which the filter does not model.

The shipped field is GRGM900C (Lemoine et al. 2014, GRL 41, doi:10.1002/2014GL060027) truncated to degree
and order 20, fully normalised coefficients with the field's own GM and reference radius (see
data/gravity/README.md for where the numbers come from). It is expressed in the Moon's principal-axis frame
(DE421 PA); trn treats that frame as its Moon-fixed frame. The catalogs' mean-Earth frame differs from it by
a rotation of about 0.03 deg (NAIF moon_080317.tf: 67.92", 78.56", 0.30"), which moves a degree-n pattern by
~n x 5e-4 of itself: ~1 % of the non-central acceleration at degree 20, ~2e-6 m/s^2 at 100 km.

The acceleration is Cunningham's recursion of the V_nm, W_nm functions (Montenbruck & Gill 2000, Satellite
Orbits, Sec. 3.2.4-3.2.5, eqs. 3.27-3.33), on coefficients de-normalised with eq. 3.14 -- exact to round-off
for the degrees used here (`MAX_DEGREE`). It works on many
positions at once (the leading axis), so the truth's Jacobians by finite differences cost one call.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from dataclasses import field as dc_field
from functools import lru_cache
from pathlib import Path

import numpy as np
import pandas as pd

from trn import REPO_ROOT

#: The field shipped with trn: GRGM900C to degree and order 20 (data/gravity/README.md).
DEFAULT_FIELD = REPO_ROOT / "data" / "gravity" / "grgm900c_deg20.csv"
#: Header keys every field file states, as `# key: value` lines before the `n,m,C,S` table.
HEADER_KEYS = ("gm_m3_s2", "reference_radius_m", "degree")
#: Highest degree read: de-normalised, the factors (n + m)! / (n - m)! overflow doubles near n + m = 170, and
#: this keeps far from that (the shipped file stops at 20).
MAX_DEGREE = 80


@dataclass(frozen=True)
class GravityField:
    """A spherical-harmonic field truncated at `degree`: GM (m^3/s^2), reference radius R (m), and the
    de-normalised coefficients C[n, m], S[n, m] (n, m <= degree; C[0, 0] = 1)."""

    gm: float
    radius: float
    degree: int
    C: np.ndarray
    S: np.ndarray
    name: str = ""
    K: np.ndarray = dc_field(init=False, repr=False)  # C - i S
    M: np.ndarray = dc_field(init=False, repr=False)  # eq. 3.33 as 3 rows against V + i W (below)

    def __post_init__(self):
        # Eq. 3.33 with Q = V + i W and K = C - i S, terms of degree n taken from row n + 1 of Q:
        #   a_x + i a_y = sum_n -C_n0 Q_{n+1,1} + 1/2 sum_{m>=1} [-K_nm Q_{n+1,m+1}
        #                 + (n-m+2)(n-m+1) conj(K_nm Q_{n+1,m-1})],
        #   a_z = -sum_{n,m} (n-m+1) Re(K_nm Q_{n+1,m})     (all times GM/R^2).
        # Row 0 of M gives the unconjugated sum, row 1 the one to conjugate, row 2 the one for a_z, each
        # as coefficients of Q[n+1, j] (j = 0..L+1), so one product M @ Q sums every term.
        L = self.degree
        K = self.C - 1j * self.S
        n = np.arange(L + 1)[:, None]
        m = np.arange(L + 1)[None, :]
        M = np.zeros((3, L + 1, L + 2), dtype=complex)
        M[0, :, 1] = -self.C[:, 0]
        M[0, :, 2:] -= 0.5 * K[:, 1:]
        M[1, :, :L] = ((n - m + 2) * (n - m + 1) * (m <= n))[:, 1:] * K[:, 1:]
        M[2, :, : L + 1] = (n - m + 1) * (m <= n) * K
        object.__setattr__(self, "K", K)
        object.__setattr__(self, "M", M.reshape(3, -1))

    def acceleration(self, r: np.ndarray) -> np.ndarray:
        """Gravitational acceleration (m/s^2) at body-fixed positions r (..., 3) in m."""
        return sh_acceleration(r, self)

    def potential(self, r: np.ndarray) -> np.ndarray:
        """Gravitational potential U (m^2/s^2, positive: a = grad U) at body-fixed positions r (..., 3)."""
        L = self.degree
        Q = _q(np.asarray(r, dtype=float).reshape(-1, 3), self.radius, L)[: L + 1, : L + 1]
        u = np.einsum("nm,nmk->k", self.K, Q).real  # eq. 3.30: sum C V + S W
        return (self.gm / self.radius * u).reshape(np.shape(r)[:-1])

    def truncated(self, degree: int) -> GravityField:
        """The same field to a lower degree and order."""
        if not 0 <= degree <= self.degree:
            raise ValueError(f"gravity degree {degree}: the field {self.name!r} has degrees 0..{self.degree}")
        d = degree + 1
        return GravityField(self.gm, self.radius, degree, self.C[:d, :d].copy(), self.S[:d, :d].copy(), self.name)

    def j2_only(self) -> GravityField:
        """The central term and C20 alone: the oblate Moon a J2 filter would model."""
        C = np.zeros((3, 3))
        C[0, 0], C[2, 0] = 1.0, self.C[2, 0] if self.degree >= 2 else 0.0
        return GravityField(self.gm, self.radius, 2, C, np.zeros((3, 3)), f"{self.name} J2")

    @property
    def j2(self) -> float:
        """J2 = -C20 (de-normalised): the oblateness term a filter may choose to model."""
        return float(-self.C[2, 0]) if self.degree >= 2 else 0.0


def normalization(n: int, m: int) -> float:
    """N_nm with C_nm = N_nm * Cbar_nm (M&G 2000 eq. 3.14): sqrt((2 - delta_0m)(2n + 1)(n - m)! / (n + m)!)."""
    log_ratio = math.lgamma(n - m + 1) - math.lgamma(n + m + 1)
    return math.sqrt((1.0 if m == 0 else 2.0) * (2 * n + 1) * math.exp(log_ratio))


def read_field(path: str | Path | None = None, degree: int | None = None) -> GravityField:
    """A field file: `# key: value` header lines (gm_m3_s2, reference_radius_m, degree; others are
    comments), then a CSV table n,m,C,S of fully normalised coefficients from n = 2 (C00 = 1 and degree 1 =
    0 are implied: the origin is the centre of mass). `degree` truncates it (None: all of it)."""
    path = Path(DEFAULT_FIELD if path is None else path)
    if not path.is_file():
        raise FileNotFoundError(f"gravity field file {path} does not exist (data.datasets.trajectory.gravity_file)")
    header: dict[str, str] = {}
    n_header = 0
    with path.open() as f:
        for line in f:
            if not line.startswith("#"):
                break
            n_header += 1
            key, sep, value = line[1:].partition(":")
            if sep:
                header[key.strip()] = value.strip()
    missing = [k for k in HEADER_KEYS if k not in header]
    if missing:
        raise ValueError(f"{path}: header lacks {missing} (expected '# key: value' lines for {list(HEADER_KEYS)})")
    try:
        gm, radius, file_degree = float(header["gm_m3_s2"]), float(header["reference_radius_m"]), int(header["degree"])
        table = pd.read_csv(path, comment="#")
    except ValueError as exc:
        raise ValueError(f"{path}: malformed gravity field file: {exc}") from exc
    if list(table.columns) != ["n", "m", "C", "S"]:
        raise ValueError(f"{path}: expected the columns n,m,C,S, found {list(table.columns)}")
    table = table.apply(pd.to_numeric, errors="coerce")
    if table.isna().any().any():
        row = int(table.isna().any(axis=1).to_numpy().argmax())
        line = n_header + 2 + row  # 1-based, after the header and the column names
        raise ValueError(f"{path}: line {line} (table row {row + 1}) has an empty or non-numeric field")
    want = degree if degree is not None else file_degree
    if not 0 <= want <= min(file_degree, MAX_DEGREE):
        raise ValueError(f"{path}: gravity degree {want} requested; the file holds degrees 0..{file_degree} "
                         f"(this recursion is valid to {MAX_DEGREE})")  # fmt: skip
    n_all, m_all = table["n"].to_numpy().astype(int), table["m"].to_numpy().astype(int)
    expected = {(n, m) for n in range(2, file_degree + 1) for m in range(n + 1)}
    got = set(zip(n_all.tolist(), m_all.tolist(), strict=True))
    if got != expected or len(table) != len(expected):
        missing, extra = sorted(expected - got)[:5], sorted(got - expected)[:5]
        raise ValueError(f"{path}: the table must hold each (n, m) with 2 <= n <= {file_degree}, 0 <= m <= n "
                         f"exactly once; missing {missing}, extra {extra}")  # fmt: skip
    C = np.zeros((want + 1, want + 1))
    S = np.zeros((want + 1, want + 1))
    C[0, 0] = 1.0
    for n, m, c, s in table[table["n"] <= want].itertuples(index=False):
        N = normalization(int(n), int(m))
        C[n, m], S[n, m] = N * c, N * s
    return GravityField(gm, radius, want, C, S, name=path.stem)


@lru_cache(maxsize=8)
def _recursion_factors(degree: int) -> tuple[np.ndarray, np.ndarray]:
    """(2n - 1)/(n - m) and (n + m - 1)/(n - m) of eq. 3.28 for n <= degree + 1, m < n (zero elsewhere)."""
    n = np.arange(degree + 2)[:, None].astype(float)
    m = np.arange(degree + 2)[None, :].astype(float)
    with np.errstate(divide="ignore", invalid="ignore"):
        a = np.where(m < n, (2 * n - 1) / (n - m), 0.0)
        b = np.where(m < n, (n + m - 1) / (n - m), 0.0)
    return a, b


def _q(r: np.ndarray, radius: float, degree: int) -> np.ndarray:
    """Cunningham's V_nm + i W_nm (M&G 2000 eqs. 3.27-3.29) for n, m <= degree + 1 at positions r (N, 3):
    complex (degree + 2, degree + 2, N), zero above the diagonal (points last: each step is contiguous). V and
    W obey the same real recursions, and the sectorial step is one complex product:
    V_mm + i W_mm = (2m - 1)(x + i y) R/r^2 (V + i W)_{m-1,m-1}."""
    L = degree + 1
    a, b = _recursion_factors(degree)
    x, y, z = r[:, 0], r[:, 1], r[:, 2]
    r2 = x * x + y * y + z * z
    rho = radius / r2  # R / r^2
    xy, zr, rr = (x + 1j * y) * rho, z * rho, radius * rho
    Q = np.zeros((L + 1, L + 1, len(r)), dtype=complex)
    Q[0, 0] = radius / np.sqrt(r2)
    for n in range(1, L + 1):
        Q[n, n] = (2 * n - 1) * xy * Q[n - 1, n - 1]  # eq. 3.29
        row = a[n, :n, None] * Q[n - 1, :n] * zr  # eq. 3.28 (row n - 2 is zero at m = n - 1)
        if n >= 2:
            row -= b[n, :n, None] * Q[n - 2, :n] * rr
        Q[n, :n] = row
    return Q


def sh_acceleration(r: np.ndarray, field: GravityField) -> np.ndarray:
    """The field's acceleration (m/s^2) at body-fixed positions r (..., 3), M&G 2000 eq. 3.33 (see
    `GravityField.__post_init__` for the complex form: one matrix product over all n, m)."""
    r = np.asarray(r, dtype=float)
    pts = r.reshape(-1, 3)
    L = field.degree
    Q = _q(pts, field.radius, L)[1:].reshape((L + 1) * (L + 2), len(pts))  # rows n + 1 for n = 0..L
    s = field.M @ Q  # (3, N)
    axy = s[0] + 0.5 * np.conj(s[1])
    a = field.gm / field.radius**2 * np.stack([axy.real, axy.imag, -s[2].real], axis=-1)
    return a.reshape(r.shape)


def truth_gravity(gravity_degree: int | None, gravity_file: str | Path | None = None) -> GravityField | None:
    """The truth's field from the trajectory config's two keys: None (point mass) for degree 0 or null."""
    if not gravity_degree:
        return None
    return _cached_field(str(DEFAULT_FIELD if gravity_file is None else gravity_file), int(gravity_degree))


@lru_cache(maxsize=8)
def _cached_field(path: str, degree: int) -> GravityField:  # the truth of every trial reads the same file
    return read_field(path, degree)


def truth_gravity_degree(trajectory_cfg) -> int:
    """`data.datasets.trajectory.gravity_degree` as the Monte Carlo reports it (0: point mass)."""
    return int(trajectory_cfg.get("gravity_degree", 0) or 0)


def unmodelled_acceleration(r: np.ndarray, field: GravityField, mu: float) -> np.ndarray:
    """What a point-mass filter (GM `mu`) leaves out of the field's gravity at body-fixed positions r (N, 3):
    a_field - a_point_mass (N, 3), m/s^2."""
    r = np.asarray(r, dtype=float)
    return field.acceleration(r) + mu * r / np.linalg.norm(r, axis=-1, keepdims=True) ** 3


def non_central(r: np.ndarray, field: GravityField) -> np.ndarray:
    """A field's gravity less its own central term at r (..., 3): what it adds to a point mass of its GM."""
    return unmodelled_acceleration(r, field, field.gm)


def unmodelled_summary(frames: pd.DataFrame, field: GravityField, mu: float) -> dict[str, float]:
    """|a_field - a_point_mass| along a truth trajectory (`truth_orbit`'s frames): mean, max, and the rms
    of its part that varies over the run (minus its mean vector), m/s^2."""
    d = unmodelled_acceleration(frames[["x", "y", "z"]].to_numpy(), field, mu)
    norm = np.linalg.norm(d, axis=1)
    varying = np.linalg.norm(d - d.mean(axis=0), axis=1)
    return {"degree": field.degree, "mean_mps2": float(norm.mean()), "max_mps2": float(norm.max()),
            "varying_rms_mps2": float(np.sqrt((varying**2).mean()))}  # fmt: skip


def left_out_along_local_axes(frames: pd.DataFrame, field: GravityField, mu: float,
                              own: GravityField | None = None) -> np.ndarray:  # fmt: skip
    """What a filter's gravity (the point mass `mu`, plus `own`'s non-central terms when given) leaves out of the
    field's along a trajectory, on the local axes -- up, along track (the horizontal velocity), cross track:
    (N, 3), m/s^2."""
    from trn.geo.frames import local_axes

    r, v = frames[["x", "y", "z"]].to_numpy(), frames[["vx", "vy", "vz"]].to_numpy()
    a = unmodelled_acceleration(r, field, mu)
    if own is not None:
        a = a - non_central(r, own)
    return np.einsum("nij,nj->ni", local_axes(v, r), a)


def local_components(frames: pd.DataFrame, field: GravityField, mu: float) -> dict[str, np.ndarray]:
    """The unmodelled acceleration along the truth's local axes -- up, along track (the horizontal velocity),
    cross track -- over a trajectory: per-axis mean and rms (3,), m/s^2. A near-constant pull along one axis
    (mean ~ rms) is a bias every trial near this trajectory shares."""
    comp = left_out_along_local_axes(frames, field, mu)
    return {"mean_mps2": comp.mean(axis=0), "rms_mps2": np.sqrt(np.mean(comp**2, axis=0))}


def gauss_markov_fit(series: list[np.ndarray], dt: float) -> dict[str, float]:
    """The first-order Gauss-Markov model of an unmodelled acceleration sampled every dt s along arcs
    (a list of (N, 3) arrays, m/s^2): sigma per axis, the rms of the components (mean included: the model
    has zero mean, and a filter state that starts at zero must reach the mean); the correlation time, where
    the pooled autocorrelation E[a(t) . a(t + lag)] / E[|a|^2] first falls below 1/e -- or, where it never
    does within the arcs (a near-constant vector, as on a 500 s arc at degree 20), the arcs' duration; and the
    rms of each component apart (`sigma_components_mps2`; for series along the local axes, `local_components`
    of each arc: up, along track, cross track)."""
    power = float(np.mean([np.mean(np.sum(d * d, axis=1)) for d in series]))
    longest = max(len(d) for d in series)
    ac = []
    for k in range(longest):
        parts = [np.sum(d[: len(d) - k] * d[k:], axis=1) for d in series if len(d) > k]
        ac.append(np.mean(np.concatenate(parts)) / power)
    below = np.flatnonzero(np.asarray(ac) < np.exp(-1.0))
    tau = float(below[0] * dt) if len(below) else float((longest - 1) * dt)
    components = np.sqrt(np.mean(np.concatenate(series) ** 2, axis=0))
    return {"sigma_per_axis_mps2": float(np.sqrt(power / 3.0)), "tau_s": tau,
            "sigma_components_mps2": [float(c) for c in components]}  # fmt: skip


def global_gauss_markov_fit(field: GravityField, mu: float, altitude_km: float = 100.0, n_arcs: int = 24,
                            arc_s: float = 1000.0, dt: float = 5.0, seed: int = 0) -> dict[str, float]:  # fmt: skip
    """`gauss_markov_fit` over `n_arcs` circular orbits at `altitude_km` with random planes and phases (the
    filter's Q for any mission at that altitude, not one trajectory)."""
    from trn.nav.dynamics import truth_orbit

    rng = np.random.default_rng(seed)
    series = []
    for _ in range(n_arcs):
        frames = truth_orbit(int(arc_s / dt) + 1, dt, altitude_km, float(np.degrees(np.arccos(rng.uniform(-1, 1)))),
                             float(rng.uniform(0, 360)), float(rng.uniform(0, 360)), mu=mu)  # fmt: skip
        series.append(unmodelled_acceleration(frames[["x", "y", "z"]].to_numpy(), field, mu))
    return {**gauss_markov_fit(series, dt), "altitude_km": altitude_km, "arcs": n_arcs}


def main(argv: list[str] | None = None) -> None:
    """`python -m trn.nav.gravity [hydra overrides]`: the unmodelled acceleration along the configured truth
    trajectory (`data.datasets.trajectory`) for degrees 2, 8 and the configured one, and the white
    acceleration density a point-mass filter would need to cover it over a memory of T seconds."""
    import sys

    from hydra import compose, initialize_config_dir
    from hydra.utils import instantiate

    from trn.config import register_resolvers
    from trn.geo.constants import GM_MOON

    register_resolvers()
    with initialize_config_dir(config_dir=str(REPO_ROOT / "conf"), version_base="1.3"):
        cfg = compose("run", overrides=list(sys.argv[1:] if argv is None else argv))
    traj = cfg.data.datasets.trajectory
    frames = instantiate(traj)
    degree = truth_gravity_degree(traj)
    print(f"truth trajectory: {len(frames)} frames, gravity_degree {degree}; filter: point mass GM {GM_MOON:.9e}")
    for L in sorted({2, 8, degree} - {0}):
        s = unmodelled_summary(frames, truth_gravity(L, traj.get("gravity_file")), GM_MOON)
        print(f"  degree {L:3d}: |a - a_pm| mean {s['mean_mps2']:.3e}  max {s['max_mps2']:.3e}  "
              f"varying part rms {s['varying_rms_mps2']:.3e} m/s^2")  # fmt: skip
        # A constant acceleration a over T s moves the state as white noise of density q = a^2 T (velocity)
        # or 3 a^2 T / 4 (position) does: sigma_acc ~ a sqrt(T).
        print("     sigma_acc ~ mean * sqrt(T): " + ", ".join(
            f"T={T:g} s: {s['mean_mps2'] * np.sqrt(T):.1e}" for T in (10.0, 100.0)))  # fmt: skip
    if degree >= 2:  # the Gauss-Markov acceleration states' sigma and tau (filter.acceleration_*)
        field = truth_gravity(degree, traj.get("gravity_file"))
        dt = float(np.median(np.diff(frames["t"]))) if len(frames) > 1 else 1.0
        here = gauss_markov_fit([unmodelled_acceleration(frames[["x", "y", "z"]].to_numpy(), field, GM_MOON)], dt)
        alt = float(np.median(frames["alt_km"]))
        world = global_gauss_markov_fit(field, GM_MOON, altitude_km=round(alt))
        print(f"  Gauss-Markov fit, degree {degree}: along this trajectory sigma {here['sigma_per_axis_mps2']:.2e} "
              f"m/s^2 per axis, tau {here['tau_s']:.0f} s; over {world['arcs']} random {world['altitude_km']:g} km "
              f"orbits sigma {world['sigma_per_axis_mps2']:.2e}, tau {world['tau_s']:.0f} s")  # fmt: skip
        local = local_components(frames, field, GM_MOON)
        print(
            "  along the local axes (up, along track, cross track): mean "
            + ", ".join(f"{v:+.2e}" for v in local["mean_mps2"])
            + "; rms "
            + ", ".join(f"{v:.2e}" for v in local["rms_mps2"])
            + " m/s^2 (the fit's one sigma is their rms)"
        )
    if degree >= 2:  # what a filter modelling J2 (the field's own C20) would still leave out
        field = truth_gravity(degree, traj.get("gravity_file"))
        r = frames[["x", "y", "z"]].to_numpy()
        d = np.linalg.norm(field.acceleration(r) - field.j2_only().acceleration(r), axis=1)
        print(f"  degree {degree:3d} minus (point mass + J2): mean {d.mean():.3e}  max {d.max():.3e} m/s^2")
        point = instantiate(traj, gravity_degree=0)  # the same start in the filter's own dynamics
        cols = (["x", "y", "z"], ["vx", "vy", "vz"])
        dr, dv = (np.linalg.norm(frames[c].to_numpy()[-1] - point[c].to_numpy()[-1]) for c in cols)
        print(f"  the truth minus a point-mass truth from the same start, at t = {frames['t'].iloc[-1]:.0f} s: "
              f"{dr:.2f} m, {dv:.4f} m/s")  # fmt: skip


if __name__ == "__main__":
    main()
