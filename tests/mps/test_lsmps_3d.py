"""lsmps in 3D (mps.lsmps's fits on the 9-term second-order basis, the traction rows of faces, edges
and corners; mps.lsmps_scheme on the 3D lattice): its fits against exact quadratic fields built
here from polynomial coefficients (independent of mps.lsmps), the traction-free condition of its
faces, edges and corners, the corner modes' hyperviscosity from an exact modal analysis, a long run,
the point force as a face traction, and plane strain realised in 3D against the 2D exact solution."""
from dataclasses import replace
from functools import lru_cache
from itertools import product

import numpy as np
import pytest
from modal import apply_blocks, damped_growth, lsmps_body, operator_eigenvalues

import mps
from compare.exact import lamb_reference, trace_misfits
from mps.modes import MARGIN, ZETA_GRID, corner_mode_zeta
from scene import Boundary, Material, PointForce, Receivers, Scene, SceneError, load_scene

MAT = Material(1000.0, 1000.0, 0.3)
LAM, MU, RHO = MAT.lam(3), MAT.mu, MAT.rho
FACES = ("left", "right", "bottom", "top", "front", "back")
# the monomials of a quadratic in (x, y, z) as exponents
MONOMIALS = [e for e in product(range(3), repeat=3) if sum(e) <= 2]


def _box(n=(7, 6, 5), l0=0.01, material=MAT, layout="node", **edges):
    """The operator of a box of n = (nx, ny, nz) particles with the given faces (default free), and
    its particles: on the nodes of a box (n - 1) l0 a side, or at the cell centres of a box n l0."""
    faces = {f: edges.get(f, Boundary()) for f in FACES}
    return lsmps_body(dict(zip(("x", "y", "z"), n)), l0, material, layout, faces, "lsmps_box")


_apply = apply_blocks


def _field(coef, x):
    """u_c = sum_k coef[c, k] x^MONOMIALS[k] (n, 3)."""
    return np.stack([sum(coef[c, k] * np.prod(x ** np.array(e), axis=1) for k, e in enumerate(MONOMIALS))
                     for c in range(3)], 1)


def _gradient(coef, x):
    """du_c/dx_d (n, 3, 3) of _field, differentiated term by term."""
    g = np.zeros((len(x), 3, 3))
    for k, e in enumerate(MONOMIALS):
        for d in range(3):
            if e[d]:
                lower = np.array(e) - np.eye(3, dtype=int)[d]
                g[:, :, d] += e[d] * coef[:, k][None, :] * np.prod(x ** lower, axis=1)[:, None]
    return g


def _navier(coef):
    """rho a of Navier's equations, mu lap u + (lam + mu) grad div u, of _field (constant)."""
    H = np.zeros((3, 3, 3))  # H[c, a, b] = d2 u_c / dx_a dx_b
    for k, e in enumerate(MONOMIALS):
        if sum(e) == 2:
            a, b = [d for d in range(3) for _ in range(e[d])]
            H[:, a, b] += coef[:, k] * (2.0 if a == b else 1.0)
            if a != b:
                H[:, b, a] += coef[:, k]
    return (MU * np.einsum("caa->c", H) + (LAM + MU) * np.einsum("aca->c", H)) / RHO


def _stress(g):
    eps = 0.5 * (g + g.transpose(0, 2, 1))
    return LAM * np.trace(eps, axis1=1, axis2=2)[:, None, None] * np.eye(3) + 2 * MU * eps


def _traction_free_quadratic(planes, rng):
    """Coefficients of a quadratic field whose traction vanishes on each plane (axis, coordinate,
    outward normal): the null space of sigma(x) n = 0 at three points of every plane (sigma is
    linear in x), drawn at random within it; its Hessian is not zero."""
    probes = rng.uniform(0.0, 0.1, (3, 3))
    rows = []
    for axis, at, normal in planes:
        pts = probes.copy()
        pts[:, axis] = at
        cols = []
        for k in range(3 * len(MONOMIALS)):
            unit = np.zeros(3 * len(MONOMIALS))
            unit[k] = 1.0
            cols.append((_stress(_gradient(unit.reshape(3, -1), pts)) @ normal).ravel())
        rows.append(np.array(cols).T)
    _, s, vt = np.linalg.svd(np.concatenate(rows))
    null = vt[np.sum(s > 1e-10 * s[0]):]
    coef = (rng.standard_normal(len(null)) @ null).reshape(3, -1)
    assert abs(_navier(coef)).max() > 1e-3 * abs(coef).max() * MU / RHO
    return coef


