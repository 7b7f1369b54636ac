"""The top drive that applies a law's torque: its range, rate and power limits, and how it runs the law.

The limits are in the scaled absolute torque of (16) (``R``, not ``R - R0``; ``R0`` is
:attr:`~stickslip_ctrl.params.DrillingParameters.nominal_torque`). A drive also runs the law in
its own way: at a control period (the law's command computed from the measurements at the
sampling instants and held, a zero-order hold), with a latency between the sampling and the
torque's application (the measurement's and the drive's, lumped), through a first-order torque
lag of the motor, and on noisy measurements. All of them are off by default, and the simulator
then runs the law in continuous time exactly as before.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING

from .._checks import check_count, check_real, check_seed
from ..errors import ArgumentError, ArgumentTypeError

#: rad/s per rpm
RAD_PER_S_PER_RPM = 2.0 * math.pi / 60.0

if TYPE_CHECKING:  # pragma: no cover - typing only
    from ..params import DrillingParameters, PhysicalDrillingSystem

__all__ = ["TopDrive", "UNLIMITED", "checked_torque_range"]


@dataclass(frozen=True)
class TopDrive:
    """The top drive that applies a law's torque: its limits and how it runs the law (scaled units of (16)).

    Parameters
    ----------
    torque_range : (float, float) or None
        ``(R_min, R_max)`` in scaled absolute torque ``R`` (the nominal torque on bit is
        ``params.nominal_torque``), ``R_min < R_max``, infinite bounds allowed; ``None``: unlimited.
    rate_limit : float or None
        The bound on ``|dR/dt|`` (scaled torque per scaled time, > 0); ``None``: unlimited.
    name : str
        A label for tables and figures.
    power_limit : float or None
        The motor's power bound ``|R| |omega0 + theta'| <= P`` (scaled torque times scaled speed,
        > 0): above the speed ``P / R_max`` the drive delivers less than ``R_max``. ``None``:
        unlimited. It belongs to the machine, so it is applied by ``simulate(top_drive=...)``
        (a law's own limits are its range and rate).
    sample_period : float or None
        The control period ``h`` (> 0): the law runs at the instants ``k h`` on the measurements
        taken there and its command is held until the next one (a zero-order hold; a linear
        controller's states run on the held measurements, which is its zero-order-hold
        discretisation). ``None``: continuous time.
    latency : float
        The time from a sample to the command computed from it, a whole number of control
        periods (at most ``MAX_LATENCY_SAMPLES``; the measurement's and the drive's latency
        lumped): the law at ``k h`` reads the sample of ``(k - d) h`` (the first sample before
        there is one). Needs ``sample_period``.
    torque_lag : float
        The time constant of the drive's first-order torque lag (>= 0): the applied torque follows
        the rate-limited command by ``R' = (R_cmd - R) / torque_lag``. 0: none.
    noise : (float, float, float) or None
        The standard deviations of the sensor noise on the top-drive angle, its speed and the string
        torque (scaled; >= 0), drawn afresh at each sample (white at the control rate: band-limited
        to its Nyquist frequency). A state feedback reads the bit's angle and speed with the
        angle's and the speed's levels. Needs ``sample_period``.
    noise_seed : int
        Seeds the noise (>= 0). Each trajectory's noise depends on the seed and on the trajectory
        itself (its parameters, law and start), never on the batch it runs in.
    encoder_resolution : float
        The top-drive encoder's angle step (rad, >= 0; angles are not scaled): each sample reads
        the absolute top-drive angle ``omega0 t + theta`` rounded to a whole number of steps
        (``2 pi / counts`` for an encoder of ``counts`` per revolution), before the noise. 0: an
        exact angle. The string torque is measured apart (motor current) and is not quantised.
        Needs ``sample_period``; the linear verdicts (:func:`~stickslip_ctrl.drive_loop.drive_loop`)
        leave it out (an error of at most half a step).

    Raises
    ------
    ArgumentError
        An empty range, a non-positive rate or power limit, a non-positive sample period, a
        negative lag, noise level or encoder resolution, a latency that is not a whole number of
        control periods (or longer than ``MAX_LATENCY_SAMPLES`` of them), a latency, noise or
        encoder without a sample period.
    ArgumentTypeError
        A range that is not a pair of numbers, noise that is not three numbers, a seed that is not
        an integer.
    """

    torque_range: tuple[float, float] | None = None
    rate_limit: float | None = None
    name: str = ""
    power_limit: float | None = None
    sample_period: float | None = None
    latency: float = 0.0
    torque_lag: float = 0.0
    noise: tuple[float, float, float] | None = None
    noise_seed: int = 0
    encoder_resolution: float = 0.0

    def __post_init__(self):
        object.__setattr__(self, "torque_range", checked_torque_range(self.torque_range))
        self._check_timing()
        if self.power_limit is not None:
            object.__setattr__(
                self, "power_limit", check_real("power_limit", self.power_limit, positive=True, allow_inf=True)
            )
        if self.rate_limit is not None:
            object.__setattr__(
                self, "rate_limit", check_real("rate_limit", self.rate_limit, positive=True, allow_inf=True)
            )
        if not isinstance(self.name, str):
            raise ArgumentTypeError(f"name must be a string, got {type(self.name).__name__}")
        if not self.name:
            object.__setattr__(self, "name", self._default_name())

    def _check_timing(self) -> None:
        from . import _kernel as K

        if self.sample_period is not None:
            object.__setattr__(self, "sample_period", check_real("sample_period", self.sample_period, positive=True))
        object.__setattr__(self, "latency", check_real("latency", self.latency, nonnegative=True))
        object.__setattr__(self, "torque_lag", check_real("torque_lag", self.torque_lag, nonnegative=True))
        object.__setattr__(self, "noise_seed", check_seed("noise_seed", self.noise_seed))
        if self.noise is not None:
            try:
                levels = tuple(self.noise)
            except TypeError:
                raise ArgumentTypeError(
                    f"noise must be None or (angle, speed, torque) levels, got {self.noise!r}"
                ) from None
            if len(levels) != 3:
                raise ArgumentTypeError(f"noise must be None or (angle, speed, torque) levels, got {self.noise!r}")
            names = ("noise[0] (angle)", "noise[1] (speed)", "noise[2] (torque)")
            levels = tuple(check_real(n, v, nonnegative=True) for n, v in zip(names, levels, strict=True))
            object.__setattr__(self, "noise", levels)
        object.__setattr__(
            self, "encoder_resolution", check_real("encoder_resolution", self.encoder_resolution, nonnegative=True)
        )
        if self.sample_period is None and (self.latency > 0.0 or self.noise is not None or self.encoder_resolution):
            raise ArgumentError(
                "latency, noise and the encoder act at the drive's samples: give a sample_period with them "
                f"(got latency={self.latency!r}, noise={self.noise!r}, encoder_resolution={self.encoder_resolution!r})"
            )
        if self.sample_period is not None:
            periods = self.latency / self.sample_period
            if abs(periods - round(periods)) > 1e-6 * max(1.0, periods) or round(periods) > K.MAX_LATENCY_SAMPLES:
                raise ArgumentError(
                    f"latency must be a whole number of control periods, at most {K.MAX_LATENCY_SAMPLES}: "
                    f"got {self.latency!r} = {periods:.6g} periods of {self.sample_period!r}"
                )

    @property
    def latency_samples(self) -> int:
        """The latency in control periods (0 for a continuous drive)."""
        return 0 if self.sample_period is None else round(self.latency / self.sample_period)

    @property
    def ideal(self) -> bool:
        """True when the drive runs the law exactly: in continuous time, without latency, lag or noise."""
        return self.sample_period is None and self.torque_lag == 0.0

    def _default_name(self) -> str:
        timing = self._timing_name()
        if self.unlimited:
            return "unlimited" + (f", {timing}" if timing else "")
        parts = [timing] if timing else []
        if self.torque_range is not None:
            parts.append(f"{self.torque_range[0]:.4g} <= R <= {self.torque_range[1]:.4g}")
        if self.rate_limit is not None and math.isfinite(self.rate_limit):
            parts.append(f"|dR/dt| <= {self.rate_limit:.4g}")
        if self.power_limit is not None and math.isfinite(self.power_limit):
            parts.append(f"|R omega| <= {self.power_limit:.4g}")
        return ", ".join(parts[1:] + parts[:1] if timing else parts) or "unlimited"

    def _timing_name(self) -> str:
        parts = []
        if self.sample_period is not None:
            parts.append(f"h = {self.sample_period:.4g}")
        if self.latency > 0.0:
            parts.append(f"latency {self.latency:.4g}")
        if self.torque_lag > 0.0:
            parts.append(f"lag {self.torque_lag:.4g}")
        if self.noise is not None:
            parts.append("noise ({:.3g}, {:.3g}, {:.3g})".format(*self.noise))
        if self.encoder_resolution > 0.0:
            parts.append(f"encoder {self.encoder_resolution:.3g} rad")
        return ", ".join(parts)

    @property
    def unlimited(self) -> bool:
        """True when neither the range nor the rate nor the power limits the torque."""
        no_range = self.torque_range is None or self.torque_range == (-math.inf, math.inf)
        no_power = self.power_limit is None or self.power_limit == math.inf
        return no_range and no_power and (self.rate_limit is None or self.rate_limit == math.inf)

    @classmethod
    def with_capacity(
        cls, params: DrillingParameters, capacity: float, *, rate_limit: float | None = None, name: str = ""
    ) -> TopDrive:
        """A top drive delivering ``0 <= R <= capacity * R0`` (``R0 = params.nominal_torque``).

        Parameters
        ----------
        params : DrillingParameters
            The scaled parameters that fix ``R0``.
        capacity : float
            The largest torque in units of ``R0`` (> 0; ``inf``: no upper bound).
        rate_limit : float, optional
            The scaled rate limit.
        name : str, optional
            A label (default ``"0 <= R <= {capacity} R0"``).

        Returns
        -------
        TopDrive
        """
        capacity = check_real("capacity", capacity, positive=True, allow_inf=True)
        label = name or (f"0 <= R <= {capacity:g} R0" if math.isfinite(capacity) else "R >= 0")
        return cls((0.0, capacity * params.nominal_torque), rate_limit, label)

    @classmethod
    def from_si(
        cls,
        system: PhysicalDrillingSystem,
        *,
        torque_range=None,
        rate_limit=None,
        name: str = "",
        power_limit=None,
        sample_period=None,
        latency=0.0,
        torque_lag=0.0,
        noise=None,
        noise_seed: int = 0,
        encoder_counts: int | None = None,
    ) -> TopDrive:
        """A top drive given in SI units for a rig, scaled by (16).

        Parameters
        ----------
        system : PhysicalDrillingSystem
            The rig (its torque scale ``C`` and time scale ``t* = sqrt(I1/C)``).
        torque_range : (float, float), optional
            ``(R_min, R_max)`` in N m.
        rate_limit : float, optional
            The bound on ``|dR/dt|`` in N m/s.
        name : str, optional
            A label.
        power_limit : float, optional
            The motor's power bound in W (``|R Omega| <= P``, ``Omega`` the top-drive speed in rad/s).
        sample_period, latency, torque_lag : float, optional
            The control period, the latency and the torque lag's time constant in s.
        noise : (float, float, float), optional
            The standard deviations of the noise on the top-drive angle in rad, its speed in rpm
            and the string torque in kN m.
        noise_seed : int
            Seeds the noise.
        encoder_counts : int, optional
            The top-drive encoder's counts per revolution (>= 1): the angle is read in steps of
            ``2 pi / encoder_counts`` rad. Default: an exact angle.

        Returns
        -------
        TopDrive

        Raises
        ------
        ArgumentTypeError
            ``system`` is not a :class:`~stickslip_ctrl.params.PhysicalDrillingSystem`, noise that
            is not three numbers.
        ArgumentError
            A value out of its range (named with its SI unit).
        """
        from ..params import PhysicalDrillingSystem

        if not isinstance(system, PhysicalDrillingSystem):
            raise ArgumentTypeError(f"system must be a PhysicalDrillingSystem, got {type(system).__name__}")
        scaled = None
        if torque_range is not None:
            low, high = checked_torque_range(torque_range, "torque_range (N m)")
            scaled = (low / system.C, high / system.C)
        rate = None
        if rate_limit is not None:
            rate = check_real("rate_limit (N m/s)", rate_limit, positive=True, allow_inf=True)
            rate = rate * system.time_scale / system.C
        power = None
        if power_limit is not None:  # R Omega = (R / C) (Omega t*) C / t*: scaled P = P t* / C
            power = check_real("power_limit (W)", power_limit, positive=True, allow_inf=True)
            power = power * system.time_scale / system.C
        seconds = {
            key: None if value is None else check_real(f"{key} (s)", value, nonnegative=True) / system.time_scale
            for key, value in (("sample_period", sample_period), ("latency", latency), ("torque_lag", torque_lag))
        }
        noise = None if noise is None else _scaled_noise(noise, system)
        resolution = 0.0
        if encoder_counts is not None:
            resolution = 2.0 * math.pi / check_count("encoder_counts (per revolution)", encoder_counts, minimum=1)
        return cls(
            scaled, rate, name, power, noise=noise, noise_seed=noise_seed, encoder_resolution=resolution, **seconds
        )


def _scaled_noise(noise, system) -> tuple[float, float, float]:
    """Noise levels in (rad, rpm, kN m) scaled by (16) (angles are not scaled)."""
    try:
        angle, rpm, knm = (float(v) for v in noise)
    except (TypeError, ValueError):
        raise ArgumentTypeError(f"noise must be (rad, rpm, kN m) standard deviations, got {noise!r}") from None
    return angle, rpm * RAD_PER_S_PER_RPM * system.time_scale, knm * 1e3 / system.C


def checked_torque_range(value, name: str = "torque_range"):
    """``value`` as ``None`` or a float pair ``(low, high)`` with ``low < high`` (infinite bounds allowed).

    Parameters
    ----------
    value : None or a pair of real numbers
    name : str
        How the argument is named in an error.

    Returns
    -------
    None or (float, float)

    Raises
    ------
    ArgumentTypeError
        Not a pair of real numbers.
    ArgumentError
        ``low >= high``.
    """
    if value is None:
        return None
    try:
        low, high = value
    except (TypeError, ValueError) as exc:
        raise ArgumentTypeError(f"{name} must be None or a pair (R_min, R_max), got {value!r}") from exc
    low = check_real(f"{name}[0] (R_min)", low, allow_inf=True)
    high = check_real(f"{name}[1] (R_max)", high, allow_inf=True)
    if not low < high:
        raise ArgumentError(f"{name} must have R_min < R_max, got {value!r}")
    return (low, high)


#: the top drive that applies any torque at any rate
UNLIMITED = TopDrive()
