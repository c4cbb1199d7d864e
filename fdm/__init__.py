"""Staggered-grid velocity-stress finite differences in the spirit of SWIFD (Virieux 1986; Levander 1988)."""
from .config import FDMConfig, stable_dt, time_step
from .run import FDMRun, work_estimate
from .solver import make_run, solve

Config, Run = FDMConfig, FDMRun  # the solver's config and run classes, for code that handles either solver

__all__ = ["Config", "FDMConfig", "FDMRun", "Run", "make_run", "solve", "stable_dt", "time_step", "work_estimate"]
