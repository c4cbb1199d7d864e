"""Staggered-grid velocity-stress finite differences in the spirit of SWIFD (Virieux 1986; Levander 1988)."""
from .config import FDMConfig, stable_dt, time_step
from .run import FDMRun
from .solver import solve

Config = FDMConfig  # the solver's config class, for code that handles either solver

__all__ = ["Config", "FDMConfig", "FDMRun", "solve", "stable_dt", "time_step"]
