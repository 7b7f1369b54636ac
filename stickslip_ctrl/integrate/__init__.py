"""Generic time-stepping pieces for delay equations (nothing here knows about drilling)."""

from .history import HermiteHistory

__all__ = ["HermiteHistory"]
