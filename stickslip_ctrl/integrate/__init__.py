"""Generic time-stepping pieces for delay equations (nothing here knows about drilling)."""

from .history import HermiteHistory, hermite_cubic, hermite_interpolate

__all__ = ["HermiteHistory", "hermite_interpolate", "hermite_cubic"]
