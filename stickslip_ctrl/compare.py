"""Moved to :mod:`stickslip_ctrl.jobs.compare`; this path works for one release and warns."""

import warnings as _warnings

from .jobs.compare import *  # noqa: F403
from .jobs.compare import __all__  # noqa: F401

_warnings.warn(
    "stickslip_ctrl.compare moved to stickslip_ctrl.jobs.compare; the old path goes in the next release",
    DeprecationWarning,
    stacklevel=2,
)
