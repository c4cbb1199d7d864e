"""The explicit MPS elastic-solid model of Uenishi (2009) eqs. 1-21 (Koshizuka, Chikazawa & Oka 1999)."""
from .config import MPSConfig
from .solver import MPSRun, solve, stable_dt, time_step

__all__ = ["MPSConfig", "MPSRun", "solve", "stable_dt", "time_step"]
