"""Local lunar scenes for detector training: a height field in pixel units, built crater by crater from the
oldest to the youngest, with the degradation continuum the real surface shows.

Models and their sources:
- Crater population: cumulative size-frequency N(>D) = K D^-2 per unit area, the empirical equilibrium
  (saturation) density of small lunar craters, K = 10^-1.1 km^-2 for D in km (Trask 1966, "Size and spatial
  distribution of craters estimated from the Ranger photographs"; about 5 % of the geometric saturation
  1.54 D^-2 of Gault 1970). The -2 slope makes the density scale-free: per pixel^2 it is K D_px^-2 whatever
  the pixel scale. The production population is drawn at 1.5-6 x that density on highland scenes and
  0.2-1.5 x on mare scenes
  (younger surfaces): degradation then removes most small craters, leaving a visible population near equilibrium;
  clusters of secondaries (Shoemaker 1965) are added around random points.
- Shapes: `trn.world.morphology.profile` (Pike 1977 depth/diameter and rim heights; complex craters with flat
  floors and central peaks above the simple-complex transition) at a pixel scale drawn per scene, with
  irregular, partly breached rims (low-order radial harmonics).
- Degradation: topographic diffusion dh/dt = kappa laplacian(h) (Soderblom 1970; Fassett & Thomson 2014,
  "Crater degradation on the lunar maria: topographic diffusion and the rate of erosion on the Moon"). The
  scene is built in epochs; after each epoch the whole height field diffuses, which is a Gaussian blur of
  sigma^2 = 2 kappa dt. Old craters thus pass through more blur than young ones, and small ones lose their
  relief faster than large ones (a kappa t ~ D^2 law, as Fassett & Thomson measure). Younger craters erase
  most of the relief they land on (inheritance 15 %); some scenes are partly flooded (mare infill).
- Background: a self-affine random surface with power spectrum ~ f^-(2H+2), Hurst exponent H = 0.75-0.95 as
  measured from LOLA profiles (Rosenburg et al. 2011, "Global surface slopes and roughness of the Moon").
- Albedo: low-frequency variation, with bright immature ejecta and rays on the youngest craters
  (Hawke et al. 2004, "The origin of lunar crater rays"), fading with age.

Every crater keeps a `relief`: the rim-to-floor height it has at the end, measured on the final height
field, as a fraction of its fresh relief; labels are drawn from it (`trn.detect.scenes`).
"""

from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np
import pandas as pd
from scipy.ndimage import map_coordinates

from trn.world.morphology import EJECTA_EXTENT, erase_weight, profile

EQUILIBRIUM_K = 10.0**-1.1  # Trask (1966): N(>D) = 10^-1.1 D^-2 per km^2, D in km
GEOMETRIC_SATURATION_K = 1.54  # Gault (1970)
MIN_RECORDED_PX = 4.0  # craters smaller than this (diameter, px) are texture and are not listed
SMALL_CRATER_PX = 8.0  # diameters below this are stamped by convolution (texture), not one by one


def equilibrium_cumulative(d_px: np.ndarray, k: float = EQUILIBRIUM_K) -> np.ndarray:
    """Craters per pixel^2 larger than d_px at the equilibrium density (scale-free for a -2 slope)."""
    return k * np.asarray(d_px, float) ** -2.0


def sample_diameters(rng: np.random.Generator, area_px: float, d_min: float, d_max: float, density: float,
                     ) -> np.ndarray:  # fmt: skip
    """Diameters (px) of a truncated N(>D) = density x K x D^-2 population over area_px."""
    a, b = d_min**-2.0, d_max**-2.0
    n = rng.poisson(density * EQUILIBRIUM_K * area_px * (a - b))
    return (a - rng.uniform(size=n) * (a - b)) ** -0.5


