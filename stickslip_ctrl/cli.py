"""Moved to :mod:`stickslip_ctrl.jobs.cli`; this path works for one release and warns."""

import warnings as _warnings

from .jobs.cli import *  # noqa: F403
from .jobs.cli import __all__  # noqa: F401

_warnings.warn(
    "stickslip_ctrl.cli moved to stickslip_ctrl.jobs.cli; the old path goes in the next release",
    DeprecationWarning,
    stacklevel=2,
)

if __name__ == "__main__":
    from .jobs.cli import main

    raise SystemExit(main())
