"""Where the spectral searches start: the Theorem 1 gain (kept on its model) and seeded random
gains, each inside the gain bound."""

from __future__ import annotations

import numpy as np

from .._checks import check_count
from ..dde import LinearDDE
from .lmi import LMIInfeasibleError, razumikhin_state_feedback
from .spectral import random_starts


def _into_ball(gain: np.ndarray, limit: float) -> np.ndarray:
    """``gain`` scaled down, if needed, to the admissible norm ``limit`` (a start must lie inside)."""
    return gain * min(1.0, limit / float(np.linalg.norm(gain)))


def _spectral_starts(
    model: LinearDDE, search: dict, start_from_lmi: bool, default_count: int, default_limit: float
) -> dict:
    """The options of :func:`minimize_feedback_abscissa` with the default bound and starts filled in."""
    options = dict(search)
    options.setdefault("gain_limit", default_limit)
    n_starts = check_count("n_starts", options.pop("n_starts", default_count))
    if "starts" in options:
        return options
    limit, seed = float(options["gain_limit"]), int(options.get("seed", 0))
    starts = []
    if start_from_lmi and (gain := _lmi_gain(model)) is not None:
        starts.append(_into_ball(gain, limit))
    options["starts"] = starts + random_starts((1, model.dimension), n_starts - len(starts), limit, seed)
    return options


def _lmi_gain(model: LinearDDE) -> np.ndarray | None:
    """The Theorem 1 gain of ``model`` (None where (37) is infeasible), kept on the model: a front of
    spectral designs, or several seeds, start from it again and again, and it depends on the model
    alone."""
    if "lmi_gain" not in model._cache:
        try:
            model._cache["lmi_gain"] = razumikhin_state_feedback(model)[0].F
        except LMIInfeasibleError:
            model._cache["lmi_gain"] = None
    return model._cache["lmi_gain"]
