"""The measures behind the claims study (studies.claims) on cases with known answers: the top-row
strain norm on the points a nested ladder shares, and the head-wave rule."""
import numpy as np
import pytest
import xarray as xr

from compare import row_strain_norm, shows_head_wave
from compare.claims import energy_kept, head_wave_window
from compare.focusing import PAPER_TIME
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


WIDTH = 0.01  # s, the synthetic curl pulses' width


def _curl_run(arrival) -> xr.Dataset:
    """A plate run whose only signal is a curl pulse at each receiver of top_1, top_3 and top_5
    (x every 0.01 m), centred at arrival(x, d), sampled every quarter of the paper's time step."""
    cp = SCENE.material.cp(2)
    step = 0.25 * 0.5 * 0.01 / cp
    t = np.arange(1200) * step
    lines, xs, zs = [], [], []
    for name, d in (("top_1", 0.01), ("top_3", 0.03), ("top_5", 0.05)):
        x = np.round(np.arange(101) * 0.01, 10)
        lines += [name] * len(x)
        xs.append(x)
        zs.append(np.full(len(x), 0.19 - d))
    x, z = np.concatenate(xs), np.concatenate(zs)
    centre = arrival(x, 0.19 - z)
    curl = np.exp(-((t[None, :] - centre[:, None]) / WIDTH) ** 2)
    receivers = {"coords": {"receiver_x": x, "receiver_z": z}, "line": lines, "time": t,
                 "traces": {"ux": 0 * curl, "uz": 0 * curl, "curl": curl}}
    nodes = {"z": np.arange(20) * 0.01, "x": np.arange(101) * 0.01}
    return build_dataset("fdm", to_json(SCENE), "{}", nodes, np.array([0.1]), {"ux": np.zeros((1, 20, 101)),
                         "uz": np.zeros((1, 20, 101))}, receivers, None, {"dt": step, "n_steps": 1200, "spacing": 0.01})


def test_the_head_wave_window_keeps_the_head_wave_and_drops_what_lies_outside():
    """Known arrivals: a curl pulse on the head-wave time x/cp + d cos(theta_c)/cs of every receiver
    is kept whole by head_wave_window (its norm is the pulses' over x = 0.3-0.9 m on the three
    lines, on the paper-step times), and so is one three widths inside either end of the window (from a
    quarter of the drive's period before the head-wave time to half a period after); the same pulse 0.3 s earlier or 0.4 s later
    (outside the window) is dropped. A window that took
    d sin(theta_c)/cs for the head wave's lag behind x/cp cuts the pulse near its edge (seen failing)."""
    cp, cs = SCENE.material.cp(2), SCENE.material.cs()
    cos_c = np.sqrt(1 - (cs / cp) ** 2)
    head = head_wave_window(_curl_run(lambda x, d: x / cp + d * cos_c / cs))
    step = 0.5 * 0.01 / cp
    t = np.arange(int(1199 * 0.25) + 1) * step
    x = np.round(np.arange(30, 91) * 0.01, 10)  # 0.3 ... 0.9 m
    expected = np.sqrt(sum(np.sum(np.exp(-((t[None, :] - (x[:, None] / cp + d * cos_c / cs)) / WIDTH) ** 2) ** 2)
                           for d in (0.01, 0.03, 0.05)))
    assert np.linalg.norm(head) == pytest.approx(expected, rel=1e-3)
    period = 0.64 / cp
    for edge in (-period / 4 + 3 * WIDTH, period / 2 - 3 * WIDTH):  # three widths inside the window's start and end
        near_edge = head_wave_window(_curl_run(lambda x, d: x / cp + d * cos_c / cs + edge))
        assert np.linalg.norm(near_edge) == pytest.approx(expected, rel=1e-3)
    for shift in (-0.3, 0.4):  # s: before the window opens (a quarter period ahead), after it closes (half a period on)
        outside = head_wave_window(_curl_run(lambda x, d: x / cp + d * cos_c / cs + shift))
        assert np.linalg.norm(outside) < 1e-6 * expected


def test_energy_kept_is_the_energy_at_the_time_over_that_when_the_drive_ends():
    """A plate run whose energy rises while the drive acts (to 1 J/m at its end, T = 0.64 m / cp)
    and then decays as exp(-(t - T)): energy_kept at 1.164 s is exp(-(1.164 - T)) to the sampling
    (energy every 0.01 s); reading the first sample instead of the drive's end gives the rise's."""
    cp = SCENE.material.cp(2)
    end = 0.64 / cp
    t = np.round(np.arange(0, 1.17, 0.01), 10)
    E = np.where(t < end, t / end, np.exp(-(t - end)))
    nodes = {"z": np.arange(20) * 0.01, "x": np.arange(101) * 0.01}
    ds = build_dataset("fdm", to_json(SCENE), "{}", nodes, np.array([0.1]), {"ux": np.zeros((1, 20, 101))}, None,
                       {"time": t, "kinetic_energy": 0.5 * E, "strain_energy": 0.5 * E}, {"dt": 0.004, "n_steps": 1, "spacing": 0.01})
    first_after = t[t >= end][0]
    expected = np.exp(-(t[np.argmin(np.abs(t - PAPER_TIME))] - end)) / np.exp(-(first_after - end))
    assert energy_kept(ds) == pytest.approx(expected, rel=1e-12)
    assert 0.5 < energy_kept(ds) < 0.6
