"""Drilling analysis: the axial and the averaged torsional dynamics of Sections III-IV."""

from .torsional import design_model_from_coefficients

__all__ = ["design_model_from_coefficients"]
