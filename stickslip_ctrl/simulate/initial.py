"""Initial state and history of a run of the full model (12)-(15), (18), and the paper's Fig. 3 start."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .._checks import check_real
from ..analysis.torsional import TorsionalDesignModel, torsional_design_model
from ..errors import ArgumentError
from ..params import DrillingParameters

__all__ = ["InitialConditions", "fig3_initial_conditions", "nominal_initial_conditions", "FIG3_SPEED_KICK"]


@dataclass(frozen=True)
class InitialConditions:
    """Initial state and history (``t <= 0``) of the full model.

    ``history_t`` increases to 0; ``u``, ``u_dot``, ``phi``, ``phi_dot`` give the history with its
    derivative (for the delayed terms and the delay (15)); their last entries are the positions at
    ``t = 0``. The present velocities ``u_dot0``, ``phi_dot0`` may differ from the history's last
    slope. ``theta0``, ``theta_dot0``: the top drive at ``t = 0``.

    Parameters
    ----------
    history_t : array_like
        Increasing times ending at 0.
    u, u_dot, phi, phi_dot : array_like
        The history on ``history_t``.
    u_dot0, phi_dot0 : float
        The velocities at ``t = 0``.
    theta0, theta_dot0 : float
        The top drive at ``t = 0``.

    Raises
    ------
    ArgumentError
        A history grid that is not increasing to 0, arrays of other shapes, non-finite values.
    """

    history_t: np.ndarray
    u: np.ndarray
    u_dot: np.ndarray
    phi: np.ndarray
    phi_dot: np.ndarray
    u_dot0: float
    phi_dot0: float
    theta0: float = 0.0
    theta_dot0: float = 0.0

    def __post_init__(self):
        t = np.asarray(self.history_t, dtype=float)
        if t.ndim != 1 or t.size < 2 or not np.all(np.isfinite(t)) or np.any(np.diff(t) <= 0) or t[-1] != 0.0:
            raise ArgumentError(
                "history_t must be a finite, strictly increasing 1-D array of at least two times ending at 0"
            )
        object.__setattr__(self, "history_t", t)
        for name in ("u", "u_dot", "phi", "phi_dot"):
            arr = np.asarray(getattr(self, name), dtype=float)
            if arr.shape != t.shape or not np.all(np.isfinite(arr)):
                raise ArgumentError(
                    f"{name} must be a finite array with the shape of history_t {t.shape}, got shape {arr.shape}"
                )
            object.__setattr__(self, name, arr)
        for name in ("u_dot0", "phi_dot0", "theta0", "theta_dot0"):
            object.__setattr__(self, name, check_real(name, getattr(self, name)))

    @classmethod
    def constant(
        cls,
        *,
        u: float,
        phi: float,
        u_dot0: float,
        phi_dot0: float,
        theta0: float = 0.0,
        theta_dot0: float = 0.0,
        length: float = 2.0,
    ) -> InitialConditions:
        """Constant histories ``u(t) = u``, ``phi(t) = phi`` on ``[-length, 0]``."""
        length = check_real("length", length, positive=True)
        t = np.array([-length, 0.0])
        return cls(
            history_t=t,
            u=np.full(2, float(u)),
            u_dot=np.zeros(2),
            phi=np.full(2, float(phi)),
            phi_dot=np.zeros(2),
            u_dot0=u_dot0,
            phi_dot0=phi_dot0,
            theta0=theta0,
            theta_dot0=theta_dot0,
        )


def fig3_initial_conditions(params: DrillingParameters, model: TorsionalDesignModel | None = None) -> InitialConditions:
    """The initial conditions of Figs. 3 and 8: the averaged equilibrium with ``phi'(0) = -2.5``.

    ``phi(t) = n v0 beta A (tau_n0 - tau_crit)`` for ``t <= 0`` (the averaged twist),
    ``theta(0) = theta'(0) = 0``, ``u'(0) = 0`` and ``u(t) = n psi v0 A (tau_n0 - tau_crit)/eta^2``
    for ``t <= 0``. The paper prints the last without ``/eta^2``; we take the value that makes it
    the averaged axial equilibrium of (12) (``eta^2 u = n psi lambda <g>`` with (24)), which is what
    the printed twist is for the torsional equation. ``model`` defaults to
    ``torsional_design_model(params)``.

    Parameters
    ----------
    params : DrillingParameters
    model : TorsionalDesignModel, optional

    Returns
    -------
    InitialConditions
    """
    return _averaged_equilibrium(params, model, phi_dot0=FIG3_SPEED_KICK)


#: the bit-speed perturbation ``phi'(0)`` of the Fig. 3 start
FIG3_SPEED_KICK = -2.5


def _averaged_equilibrium(params: DrillingParameters, model, phi_dot0: float) -> InitialConditions:
    model = model if model is not None else torsional_design_model(params)
    cut = model.A * (params.tau_n0 - model.tau_crit)
    u_eq = params.n * params.psi * params.v0 * cut / params.eta**2
    return InitialConditions.constant(
        u=u_eq, phi=model.twist_offset, u_dot0=0.0, phi_dot0=phi_dot0, length=4.0 * params.tau_n0
    )


def nominal_initial_conditions(
    params: DrillingParameters, model: TorsionalDesignModel | None = None
) -> InitialConditions:
    """The averaged equilibrium itself: the start of :func:`fig3_initial_conditions` without its kick.

    The bit turns at the nominal speed with the averaged twist; only the axial limit cycle, which
    the averaged equilibrium leaves out, disturbs it. A law that keeps the bit turning from here
    keeps stick-slip away rather than ending it.

    Parameters
    ----------
    params : DrillingParameters
    model : TorsionalDesignModel, optional

    Returns
    -------
    InitialConditions
    """
    return _averaged_equilibrium(params, model, phi_dot0=0.0)
