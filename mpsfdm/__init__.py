"""mpsfdm: when can a particle method be trusted for elastic waves in solids? MPS against FDM.

The package holds the top floor (cli, bench) and, in `mpsfdm.shared`, floor 1 (README, "Layout")."""
from .shared import __version__

__all__ = ["__version__"]
