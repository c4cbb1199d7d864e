"""Exact solutions used as references: Lamb's problem for a line load on a half-space, and the
unbounded solid's response to a buried line force (`line_force_full_space`).

`lamb_line_load` computes the plane-strain displacement at points of an elastic half-space due to
a line force F(t) (per unit length, normal to the surface, pointing into the body) by the
discrete-wavenumber method (Bouchon & Aki 1977; Bouchon 2003): the surface is periodised with
period L in x and time with the damped-frequency trick (omega -> omega + i eps, the result times
exp(eps t)), and in each (k, omega) the half-space response is solved exactly:

    u = A (i k, -nu_p) exp(i k x - nu_p d) + B (nu_s, i k) exp(i k x - nu_s d),
    nu_c = sqrt(k^2 - omega^2 / c^2), Re nu_c > 0,     (components: along x, into the body; d depth)

    sigma_dd = (2 mu k^2 - rho omega^2) A - 2 i mu k nu_s B = -F(omega)
    sigma_xd = -2 i mu k nu_p A - mu (2 k^2 - rho omega^2 / mu) B = 0

(the surface tractions of the P and S parts derived from Hooke's law; the traction on the
surface, outward normal -d, equals the applied load). Nothing here is shared with the solvers.
The result is exact up to three controlled errors: the wavenumber cut-off (a cosine taper to
k_max, by default four times the largest wavenumber omega / cs the source excites: a spatial
smoothing over less than a shear wavelength / 4; twice that changes a 2 Hz Ricker's traces 0.2 m
from the source by < 1e-4, twice less by up to 2.4e-3), the periodic images (absent while
t < (L - |x|) / cp) and the time wrap-around (damped by exp(-eps T)).
"""
from __future__ import annotations

import numpy as np
import xarray as xr
from numpy.typing import ArrayLike
from scipy import special

from scene import Scene
from scene.presets import lamb_block_reflection_margin

from ._runs import run_scene


