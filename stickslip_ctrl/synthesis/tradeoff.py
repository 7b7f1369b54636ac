"""The decay-rate/gain front: the spectral designs' best abscissa against their gain bound (fig13)."""

from __future__ import annotations

import math
import numbers

import numpy as np

from .._checks import check_options
from ..dde import LinearDDE, spectral_abscissa
from ..errors import ArgumentError, ArgumentTypeError
from ._starts import _spectral_starts
from .design import (
    _SEARCH_KEYWORDS,
    DEFAULT_F_LIMIT,
    DEFAULT_STARTS,
    _design_model,
    _search_arguments,
    _time_scale_ratio,
)
from .observer_design import _observer_starts
from .spectral import minimize_feedback_abscissa, minimize_observer_abscissa, search_options

__all__ = ["tradeoff"]


def tradeoff(
    params,
    gain_limits,
    *,
    kind: str = "state",
    n_starts: int | None = None,
    seed: int | None = None,
    time_limit: float | None = None,
    max_evaluations: int | None = None,
    **options,
):
    """The decay-rate/gain front: the optimal abscissa at each gain limit, as a pandas DataFrame.

    One row per limit (in increasing order): ``gain_limit``, ``abscissa`` (``alpha`` of (46) for
    ``kind="state"``, ``beta`` of (47) for ``kind="observer"``), ``gain_norm``, ``converged``,
    ``stabilizing`` and, for state feedback on a parameter set, ``time_scale_ratio``: the axial
    limit-cycle frequency over ``-alpha`` (Remark 2 asks it to stay large). A limit too small to
    stabilise is a row with ``stabilizing=False`` and the best abscissa found, not an error. Each
    limit is warm-started from the previous optimum (feasible for the larger limit), so the
    abscissa never gets worse as the limit grows. ``n_starts``, ``seed``, the budgets (per limit)
    and ``options`` go to the spectral search (``start_from_lmi`` for state feedback); the starts
    are the defaults and the previous optimum.

    Parameters
    ----------
    params : DrillingParameters or LinearDDE
        The plant or its design model.
    gain_limits : sequence of float
        The bounds (> 0).
    kind : {"state", "observer"}
    n_starts, seed, time_limit, max_evaluations
        The search's starts and budgets (per limit).
    **options
        Passed to the spectral search.

    Returns
    -------
    pandas.DataFrame

    Raises
    ------
    ArgumentError
        An empty or non-positive ``gain_limits``, an unknown ``kind`` or option.
    ArgumentTypeError
        ``gain_limits`` not numbers (a string included).
    """
    import pandas as pd

    if kind not in ("state", "observer"):
        raise ArgumentError(f"kind must be 'state' or 'observer', got {kind!r}")
    if isinstance(gain_limits, (str, bytes)) or not all(
        isinstance(v, numbers.Real) and not isinstance(v, bool) for v in np.atleast_1d(np.asarray(gain_limits, object))
    ):
        raise ArgumentTypeError(f"gain_limits must be a sequence of numbers, got {gain_limits!r}")
    limits = sorted(float(v) for v in np.atleast_1d(np.asarray(gain_limits, dtype=float)))
    if not limits or not all(math.isfinite(v) and v > 0 for v in limits):
        raise ArgumentError(f"gain_limits must be positive finite numbers, got {gain_limits!r}")
    search = minimize_feedback_abscissa if kind == "state" else minimize_observer_abscissa
    extra = {"start_from_lmi"} if kind == "state" else set()
    check_options(options, search_options(search) - set(_SEARCH_KEYWORDS) | extra, f"tradeoff(kind={kind!r})")
    options = {**_search_arguments(seed=seed, time_limit=time_limit, max_evaluations=max_evaluations), **options}
    model, _ = _design_model(params)
    ratio_of = _time_scale_ratio(params) if kind == "state" else None
    rows, previous = [], None
    for limit in limits:
        opts = _front_options(model, kind, limit, options, n_starts)
        if previous is not None:
            opts["starts"] = [previous] + list(opts["starts"])
        result = search(model, **opts)
        closed = model.with_state_feedback(result.gain) if kind == "state" else model.observer_error(result.gain)
        abscissa = spectral_abscissa(closed)
        previous = result.gain
        rows.append(
            {
                "gain_limit": limit,
                "abscissa": abscissa,
                "gain_norm": float(np.linalg.norm(result.gain)),
                "converged": result.converged,
                "stabilizing": bool(abscissa < 0),
                **({"time_scale_ratio": ratio_of(abscissa)} if ratio_of else {}),
            }
        )
    return pd.DataFrame(rows)


def _front_options(model: LinearDDE, kind: str, limit: float, options: dict, n_starts) -> dict:
    """The search options of one gain limit of the front, with its default starts."""
    options = dict(options, gain_limit=limit)
    if kind == "state":
        start_from_lmi = options.pop("start_from_lmi", True)
        if n_starts is not None:
            options["n_starts"] = n_starts
        return _spectral_starts(model, options, start_from_lmi, DEFAULT_STARTS, DEFAULT_F_LIMIT)
    options["starts"] = _observer_starts(
        model, limit, DEFAULT_STARTS if n_starts is None else n_starts, int(options.get("seed", 0))
    )
    return options