def self_affine_surface(rng: np.random.Generator, size: int, hurst: float, slope_rms: float) -> np.ndarray:
    """A random surface with power spectrum ~ f^-(2H+2), scaled to the given RMS slope (px/px)."""
    fy = np.fft.fftfreq(size)[:, None]
    fx = np.fft.rfftfreq(size)[None, :]
    f = np.sqrt(fx**2 + fy**2)
    f[0, 0] = 1.0
    amp = f ** (-(2.0 * hurst + 2.0) / 2.0)
    amp[0, 0] = 0.0
    spec = amp * (rng.normal(size=amp.shape) + 1j * rng.normal(size=amp.shape))
    h = np.fft.irfft2(spec, s=(size, size))
    gy, gx = np.gradient(h)
    rms = float(np.sqrt(np.mean(gx**2 + gy**2)))
    return h * (slope_rms / rms if rms > 0 else 0.0)


@dataclass
class Scene:
    height: np.ndarray  # (H, W) float32, in pixels (1 = one pixel of height)
    albedo: np.ndarray  # (H, W) float32, around 1
    craters: pd.DataFrame  # x, y (px, pixel centres at integers), r (rim radius, px), epoch, relief, ...
    scale_m: float  # metres per pixel the shapes were drawn at


_X_LUT = np.linspace(0.0, EJECTA_EXTENT + 0.5, 2048)
_SIMPLE_LUT = profile(_X_LUT, 1.0) / 1000.0  # a 1 km simple crater's profile, per metre of diameter


def _crater_shape(rng, r: float, scale_m: float, dx: np.ndarray, dy: np.ndarray):
    """Height (px) of one crater over a window of offsets dx, dy (px) from its centre, and the
    normalised radius x there. Simple craters are self-similar (Pike's exponents are ~1), so their
    profile is read from one table; complex ones are computed."""
    rho = np.sqrt(dx * dx + dy * dy) + 1e-9
    z = (dx + 1j * dy) / rho  # e^{i theta}; rim harmonics as powers of it (cheaper than cos(k theta))
    amp = rng.normal(0, 0.035 / np.sqrt([2.0, 3.0, 4.0, 5.0])) * np.exp(-1j * rng.uniform(0, 2 * np.pi, 4))
    z2 = z * z
    wobble = 1.0 + (amp[0] * z2 + amp[1] * z2 * z + amp[2] * z2 * z2 + amp[3] * z2 * z2 * z).real
    ell, phi = 1.0 + rng.uniform(0.0, 0.08), rng.uniform(0, np.pi)
    c, s = np.cos(phi), np.sin(phi)
    u, v = (dx * c + dy * s) / ell, (-dx * s + dy * c)
    x = np.sqrt(u * u + v * v) / (r * wobble)
    d_km = 2.0 * r * scale_m / 1000.0
    depth_scale = rng.uniform(0.6, 1.1)  # fresh depth/D scatter about Pike's mean
    if d_km < 15.0:
        return depth_scale * 2.0 * r * np.interp(x, _X_LUT, _SIMPLE_LUT, right=0.0), x
    return depth_scale * profile(x.ravel(), d_km).reshape(x.shape) / scale_m, x