def lamb_line_load(rho: float, lam: float, mu: float, force: ArrayLike, x: ArrayLike, depth: float, times: ArrayLike,
                   k_max: float | None = None, period_x: float | None = None,
                   force_x: ArrayLike | None = None) -> tuple[np.ndarray, np.ndarray]:
    """Displacements (u_x, u_d) [m] at offsets `x` [m] and depths `depth` [m] (arrays of one shape)
    at `times` [s], due to the line force `force(t)` [N/m] at x = 0 on the surface, along +d (into
    the body), and `force_x(t)` along +x (a tangential load: the shear traction condition's right
    side, sigma_xd = -F_x). Returns two arrays of shape (len(x), len(times))."""
    x = np.atleast_1d(np.asarray(x, float))
    depth = np.broadcast_to(np.asarray(depth, float), x.shape)
    times = np.asarray(times, float)
    cp, cs = np.sqrt((lam + 2 * mu) / rho), np.sqrt(mu / rho)
    t_end = times.max()
    T = 4.0 * t_end
    dt = min(np.min(np.diff(times)) if times.size > 1 else t_end / 200, t_end / 200)
    nt = int(2 ** np.ceil(np.log2(T / dt)))
    dt = T / nt
    t = np.arange(nt) * dt
    eps = np.log(1e4) / T
    f_hat = np.fft.ifft(force(t) * np.exp(-eps * t)) * nt * dt    # int F e^{i (w + i eps) t} dt
    fx_hat = np.fft.ifft(force_x(t) * np.exp(-eps * t)) * nt * dt if force_x is not None else np.zeros_like(f_hat)
    omega = 2 * np.pi * np.fft.fftfreq(nt, dt) + 1j * eps
    # frequencies where the source has no energy (|F| < 1e-9 of its peak) contribute nothing
    spectrum = np.abs(f_hat) + np.abs(fx_hat)
    active = np.nonzero(spectrum > 1e-9 * spectrum.max())[0]
    L = period_x or 2.0 * (cp * t_end + np.max(np.abs(x))) + 4 * cp * dt
    if k_max is None:
        k_max = 4.0 * np.max(np.abs(omega.real[active])) / cs
    nk = int(np.ceil(k_max * L / (2 * np.pi)))
    k = 2 * np.pi / L * np.arange(-nk, nk + 1)
    taper = np.where(np.abs(k) < 0.75 * k_max, 1.0, 0.5 * (1 + np.cos(np.pi * (np.abs(k) / k_max - 0.75) / 0.25)))
    ux = np.zeros((x.size, nt), complex)
    ud = np.zeros((x.size, nt), complex)
    for m in active:  # one frequency at a time keeps memory at O(nk)
        w = omega[m]
        nu_p = np.sqrt(k ** 2 - w ** 2 / cp ** 2 + 0j)
        nu_s = np.sqrt(k ** 2 - w ** 2 / cs ** 2 + 0j)
        a11 = 2 * mu * k ** 2 - rho * w ** 2
        a12 = -2j * mu * k * nu_s
        a21 = -2j * mu * k * nu_p
        a22 = -mu * (2 * k ** 2 - rho * w ** 2 / mu)
        det = a11 * a22 - a12 * a21
        r1, r2 = -f_hat[m], -fx_hat[m]      # sigma_dd = -F_d, sigma_xd = -F_x (Cramer's rule)
        A = (r1 * a22 - a12 * r2) / det
        B = (a11 * r2 - a21 * r1) / det
        phase = np.exp(1j * np.outer(x, k)) * taper / L
        ep = np.exp(-np.outer(depth, nu_p))
        es = np.exp(-np.outer(depth, nu_s))
        ux[:, m] = np.sum(phase * (1j * k * A * ep + nu_s * B * es), axis=1)
        ud[:, m] = np.sum(phase * (-nu_p * A * ep + 1j * k * B * es), axis=1)
    damp = np.exp(eps * t)
    ux_t = (np.fft.fft(ux, axis=1) / (nt * dt)).real * damp
    ud_t = (np.fft.fft(ud, axis=1) / (nt * dt)).real * damp
    return (np.array([np.interp(times, t, u) for u in ux_t]),
            np.array([np.interp(times, t, u) for u in ud_t]))


def lamb_reference(ds: xr.Dataset) -> tuple[np.ndarray, np.ndarray]:
    """The exact (ux, uz) traces [receiver, trace_time] of a run of a line-load scene (its first
    force, on the top face z = Lz, its direction normalised as the solvers do), from
    `lamb_line_load`, in the scene's axes (z points out of the half-space, so u_z = -u_depth)."""
    sc = run_scene(ds)
    m, f = sc.material, sc.forces[0]
    size = float(np.hypot(f.fx, f.fz))  # the direction's length, as the solvers normalise it
    history = lambda tt: f.wavelet.evaluate(tt, m.cp(2))[0] / size
    ux, ud = lamb_line_load(m.rho, m.lam(2), m.mu, lambda tt: -f.fz * history(tt),
                            ds.receiver_x.values - f.x, sc.geometry.Lz - ds.receiver_z.values, ds.trace_time.values,
                            force_x=(lambda tt: f.fx * history(tt)) if f.fx else None)
    return ux, -ud


def lamb_misfits(ds: xr.Dataset, norm: str = "l2") -> np.ndarray:
    """Misfit of every receiver trace of a run of a line-load scene against `lamb_reference`: the
    ux misfits of all receivers, then the uz ones (`trace_misfits`)."""
    return trace_misfits(ds, lamb_reference(ds), norm)


def trace_misfits(ds: xr.Dataset, exact: tuple[np.ndarray, np.ndarray], norm: str = "l2") -> np.ndarray:
    """Misfit of a run's ux and uz receiver traces against exact ones (receivers, times) on its
    trace times: the ux misfits of all receivers, then the uz ones. norm "l2": ||d - d_exact|| /
    ||d_exact||; "peak": max |d - d_exact| / max |d_exact| (the peak-normalised misfit)."""
    ux, uz = exact
    if norm == "l2":
        size = lambda a: np.linalg.norm(a, axis=1)
    elif norm == "peak":
        size = lambda a: np.abs(a).max(axis=1)
    else:
        raise ValueError(f"norm must be 'l2' or 'peak', not {norm!r}")
    rel = lambda a, b: size(a - b) / size(b)
    return np.concatenate([rel(ds.trace_ux.values, ux), rel(ds.trace_uz.values, uz)])


