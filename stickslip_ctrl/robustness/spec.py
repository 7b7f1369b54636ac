"""The samples of a sweep: grid and bounds parsing, the benchmark box, :class:`SweepSpec`."""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

import numpy as np

from .._checks import check_count, check_seed
from ..errors import ArgumentError
from ..params import DrillingParameters

__all__ = ["SweepSpec", "parse_grid", "parse_bounds", "benchmark_box", "MAX_SAMPLES", "MAX_GRID_POINTS"]

#: the most samples of one Monte Carlo sweep (ten million rows per design: a table of some GB)
MAX_SAMPLES = 10_000_000
#: the most points of one grid (the product of its axes' lengths), for the same reason
MAX_GRID_POINTS = 10_000_000


_FIELDS = tuple(f.name for f in dataclasses.fields(DrillingParameters))


_VARIABLE = tuple(f for f in _FIELDS if f != "n")


def parse_grid(text: str) -> tuple[str, np.ndarray]:
    """``"omega0=3:9:13"`` -> ``("omega0", linspace(3, 9, 13))`` (``field=value`` for a single value).

    Parameters
    ----------
    text : str
        ``field=start:stop:count`` or ``field=value``.

    Returns
    -------
    (str, ndarray)

    Raises
    ------
    ArgumentError
        Malformed text.
    """
    if "=" not in text:
        raise ArgumentError(f"a grid is field=start:stop:count, got {text!r}")
    name, spec = text.split("=", 1)
    parts = spec.split(":")
    try:
        if len(parts) == 1:
            values = np.array([float(parts[0])])
        elif len(parts) == 3:
            start, stop, count = float(parts[0]), float(parts[1]), int(parts[2])
        else:
            raise ValueError
    except ValueError as exc:
        raise ArgumentError(f"a grid is field=start:stop:count (or field=value), got {text!r}") from exc
    if len(parts) == 3:
        count = check_count(f"the count of {text!r}", count, maximum=MAX_GRID_POINTS)
        values = np.linspace(start, stop, count)
    return name.strip(), values


def parse_bounds(text: str) -> tuple[str, tuple[float, float]]:
    """``"omega0=3:9"`` -> ``("omega0", (3.0, 9.0))``: an interval of a field (``low <= high``).

    Parameters
    ----------
    text : str
        ``field=low:high``.

    Returns
    -------
    (str, (float, float))

    Raises
    ------
    ArgumentError
        Malformed text, non-finite or reversed bounds.
    """
    name, _, spec = text.partition("=")
    parts = spec.split(":")
    try:
        if not name.strip() or len(parts) != 2:
            raise ValueError
        low, high = float(parts[0]), float(parts[1])
    except ValueError as exc:
        raise ArgumentError(f"bounds are field=low:high, got {text!r}") from exc
    if not (math.isfinite(low) and math.isfinite(high) and low <= high):
        raise ArgumentError(f"bounds need finite low <= high, got {text!r}")
    return name.strip(), (low, high)


def benchmark_box(params: DrillingParameters) -> dict:
    """The benchmark uncertainty box: ``omega0`` in [3, 9], ``v0`` in [0.5, 1.5] x the nominal.

    Parameters
    ----------
    params : DrillingParameters
        The nominal point (its ``v0``).

    Returns
    -------
    dict
        ``{"omega0": (3, 9), "v0": (0.5 v0, 1.5 v0)}``.
    """
    return {"omega0": (3.0, 9.0), "v0": (0.5 * params.v0, 1.5 * params.v0)}


@dataclass(frozen=True)
class SweepSpec:
    """The samples of a sweep: one row of field values per sample (validated, deterministic).

    Attributes
    ----------
    fields : tuple of str
        The varied fields.
    values : ndarray, shape (samples, len(fields))
        The samples.
    """

    fields: tuple[str, ...]
    values: np.ndarray  # (samples, len(fields))

    @classmethod
    def build(cls, grid=None, samples=None, bounds=None, seed=0) -> SweepSpec:
        if (grid is None) == (samples is None):
            raise ArgumentError("give either grid (a dict field -> values) or samples with bounds, not both/neither")
        if grid is not None:
            if not isinstance(grid, dict) or not grid:
                raise ArgumentError("grid must be a non-empty dict field -> sequence of values")
            names, axes = [], []
            for name, values in grid.items():
                _check_field(name)
                arr = np.atleast_1d(np.asarray(values, dtype=float))
                if arr.ndim != 1 or arr.size == 0:
                    raise ArgumentError(f"grid[{name!r}] is an empty range")
                if not np.all(np.isfinite(arr)):
                    raise ArgumentError(f"grid[{name!r}] contains non-finite values")
                names.append(name)
                axes.append(arr)
            points = math.prod(axis.size for axis in axes)
            if points > MAX_GRID_POINTS:
                raise ArgumentError(f"the grid has {points:,} points, more than the {MAX_GRID_POINTS:,} allowed")
            mesh = np.meshgrid(*axes, indexing="ij")
            return cls(tuple(names), np.stack([m.ravel() for m in mesh], axis=1))
        samples = check_count("samples", samples, maximum=MAX_SAMPLES)
        if not isinstance(bounds, dict) or not bounds:
            raise ArgumentError("random samples need bounds: a dict field -> (low, high)")
        names, lows, highs = [], [], []
        for name, pair in bounds.items():
            _check_field(name)
            try:
                lo, hi = (float(v) for v in pair)
            except (TypeError, ValueError) as exc:
                raise ArgumentError(f"bounds[{name!r}] must be a pair (low, high), got {pair!r}") from exc
            if not (math.isfinite(lo) and math.isfinite(hi)):
                raise ArgumentError(f"bounds[{name!r}] must be finite, got {pair!r}")
            if not lo < hi:
                raise ArgumentError(f"bounds[{name!r}] is an empty range: low {lo} must be below high {hi}")
            names.append(name)
            lows.append(lo)
            highs.append(hi)
        rng = np.random.default_rng(check_seed("seed", seed))
        u = rng.uniform(size=(int(samples), len(names)))
        return cls(tuple(names), np.array(lows) + u * (np.array(highs) - np.array(lows)))

    def parameters(self, base: DrillingParameters) -> list[DrillingParameters]:
        return [base.replace(**dict(zip(self.fields, row, strict=False))) for row in self.values]


def _check_field(name):
    if name not in _VARIABLE:
        raise ArgumentError(f"unknown or fixed parameter field {name!r}; sweepable fields are {list(_VARIABLE)}")