def make_scene(rng: np.random.Generator, size: int = 256, margin: int = 64, scale_m: float | None = None,
               density: float | None = None, d_min: float = 1.0, d_max: float = 180.0, epochs: int = 8,
               diffusion_px: float | None = None, mare: bool | None = None,
               clusters: float = 1.5) -> Scene:  # fmt: skip
    """One scene of size x size px (built on a canvas `margin` px larger on each side, so craters cut by the
    edge are whole). Unset parameters are drawn at random (the domain randomisation): scale_m (m/px), density
    (x equilibrium), diffusion_px (total Gaussian sigma of the degradation), mare; clusters is the mean number of
    secondary clusters."""
    n = size + 2 * margin
    mare = bool(rng.uniform() < 0.3) if mare is None else mare
    if density is None:
        density = rng.uniform(0.2, 1.5) if mare else rng.uniform(1.5, 6.0)
    scale_m = float(np.exp(rng.uniform(np.log(1.0), np.log(400.0)))) if scale_m is None else scale_m
    if diffusion_px is None:  # the total sigma over all epochs
        diffusion_px = float(np.exp(rng.uniform(0.0, np.log(14.0))))
    h = self_affine_surface(rng, n, rng.uniform(0.75, 0.95), rng.uniform(0.03, 0.15)).astype(np.float32)

    d = sample_diameters(rng, float(n * n), d_min, d_max, density)
    # secondary clusters: a few tight groups of similar small craters
    extra = []
    for _ in range(rng.poisson(clusters)):
        cx, cy, m = rng.uniform(0, n), rng.uniform(0, n), rng.integers(4, 15)
        dd = rng.uniform(3, 12) * np.exp(rng.normal(0, 0.25, m))
        extra.append(np.c_[cx + rng.normal(0, 3 * dd.mean(), m), cy + rng.normal(0, 3 * dd.mean(), m), dd])
    xy = rng.uniform(0, n, (len(d), 2))
    pop = np.r_[np.c_[xy, d], *extra] if extra else np.c_[xy, d]
    epoch = rng.integers(0, epochs, len(pop))
    if extra:  # clusters are one event each
        k = len(d)
        for e in extra:
            epoch[k : k + len(e)] = rng.integers(0, epochs)
            k += len(e)
    # diffusion after each epoch: sigma_e^2 shares of the total (the surface keeps degrading through time)
    share = rng.dirichlet(np.linspace(2.0, 0.5, epochs))  # the youngest epochs see least
    sigma_e = diffusion_px * np.sqrt(share)
    flood_epoch = int(rng.integers(1, epochs)) if mare else -1
    albedo_fresh = np.zeros((n, n), np.float32)

    records = []
    yy, xx = np.mgrid[0:n, 0:n]
    for e in range(epochs):
        if e == flood_epoch:  # mare infill: lava fills the lows to a level, older craters partly buried
            level = np.quantile(h, rng.uniform(0.4, 0.8))
            h = np.where(h < level, level + 0.15 * (h - level), h).astype(np.float32)
        sel = np.flatnonzero(epoch == e)
        small = sel[pop[sel, 2] < SMALL_CRATER_PX]
        big = sel[pop[sel, 2] >= SMALL_CRATER_PX]
        for x0, y0, dd, fresh in _stamp_small(h, pop[small], scale_m):
            records.append((x0, y0, dd / 2.0, e, fresh))
        for i in rng.permutation(big):
            x0, y0, dd = pop[i]
            r = dd / 2.0
            ext = int(np.ceil(r * 2.2)) + 2  # ejecta beyond 2.2 R is < 10 % of the rim height
            c0, c1 = max(0, int(x0) - ext), min(n, int(x0) + ext + 1)
            r0, r1 = max(0, int(y0) - ext), min(n, int(y0) + ext + 1)
            if c0 >= c1 or r0 >= r1:
                continue
            dx, dy = xx[r0:r1, c0:c1] - x0, yy[r0:r1, c0:c1] - y0
            shape, x = _crater_shape(rng, r, scale_m, dx, dy)
            w = 0.85 * erase_weight(x)
            win = h[r0:r1, c0:c1]
            base = float(win[np.clip(int(y0) - r0, 0, r1 - r0 - 1), np.clip(int(x0) - c0, 0, c1 - c0 - 1)])
            h[r0:r1, c0:c1] = win * (1 - w) + base * w + shape
            fresh = float(shape.max() - shape.min())
            records.append((x0, y0, r, e, fresh))
            if e == epochs - 1 and rng.uniform() < 0.5:  # immature bright ejecta (and rays) on young craters
                albedo_fresh[r0:r1, c0:c1] += _bright_ejecta(rng, x, dx, dy)
        if sigma_e[e] > 0.05:
            h = cv2.GaussianBlur(h, (0, 0), float(sigma_e[e]), borderType=cv2.BORDER_REFLECT)
            albedo_fresh = cv2.GaussianBlur(albedo_fresh, (0, 0), 2.0 * float(sigma_e[e]))  # space weathering
    h += self_affine_surface(rng, n, 0.9, rng.uniform(0.01, 0.06)).astype(np.float32)  # fresh regolith texture

    craters = pd.DataFrame(records, columns=["x", "y", "r", "epoch", "fresh_relief"])
    craters["relief"] = surviving_relief(h, craters)
    craters["x"] -= margin
    craters["y"] -= margin
    keep = (craters.x + craters.r > -2) & (craters.x - craters.r < size + 1)
    keep &= (craters.y + craters.r > -2) & (craters.y - craters.r < size + 1)
    mottle = cv2.GaussianBlur(self_affine_surface(rng, n, 0.8, 1.0), (0, 0), 6.0)
    albedo = 1.0 + rng.uniform(0.01, 0.06) * (mottle - mottle.mean()) / max(float(mottle.std()), 1e-9)
    albedo = np.clip(albedo * (0.8 if mare else 1.0) + albedo_fresh, 0.2, 3.0).astype(np.float32)
    crop = (slice(margin, margin + size), slice(margin, margin + size))
    return Scene(h[crop].copy(), albedo[crop].copy(), craters[keep].reset_index(drop=True), scale_m)


