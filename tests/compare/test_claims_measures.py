"""The measures behind the claims study (studies.claims) on cases with known answers: the top-row
strain norm on the points a nested ladder shares, and the head-wave rule."""
import numpy as np
import pytest
import xarray as xr

from compare import row_strain_norm, shows_head_wave
from mpsfdm.shared.schema import build_dataset
from scene import load_scene, to_json

SCENE = load_scene("uenishi2009")
A, B, C = 1e-3, 0.4, 2e-3  # ux = A x + B z^2, uz = C x z: second-order differences are exact on it


def quadratic_run(h: float, times=(0.1, 0.2)) -> xr.Dataset:
    z, x = np.arange(int(round(0.19 / h)) + 1) * h, np.arange(int(round(1.0 / h)) + 1) * h
    Z, X = np.meshgrid(z, x, indexing="ij")
    s = np.arange(1, len(times) + 1)[:, None, None]  # each snapshot a multiple of the field
    snaps = {"ux": s * (A * X + B * Z ** 2), "uz": s * (C * X * Z)}
    return build_dataset("fdm", to_json(SCENE), "{}", {"z": z, "x": x}, np.array(times), snaps, None, None,
                         {"dt": 0.004, "n_steps": 100, "spacing": h})


def test_the_top_row_strain_norm_is_the_same_on_every_level_of_a_nested_ladder():
    """Exact: on ux = A x + B z^2, uz = C x z the strain on the top row z = Lz is exx = A, ezz = C x,
    exz = (2B + C) Lz / 2 (the one-sided differences at the face are exact for quadratics), so the
    norm over the paper grid's 101 nodes and two snapshots (the second twice the first) is known in
    closed form and the same at h = 0.01, 0.005 and 0.0025 m. Reading the row below the face, or
    the x points shifted by one node, gives another number."""
    x = np.round(np.arange(101) * 0.01, 10)
    eps2 = A ** 2 + (C * x) ** 2 + 2 * ((2 * B + C) * 0.19 / 2) ** 2
    expected = np.sqrt((1 + 4) * np.sum(eps2))
    for h in (0.01, 0.005, 0.0025):
        assert row_strain_norm(quadratic_run(h), 0.19, x) == pytest.approx(expected, rel=1e-10)
    run = quadratic_run(0.005)
    assert row_strain_norm(run, 0.19 - 0.005, x) != pytest.approx(expected, rel=1e-3)
    with pytest.raises(ValueError, match="not nodes"):
        row_strain_norm(quadratic_run(0.01), 0.19, x + 0.005)


def _picks(error: float, amplitude: float, d: float = 0.05) -> xr.Dataset:
    return xr.Dataset({"mean_abs_error": ((), error), "amplitude_ratio": ((), amplitude)},
                      coords={"distance_to_face": ("receiver", [d, d])})


def test_the_head_wave_rule_at_its_thresholds():
    """A line d = 0.05 m below the face, where the head wave trails the P front by
    d cos(theta_c)/cs: picks within a third of that lag and a head/P amplitude above 0.1 show the
    wave; a pick error just beyond the third, or an amplitude of 0.1, do not."""
    cp, cs = SCENE.material.cp(2), SCENE.material.cs()
    lag = 0.05 * np.sqrt(1 - (cs / cp) ** 2) / cs
    assert shows_head_wave(_picks(0.99 * lag / 3, 0.2), cp, cs)
    assert not shows_head_wave(_picks(1.01 * lag / 3, 0.2), cp, cs)
    assert not shows_head_wave(_picks(0.5 * lag / 3, 0.1), cp, cs)
