"""The explicit MPS elastic-solid model of Uenishi (2009) eqs. 1-21 (Koshizuka, Chikazawa & Oka 1999)."""
from .config import MPSConfig
from .run import MPSRun, stable_dt, time_step
from .solver import solve

Config = MPSConfig  # the solver's config class, for code that handles either solver

__all__ = ["Config", "MPSConfig", "MPSRun", "solve", "stable_dt", "time_step"]
