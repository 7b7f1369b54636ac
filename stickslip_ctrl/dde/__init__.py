"""Linear delay differential equations and their spectra (generic: knows nothing about drilling)."""

from .spectrum import (
    AbscissaGradient,
    CharacteristicRoots,
    SpectrumConvergenceError,
    characteristic_roots,
    observer_abscissa,
    spectral_abscissa,
    state_feedback_abscissa,
)
from .system import LinearDDE

__all__ = [
    "LinearDDE",
    "CharacteristicRoots",
    "SpectrumConvergenceError",
    "AbscissaGradient",
    "characteristic_roots",
    "spectral_abscissa",
    "state_feedback_abscissa",
    "observer_abscissa",
]
