"""Staggered-grid velocity-stress finite differences in the spirit of SWIFD (Virieux 1986; Levander 1988)."""
from .config import FDMConfig, stable_dt, time_step
from .solver import FDMRun, solve

__all__ = ["FDMConfig", "FDMRun", "solve", "stable_dt", "time_step"]
