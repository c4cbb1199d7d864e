"""mpsfdm: when can a particle method be trusted for elastic waves in solids? MPS against FDM."""
__version__ = "0.1.0"