def test_unconstrained_fits_are_exact_for_quadratic_fields_on_every_particle():
    """With every face prescribed (no traction rows), a random quadratic field gives the exact
    gradient and Navier acceleration on every particle: inside, on the faces, the edges and the
    corners, whose neighbourhoods are one-sided; both layouts."""
    for layout in ("node", "cell"):
        _, b, x0, _, op = _box(layout=layout, **{f: Boundary("fixed") for f in FACES})
        coef = np.random.default_rng(0).standard_normal((3, len(MONOMIALS)))
        np.testing.assert_allclose(_apply(b, op["D"], _field(coef, x0)), _gradient(coef, x0), atol=1e-9)
        a = _navier(coef)
        np.testing.assert_allclose(_apply(b, op["B"], _field(coef, x0)), np.tile(a, (len(x0), 1)), rtol=0,
                                   atol=1e-9 * np.abs(a).max())


@pytest.mark.parametrize("layout", ["node", "cell"])
@pytest.mark.parametrize("free", [("top",), ("left", "front"), ("left", "front", "bottom")])
def test_constrained_fits_are_exact_for_quadratic_fields_that_free_the_faces(free, layout):
    """With one free face, two meeting at an edge, or three meeting at a corner (the other faces
    prescribed), a quadratic field whose traction vanishes on those faces gives the exact gradient
    and Navier acceleration on every particle: the faces', the edge's and the corner's included,
    where a particle's fit carries the traction rows of every face it lies on. On the cell layout
    the faces lie l0/2 beyond the outer rows and the fits' constraints are taken there."""
    edges = {f: Boundary("fixed") for f in FACES if f not in free}
    scene, b, x0, faces, op = _box(layout=layout, **edges)
    lengths = {"x": scene.geometry.Lx, "y": scene.geometry.Ly, "z": scene.geometry.Lz}
    side = {"left": ("x", 0), "right": ("x", 1), "front": ("y", 0), "back": ("y", 1), "bottom": ("z", 0), "top": ("z", 1)}
    planes = []
    for f in free:
        a, s = side[f]
        axis = ("x", "y", "z").index(a)
        planes.append((axis, s * lengths[a], (2 * s - 1) * np.eye(3)[axis]))
    # the edge's or the corner's particles carry every free face
    assert max(sum(face.components == "nt" for face in f) for f in faces) == len(free)
    coef = _traction_free_quadratic(planes, np.random.default_rng(1))
    u = _field(coef, x0)
    if layout == "node":
        np.testing.assert_allclose(_apply(b, op["D"], u), _gradient(coef, x0), atol=1e-9 * np.abs(coef).max())
    a = _navier(coef)
    np.testing.assert_allclose(_apply(b, op["B"], u), np.tile(a, (len(x0), 1)), rtol=0, atol=1e-8 * np.abs(a).max())


