"""File formats: OpenSim Storage (``.sto``/``.mot``)."""

from .sto import StoTable, read_sto, write_sto

__all__ = ["StoTable", "read_sto", "write_sto"]
