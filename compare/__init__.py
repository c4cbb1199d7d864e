"""Pure functions of mpsfdm Datasets: error norms, head-wave picks, strain deficits, speeds, energy."""
import xarray as xr

from ._runs import run_scene
from .norms import common_points, energy_norm_error, error_norms, same_scene, trace_error, window_error
from .picks import HEAD_WAVE_RULE, envelope_pick, head_wave_picks, head_wave_time, rotation_traces, shows_head_wave
from .speeds import guided_wave_speeds, line_group_velocity, line_phase_velocity, s0_dispersion, s0_group_velocity
from .strain import boundary_deficit, row_strain_norm, strains


def energy_drift(ds: xr.Dataset, after: float = 0.0) -> float:
    """(E_last - E_first)/E_first of kinetic + strain energy for energy_time > `after`."""
    E = (ds.kinetic_energy + ds.strain_energy).where(ds.energy_time > after, drop=True).values
    return float((E[-1] - E[0]) / E[0])


__all__ = ["head_wave_picks", "energy_norm_error", "trace_error", "guided_wave_speeds", "line_group_velocity", "line_phase_velocity",
           "s0_dispersion", "s0_group_velocity", "common_points", "error_norms", "same_scene", "window_error", "envelope_pick",
           "head_wave_time",
           "rotation_traces", "boundary_deficit", "strains", "energy_drift", "run_scene", "HEAD_WAVE_RULE", "shows_head_wave",
           "row_strain_norm"]