@pytest.mark.parametrize("drive", ["normal", "tangential"])
def test_face_edge_and_corner_fits_carry_zero_traction_for_any_field(drive):
    """On a box with every face free but the left one driven (normally: its tangential tractions
    free; tangentially along y: its normal and z tractions free), the gradient of every face
    particle's fit gives zero for each traction component its faces leave free, exactly, for a
    random displacement: on the faces, on the twelve edges and at the eight corners (every face a
    particle lies on), while the interior's stresses do not vanish."""
    wav = load_scene("uenishi2009").boundaries.left.wavelet
    left = Boundary("driven", wav, direction=drive)
    scene, b, x0, faces, op = _box(left=left)
    sigma = _stress(_apply(b, op["D"], np.random.default_rng(2).standard_normal((len(x0), 3))))
    driven_free = [a for a in ("x", "y", "z") if a != left.driven_axis("x")]  # the left face's free components
    checked = {1: 0, 2: 0, 3: 0}
    for i, f in enumerate(faces):
        for normal, comps, _ in f:
            t = sigma[i] @ np.array(normal)
            for a in (driven_free if normal[0] < 0 else ("x", "y", "z")):
                np.testing.assert_allclose(t[("x", "y", "z").index(a)], 0.0, atol=1e-9 * np.abs(sigma).max())
        if f:
            checked[len(f)] += 1
    nx, ny, nz = 7, 6, 5
    assert checked[3] == 8 and checked[2] == 4 * ((nx - 2) + (ny - 2) + (nz - 2)) and np.abs(sigma).max() > 100


@lru_cache(maxsize=4)
def _eigenvalues(nu, n, l0=0.01):
    """The eigenvalues of K of a free box of n particles (computed once per box)."""
    _, b, _, _, op = _box(n, l0, material=Material(1000.0, 1000.0, nu))
    return operator_eigenvalues(b, op["B"])


def _growth(nu, zeta, n, l0=0.01):
    """max Re(s) l0 / cp over the modes of u'' = K u - zeta (l0/cp)^3 K^2 u' on a free box (tests/helpers/modal.py)."""
    return damped_growth(_eigenvalues(nu, n, l0), zeta, l0, Material(1000.0, 1000.0, nu).cp(3))


@pytest.mark.parametrize("layout", ["node"])
def test_the_3d_zeta_removes_the_corner_modes_growth_and_half_of_it_does_not(layout):
    """The free 3D box's spectrum holds growing modes at its edges and corners (1e-2 cp/l0 on the
    node layout, 8x the 2D plate's); the 3D rule's zeta (mps.modes.corner_mode_zeta with dim = 3,
    what an unset config.hyperviscosity takes in 3D) leaves none growing faster than the
    rigid-body modes' rounding (1e-6 cp/l0) on the analysed 10 x 6 x 6 box and on a larger
    12 x 7 x 7 one (the margin's claim), and half of it leaves the growth: exact modal analysis."""
    zeta = corner_mode_zeta(MAT, layout, 2.1, dim=3)
    assert _growth(0.3, 0.0, (10, 6, 6)) > 1e-3
    assert _growth(0.3, zeta, (10, 6, 6)) < 1e-6 and _growth(0.3, zeta, (12, 7, 7)) < 1e-6
    assert _growth(0.3, zeta / 2, (10, 6, 6)) > 1e-6


def test_3d_poissons_ratios_are_served_where_the_modal_analysis_damps_them():
    """In 3D the corner modes of a free box outgrow the rule's hyperviscosity at a lower Poisson's
    ratio than in 2D: at nu = 0.45 the exact modal analysis of the 10 x 6 x 6 box, built here,
    leaves a mode growing (> 1e-4 cp/l0) at the largest zeta the rule may take, and the rule
    refuses the body (one line naming material.nu); at nu = 0.3 its zeta leaves none growing."""
    assert _growth(0.45, ZETA_GRID[-1] / MARGIN, (10, 6, 6)) > 1e-4
    with pytest.raises(SceneError, match="material.nu"):
        corner_mode_zeta(Material(1000.0, 1000.0, 0.45), "node", 2.1, dim=3)
    assert _growth(0.3, corner_mode_zeta(MAT, "node", 2.1, dim=3), (10, 6, 6)) < 1e-6


