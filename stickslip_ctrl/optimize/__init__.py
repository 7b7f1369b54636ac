"""Generic optimisation (knows nothing about delay equations or drilling)."""

from .nonsmooth import NonsmoothResult, min_norm_in_hull, minimize_nonsmooth

__all__ = ["NonsmoothResult", "minimize_nonsmooth", "min_norm_in_hull"]