def is_line_load_half_space(sc: Scene) -> bool:
    """Whether Lamb's solution is the scene's exact solution: a 2D homogeneous, uncracked body with
    a free top face carrying one force (normal or tangential), no other source, and every other edge either
    absorbing, a symmetry plane through the load, or too far for its reflection to reach a
    receiver within the run (scene.presets.lamb_block_reflection_margin)."""
    if sc.dim != 2 or sc.layers or sc.cracks or sc.plane_waves or len(sc.forces) != 1:
        return False
    f, b = sc.forces[0], sc.boundaries
    if f.fy != 0 or abs(f.z - sc.geometry.Lz) > 1e-12 or b.top.kind != "free" or not sc.receivers.coordinates():
        return False
    if any(e.kind == "driven" or e.kind == "fixed" for _, e in sc.edges()):
        return False
    if b.left.kind == "symmetry" and f.x != 0:
        return False
    closed = [e for e in (b.left, b.right, b.bottom) if e.kind == "free"]
    return not closed or lamb_block_reflection_margin(sc) > 0


def is_buried_force_full_space(sc: Scene) -> bool:
    """Whether the unbounded solid's Green's function is the scene's exact solution: a 2D
    homogeneous, uncracked body with one force inside it (on no edge), no other source, and no
    edge reflection reaching a receiver within the run (scene.presets.lamb_block_reflection_margin)."""
    if sc.dim != 2 or sc.layers or sc.cracks or sc.plane_waves or len(sc.forces) != 1 or not sc.receivers.coordinates():
        return False
    f, g = sc.forces[0], sc.geometry
    inside = 0 < f.x < g.Lx and 0 < f.z < g.Lz
    return inside and all(e.kind != "driven" for _, e in sc.edges()) and lamb_block_reflection_margin(sc) > 0


def full_space_reference(ds: xr.Dataset) -> tuple[np.ndarray, np.ndarray]:
    """The exact (ux, uz) traces [receiver, trace_time] of a run of a buried-force scene, from
    `line_force_full_space`."""
    sc = run_scene(ds)
    m, f = sc.material, sc.forces[0]
    unit = f.components()
    return line_force_full_space(m.rho, m.lam(2), m.mu, lambda tt: f.wavelet.evaluate(tt, m.cp(2))[0],
                                 (unit["x"], unit["z"]), ds.receiver_x.values - f.x, ds.receiver_z.values - f.z,
                                 ds.trace_time.values)


def exact_traces(ds: xr.Dataset) -> np.ndarray | None:
    """The exact receiver traces of a run, stacked as [trace_ux rows, trace_uz rows] on its
    trace_time, where the scene has an exact solution: Lamb's (`is_line_load_half_space`), the
    unbounded solid's for a buried force (`is_buried_force_full_space`), or a plane pulse
    (`PlaneWave.profile`, until it meets an edge); None otherwise."""
    sc = run_scene(ds)
    if "trace_ux" not in ds:
        return None
    if is_line_load_half_space(sc):
        return np.concatenate(lamb_reference(ds))
    if is_buried_force_full_space(sc):
        return np.concatenate(full_space_reference(ds))
    if len(sc.plane_waves) == 1 and sc.dim == 2 and not (sc.forces or sc.cracks or sc.layers):
        pw, t = sc.plane_waves[0], ds.trace_time.values
        along = np.array([pw.profile(ds.receiver_x.values, tt, sc.material, sc.dim)[0] for tt in t]).T
        zero = np.zeros_like(along)
        return np.concatenate([along, zero] if pw.component == "x" else [zero, along])
    return None


