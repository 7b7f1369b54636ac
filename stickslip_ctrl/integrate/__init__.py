"""Generic time-stepping pieces for delay equations (nothing here knows about drilling).

:func:`solve_linear_dde` steps any :class:`~stickslip_ctrl.dde.LinearDDE`; the Hermite histories
serve the simulators.
"""

from .history import HermiteHistory, hermite_cubic, hermite_interpolate, hermite_weights
from .linear import LinearDDESolution, default_step, solve_linear_dde

__all__ = [
    "HermiteHistory",
    "hermite_interpolate",
    "hermite_cubic",
    "hermite_weights",
    "solve_linear_dde",
    "LinearDDESolution",
    "default_step",
]
