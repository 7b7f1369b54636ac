"""Moved to :mod:`stickslip_ctrl.jobs.rig_design`; this path works for one release and warns."""

import warnings as _warnings

from .jobs.rig_design import *  # noqa: F403
from .jobs.rig_design import __all__  # noqa: F401

_warnings.warn(
    "stickslip_ctrl.rig_design moved to stickslip_ctrl.jobs.rig_design; the old path goes in the next release",
    DeprecationWarning,
    stacklevel=2,
)