def _bright_ejecta(rng, x: np.ndarray, dx: np.ndarray, dy: np.ndarray) -> np.ndarray:
    boost = rng.uniform(0.1, 0.6)
    halo = np.where(x > 0.9, np.clip(x, 1.0, None) ** -2.5, 0.6)
    if rng.uniform() < 0.4:  # rays: narrow radial streaks reaching several radii
        theta = np.arctan2(dy, dx)
        rays = np.clip(np.cos(theta * rng.integers(5, 12) + rng.uniform(0, 6.3)), 0, 1) ** 8
        halo = halo + 0.5 * rays * np.clip(x, 1, None) ** -1.0 * (x > 1)
    return (boost * halo).astype(np.float32)


def _stamp_small(h: np.ndarray, pop: np.ndarray, scale_m: float, max_px: float = SMALL_CRATER_PX) -> list[tuple]:
    """Add the small craters of an epoch (rows x, y, D) as one kernel per size class placed by convolution
    at whole pixels; returns their (x, y, D, fresh relief) as placed."""
    if not len(pop):
        return []
    edges = np.geomspace(pop[:, 2].min(), max(max_px, pop[:, 2].max() * 1.0001), 7)
    cls = np.clip(np.digitize(pop[:, 2], edges) - 1, 0, len(edges) - 2)
    n = h.shape[0]
    placed = []
    for c in np.unique(cls):
        sel = pop[cls == c]
        d = float(np.sqrt(edges[c] * edges[c + 1]))
        ext = int(np.ceil(d * 1.1)) + 1
        dy, dx = np.mgrid[-ext : ext + 1, -ext : ext + 1].astype(float)
        x = np.sqrt(dx * dx + dy * dy) / (d / 2.0)
        kernel = (d * np.interp(x, _X_LUT, _SIMPLE_LUT, right=0.0)).astype(np.float32)
        impulses = np.zeros_like(h)
        ix = np.clip(np.rint(sel[:, 0]).astype(int), 0, n - 1)
        iy = np.clip(np.rint(sel[:, 1]).astype(int), 0, n - 1)
        np.add.at(impulses, (iy, ix), 1.0)
        h += cv2.filter2D(impulses, -1, kernel, borderType=cv2.BORDER_CONSTANT)
        fresh = float(kernel.max() - kernel.min())
        if d >= MIN_RECORDED_PX:  # smaller ones are texture only
            placed += [(float(a), float(b), d, fresh) for a, b in zip(ix, iy, strict=True)]
    return placed


