"""Spiking central pattern generators for the RedBot biped (Russell 2006), reimplemented."""

__version__ = "0.1.0"
