"""Floor 1, the contract every solver and analysis shares: the keyed numba cache (jit), the Dataset
schema and atomic netCDF I/O (schema), the reference lattice and receivers (lattice), and the one
time loop both solvers use (timeloop). It imports only from `scene`."""

__version__ = "0.1.0"
