"""stickslip-ctrl: analysis and control of torsional stick-slip in rotary drilling with drag bits.

The analysis and controller synthesis of Besselink, Vromen, Kremers and van de Wouw,
"Analysis and control of stick-slip oscillations in drilling systems", IEEE Transactions
on Control Systems Technology 24(5), 2016.
"""

__version__ = "0.1.0"

from .dde import LinearDDE, characteristic_roots, spectral_abscissa
from .params import DrillingParameters, PhysicalDrillingSystem, besselink2016
from .saturated_design import design_saturated_theorem1
from .synthesis import design_output_feedback, design_state_feedback
from .top_drive_design import design_for_top_drive

__all__ = [
    "__version__",
    "DrillingParameters",
    "PhysicalDrillingSystem",
    "besselink2016",
    "LinearDDE",
    "characteristic_roots",
    "spectral_abscissa",
    "design_state_feedback",
    "design_output_feedback",
    "design_for_top_drive",
    "design_saturated_theorem1",
]
