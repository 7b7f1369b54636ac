"""Moved to :mod:`stickslip_ctrl.jobs.reproduce`; this path works for one release and warns."""

import warnings as _warnings

from .jobs.reproduce import *  # noqa: F403
from .jobs.reproduce import __all__  # noqa: F401

_warnings.warn(
    "stickslip_ctrl.reproduce moved to stickslip_ctrl.jobs.reproduce; the old path goes in the next release",
    DeprecationWarning,
    stacklevel=2,
)
