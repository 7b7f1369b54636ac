"""Drilling analysis: the fast axial dynamics (Section III) and the averaged torsional dynamics (Section IV)."""

from .averaging import (
    AveragedCoefficients,
    averaged_coefficients,
    averaged_contact,
    default_fit_delays,
    fast_time_averaged_coefficients,
)
from .axial import (
    AxialLimitCycle,
    AxialStabilityChart,
    axial_critical_delay,
    axial_crossings,
    axial_limit_cycle,
    axial_stability_chart,
)
from .torsional import (
    SURFACE_OUTPUTS,
    AveragedTorques,
    TorsionalDesignModel,
    averaged_torques,
    design_model_from_coefficients,
    first_order_delay,
    linearised_torsional_poles,
    torsional_design_model,
)

__all__ = [
    "axial_crossings",
    "axial_critical_delay",
    "AxialStabilityChart",
    "axial_stability_chart",
    "AxialLimitCycle",
    "axial_limit_cycle",
    "AveragedCoefficients",
    "averaged_contact",
    "averaged_coefficients",
    "fast_time_averaged_coefficients",
    "default_fit_delays",
    "SURFACE_OUTPUTS",
    "design_model_from_coefficients",
    "TorsionalDesignModel",
    "torsional_design_model",
    "first_order_delay",
    "AveragedTorques",
    "averaged_torques",
    "linearised_torsional_poles",
]
