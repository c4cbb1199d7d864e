"""The explicit MPS elastic-solid model of Uenishi (2009) eqs. 1-21 (Koshizuka, Chikazawa & Oka 1999)."""
from . import lsmps_scheme  # noqa: F401  (registers the lsmps scheme)
from .config import MPSConfig
from .run import MPSRun, work_estimate
from .solver import make_run, solve
from .timestep import stable_dt, time_step

Config, Run = MPSConfig, MPSRun  # the solver's config and run classes, for code that handles either solver

__all__ = ["Config", "MPSConfig", "MPSRun", "Run", "make_run", "solve", "stable_dt", "time_step", "work_estimate"]
