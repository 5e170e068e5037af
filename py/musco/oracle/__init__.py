"""OpenSim 4.6 as the reference ("oracle") for musco's engine.

Importing this package does not import ``opensim``; its functions do, and raise
:class:`OracleUnavailable` without it.
"""

from .opensim_forward import (
    ORACLE_VERSION,
    OracleError,
    OracleResult,
    OracleUnavailable,
    PathOracle,
    coordinate_motion_types,
    default_cache_dir,
    opensim_available,
    opensim_version,
    simulate,
    simulate_cached,
)

__all__ = [
    "ORACLE_VERSION",
    "OracleError",
    "OracleResult",
    "OracleUnavailable",
    "PathOracle",
    "coordinate_motion_types",
    "default_cache_dir",
    "opensim_available",
    "opensim_version",
    "simulate",
    "simulate_cached",
]