def exact_snapshots(ds: xr.Dataset) -> dict[str, np.ndarray] | None:
    """The exact snapshot displacements {ux, uz} of a plane-pulse run (`PlaneWave.profile`), shaped
    as the run's snapshots; None for any other scene (Lamb's solution at every node would cost
    more than the runs)."""
    sc = run_scene(ds)
    if not (len(sc.plane_waves) == 1 and sc.dim == 2 and not (sc.forces or sc.cracks or sc.layers)) or "ux" not in ds:
        return None
    pw = sc.plane_waves[0]
    x = ds.ux.x.values
    along = np.stack([np.broadcast_to(pw.profile(x, float(t), sc.material, sc.dim)[0], ds.ux.shape[1:]) for t in ds.time.values])
    zero = np.zeros_like(along)
    return {"ux": along, "uz": zero} if pw.component == "x" else {"ux": zero, "uz": along}


def line_force_full_space(rho: float, lam: float, mu: float, force: ArrayLike, direction: tuple[float, float],
                          dx: ArrayLike, dz: ArrayLike, times: ArrayLike) -> tuple[np.ndarray, np.ndarray]:
    """Displacements (u_x, u_z) [m] at offsets (dx, dz) [m] from a line force force(t) [N/m] along
    the unit `direction` (x, z) in an unbounded plane-strain solid, at `times` [s]: the 2D
    elastodynamic Green's function (Eringen & Suhubi 1975, sec. 7.13; Kausel 2006, "Fundamental
    solutions in elastodynamics", sec. 3.1), in the frequency domain with time factor exp(i w t),

        G_ij = [psi delta_ij - chi g_i g_j] / (4 i mu),   g = (dx, dz) / r,
        psi = H0(ks r) - [H1(ks r) - (cs / cp) H1(kp r)] / (ks r),
        chi = (cs / cp)^2 H2(kp r) - H2(ks r),

    H_n the Hankel functions of the second kind (outgoing waves for exp(i w t)), k = w / c; the
    far field (H2 -> -H0) is the P wave g g H0(kp r) / (4 i (lam + 2 mu)) and the S wave
    (delta - g g) H0(ks r) / (4 i mu). The force's spectrum (an FFT over 8x the last time, its zero frequency
    dropped: a Ricker has none) times G, back to time. Nothing here is shared with the solvers."""
    hankel = special.hankel2
    dx, dz = (np.atleast_1d(np.asarray(v, float)) for v in (dx, dz))
    times = np.asarray(times, float)
    cp, cs = np.sqrt((lam + 2 * mu) / rho), np.sqrt(mu / rho)
    dt = min(float(np.min(np.diff(times))) if times.size > 1 else times.max() / 400, times.max() / 400)
    nt = int(2 ** np.ceil(np.log2(8 * times.max() / dt)))
    t = np.arange(nt) * dt
    f_hat = np.fft.rfft(force(t))
    w = 2 * np.pi * np.fft.rfftfreq(nt, dt)[1:]
    r = np.hypot(dx, dz)
    gx, gz = dx / r, dz / r
    ux, uz = np.zeros((r.size, nt)), np.zeros((r.size, nt))
    for n in range(r.size):
        kp, ks = w * r[n] / cp, w * r[n] / cs
        psi = hankel(0, ks) - (hankel(1, ks) - (cs / cp) * hankel(1, kp)) / ks
        chi = (cs / cp) ** 2 * hankel(2, kp) - hankel(2, ks)
        g = {(a, b): (psi * (a == b) - chi * ga * gb) / (4j * mu)
             for a, ga in (("x", gx[n]), ("z", gz[n])) for b, gb in (("x", gx[n]), ("z", gz[n]))}
        for comp, out in (("x", ux), ("z", uz)):
            spec = (g[(comp, "x")] * direction[0] + g[(comp, "z")] * direction[1]) * f_hat[1:]
            out[n] = np.fft.irfft(np.concatenate([[0.0], spec]), nt)
    return (np.array([np.interp(times, t, u) for u in ux]), np.array([np.interp(times, t, u) for u in uz]))