def surviving_relief(h: np.ndarray, craters: pd.DataFrame) -> np.ndarray:
    """Each crater's rim-minus-floor height on the final surface, as a fraction of its fresh relief
    (rim: mean over a ring at r; floor: mean over a disk of r/3)."""
    if not len(craters):
        return np.zeros(0)
    ang = np.linspace(0, 2 * np.pi, 24, endpoint=False)
    x0, y0, r = (craters[c].to_numpy()[:, None] for c in ("x", "y", "r"))
    rim_pts = (x0 + r * np.cos(ang), y0 + r * np.sin(ang))
    fl = np.array([0.0, 0.33, -0.33])
    fx, fy = np.meshgrid(fl, fl)
    floor_pts = (x0 + r * fx.ravel(), y0 + r * fy.ravel())

    def sample(px, py):
        return map_coordinates(h, [py.ravel(), px.ravel()], order=1, mode="nearest").reshape(px.shape)

    rim = sample(*rim_pts).mean(axis=1)
    floor = sample(*floor_pts).mean(axis=1)
    return np.clip((rim - floor) / np.maximum(craters["fresh_relief"].to_numpy(), 1e-6), 0.0, 1.5)


def shade_scene(scene: Scene, sun_azimuth_deg: float, sun_elevation_deg: float, fill: float = 0.05,
                penumbra_px: float = 0.6, return_shadow: bool = False):  # fmt: skip
    """Radiance of the scene seen from straight above: lunar-Lambert photometry and cast shadows
    (`trn.world.shading`), columns east and rows south. Shadows are lit by `fill` x the mean radiance
    (light scattered from the sunlit terrain around them) and have soft edges (`penumbra_px`)."""
    from trn.world.shading import cast_shadows, lunar_lambert, sun_vector

    h = scene.height.astype(np.float64)
    gy, gx = np.gradient(h)
    sun = sun_vector(sun_azimuth_deg, sun_elevation_deg)
    lit = lunar_lambert(gx, -gy, sun, scene.albedo)
    az = np.radians(sun_azimuth_deg)
    relief = float(h.max() - h.min())
    steps = int(min(h.shape[0], np.ceil(relief / max(np.tan(np.radians(sun_elevation_deg)), 1e-3)) + 1))
    shadow = cast_shadows(h, (np.sin(az), -np.cos(az)), 1.0, sun_elevation_deg, steps, radius=1e12)
    soft = shadow.astype(np.float32)
    if penumbra_px > 0:
        soft = cv2.GaussianBlur(soft, (0, 0), penumbra_px)
    ambient = fill * float(lit.mean())
    radiance = (lit * (1.0 - soft) + ambient * soft).astype(np.float32)
    return (radiance, shadow) if return_shadow else radiance


def add_fresh_small_craters(scene: Scene, rng: np.random.Generator, density: float, d_min: float = 2.0,
                            d_max: float = 14.0) -> Scene:  # fmt: skip
    """The scene with a young population of small, crisp craters on top (density x equilibrium, diameters
    d_min-d_max px): the fresh pits that dominate real images at every scale, since small craters form far more
    often than large ones and the youngest have not yet degraded. Cheap (convolution), so it is drawn anew at
    each rendering."""
    n = scene.height.shape[0]
    d = sample_diameters(rng, float(n * n), d_min, d_max, density)
    pop = np.c_[rng.uniform(0, n, (len(d), 2)), d]
    h = scene.height.copy()
    placed = []
    for lo, hi in ((d_min, SMALL_CRATER_PX), (SMALL_CRATER_PX, d_max)):
        sel = pop[(pop[:, 2] >= lo) & (pop[:, 2] < hi)]
        if len(sel):
            placed += _stamp_small(h, sel, scene.scale_m, max_px=hi)
    new = pd.DataFrame(placed, columns=["x", "y", "d", "fresh_relief"])
    new = new.assign(r=new.pop("d") / 2.0, epoch=-1)
    new["relief"] = surviving_relief(h, new) if len(new) else []
    # an older crater under a fresh one keeps its record; its relief is re-measured on the new surface
    old = scene.craters.copy()
    if len(old):
        old["relief"] = np.minimum(old["relief"], surviving_relief(h, old))
    craters = pd.concat([old, new[old.columns.intersection(new.columns)]], ignore_index=True)
    return Scene(h, scene.albedo, craters, scene.scale_m)