def test_a_long_free_box_run_stays_bounded():
    """A free 3D box (11 x 7 x 7 particles) from seeded noise, 4000 steps at the default Courant
    number with the 3D rule's zeta: max |v| does not grow (the stability study's criterion). With
    zeta = 0 its corner modes grow: the same run without the hyperviscosity exceeds the bound."""
    scene, *_ = _box((11, 7, 7))
    scene = replace(scene, receivers=Receivers())
    grown = []
    for zeta in (None, 0.0):
        run = mps.MPSRun(scene, mps.MPSConfig(spacing=0.01, scheme="lsmps", hyperviscosity=zeta, check_stability=zeta is None))
        run.seed_noise(np.random.default_rng(0))
        run.advance(2000)
        mid = run.max_speed()
        run.advance(2000)
        grown.append(run.max_speed() / mid)
    assert grown[0] <= 1.5 < grown[1], grown


def extruded(scene2: Scene, h: float, rows: int = 4) -> Scene:
    """A 2D line-load scene as plane strain in 3D: extruded in y over `rows` spacings between
    symmetry faces (whose mirrors make the lattice infinite in y), its line load F as a point force
    F h on every node of the load line, the receivers on the middle node line."""
    f = scene2.forces[0]
    wav = replace(f.wavelet, amplitude=f.wavelet.amplitude * h)
    forces = tuple(PointForce(f.x, f.z, wav, y=k * h, fx=f.fx, fz=f.fz) for k in range(rows + 1))
    rec = Receivers(points=tuple((x, z, rows // 2 * h) for x, z in scene2.receivers.points), interval=scene2.receivers.interval)
    faces = replace(scene2.boundaries, front=Boundary("symmetry"), back=Boundary("symmetry"))
    return replace(scene2, geometry=replace(scene2.geometry, Ly=rows * h), forces=forces, receivers=rec, boundaries=faces)


def _plane_strain_misfits(h: float) -> tuple[float, float]:
    """The worst surface misfits of lsmps 2D and 3D (Lamb's half block, extruded) at spacing h
    against Lamb's exact solution."""
    s2 = load_scene("lamb_half_block")
    d2 = mps.solve(s2, mps.MPSConfig(spacing=h, scheme="lsmps"))
    exact = lamb_reference(d2)
    d3 = mps.solve(extruded(s2, h), mps.MPSConfig(spacing=h, scheme="lsmps"))
    surface = np.isclose([z for _, z in s2.receivers.points], s2.geometry.Lz)
    pick = np.r_[surface, surface]
    return float(trace_misfits(d2, exact, "peak")[pick].max()), float(trace_misfits(d3, exact, "peak")[pick].max())


@pytest.mark.slow
def test_plane_strain_in_3d_reproduces_the_2d_exact_solution():
    """Lamb's half block (the line load on its symmetry plane) extruded in y between symmetry faces
    is plane strain: lsmps 3D, its load a point force on every node of the load line (a face
    traction F / l0^2 through the face particles' fits), against Lamb's exact solution (compare.exact,
    independent of the solvers): the worst surface misfit within 10 % of lsmps 2D's at the same
    spacing, here 5 points per S wavelength (measured 21.3 % against 20.1 %, 1.06x; at 10 and 20
    points 7.55 / 2.21 % against 7.33 / 2.18 %, the full test below), so the 3D faces, edges and
    point-force traction carry the 2D scheme's accuracy."""
    worst2, worst3 = _plane_strain_misfits(0.025)
    assert worst2 < 0.22 and abs(worst3 / worst2 - 1) < 0.1, (worst2, worst3)


@pytest.mark.full
def test_plane_strain_in_3d_converges_at_the_2d_order():
    """The extruded Lamb half block at 10 and 20 points per S wavelength (0.92 M particles with the
    mirror rows at 20): lsmps 3D's worst surface misfit within 10 % of lsmps 2D's at each spacing
    and its order between them within 0.1 of 2D's (measured 1.77 against 1.75; the 2D order rises
    to 1.92 from 20 to 40 points in the Lamb study)."""
    (a2, a3), (b2, b3) = _plane_strain_misfits(0.0125), _plane_strain_misfits(0.00625)
    assert abs(a3 / a2 - 1) < 0.1 and abs(b3 / b2 - 1) < 0.1, (a2, a3, b2, b3)
    assert abs(np.log2(a3 / b3) - np.log2(a2 / b2)) < 0.1, (a2, a3, b2, b3)
