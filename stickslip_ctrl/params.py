"""Parameters of the coupled axial-torsional drill-string model.

Two descriptions of one drilling system:

* :class:`DrillingParameters` -- the scaled, dimensionless parameters of the
  perturbation model (12)-(17) of Besselink et al. (IEEE TCST 2016). Everything
  in the package works with these.
* :class:`PhysicalDrillingSystem` -- the SI quantities of the lumped model (1)-(8);
  :meth:`PhysicalDrillingSystem.scaled` maps them onto :class:`DrillingParameters`
  through the scaling (16)-(17).

:func:`besselink2016` returns the package's default parameter set, a
reconstruction of the paper's lost Table I (see its docstring).
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

from ._checks import check_count, check_real
from .errors import ArgumentError, ArgumentTypeError

__all__ = ["DrillingParameters", "PhysicalDrillingSystem", "besselink2016"]


#: the most blades (or cutter rows) ``n`` of a drag bit the model accepts: bits have a handful to a
#: few dozen; far more makes the delay (15) ``2 pi/(n omega)`` shorter than any step resolves
MAX_BLADES = 1000


#: the range every nonzero scaled parameter of :class:`DrillingParameters` must lie in
SCALED_RANGE = (1e-6, 1e6)


class _Validated:
    """Mixin: validation rules per field and a validated :meth:`replace`."""

    _POSITIVE: tuple[str, ...] = ()
    _NONNEGATIVE: tuple[str, ...] = ()
    _COUNTS: tuple[str, ...] = ()
    #: the unit of each field, named in its error message (SI classes)
    _UNITS: dict[str, str] = {}
    #: ``(low, high)`` that every nonzero real field must lie in, or None
    _RANGE: tuple[float, float] | None = None

    def __post_init__(self) -> None:
        owner = type(self).__name__
        for f in dataclasses.fields(self):
            value = getattr(self, f.name)
            unit = self._UNITS.get(f.name)
            label = f"{owner}.{f.name}" + (f" [{unit}]" if unit else "")
            if f.name in self._COUNTS:
                checked = check_count(label, value, maximum=MAX_BLADES)
            else:
                checked = check_real(
                    label, value, positive=f.name in self._POSITIVE, nonnegative=f.name in self._NONNEGATIVE
                )
                if self._RANGE is not None and checked != 0.0 and not self._RANGE[0] <= abs(checked) <= self._RANGE[1]:
                    low, high = self._RANGE
                    raise ArgumentError(
                        f"{label} must lie in [{low:g}, {high:g}] (or be 0 where 0 is allowed): a scaled parameter "
                        f"outside it leaves the model's numerically meaningful range, got {checked!r}"
                    )
            object.__setattr__(self, f.name, checked)

    def replace(self, **changes):
        """Return a validated copy with ``changes`` applied; unknown names raise ``TypeError``."""
        names = {f.name for f in dataclasses.fields(self)}
        unknown = sorted(set(changes) - names)
        if unknown:
            raise ArgumentTypeError(
                f"{type(self).__name__}.replace() got unknown field(s) {unknown}; valid fields are {sorted(names)}"
            )
        return dataclasses.replace(self, **changes)

    def as_dict(self) -> dict:
        """The fields as a plain ``dict`` (for JSON output)."""
        return dataclasses.asdict(self)


@dataclass(frozen=True)
class DrillingParameters(_Validated):
    """Scaled parameters of the perturbation model (12)-(15), defined in (16)-(17).

    Attributes
    ----------
    n : int
        Number of blades of the drag bit (> 0).
    psi : float
        Drill-string/bit-rock parameter psi of (16) (> 0), typically O(1e2-1e3).
    eta : float
        Scaled axial stiffness eta of (16) (> 0), typically O(10).
    gamma : float
        Scaled axial damping gamma of (16) (>= 0).
    lam : float
        Bluntness lambda of (17) (> 0; zero would be a perfectly sharp bit).
    beta : float
        Bit design parameter beta = zeta mu xi of (17) (>= 0).
    rho : float
        Inertia ratio I2/I1 of (17) (> 0).
    omega0 : float
        Nominal angular speed in scaled time (> 0).
    v0 : float
        Nominal axial speed in scaled units (> 0).
    """

    n: int
    psi: float
    eta: float
    gamma: float
    lam: float
    beta: float
    rho: float
    omega0: float
    v0: float

    _POSITIVE = ("psi", "eta", "lam", "rho", "omega0", "v0")
    _NONNEGATIVE = ("gamma", "beta")
    _COUNTS = ("n",)
    #: a scaled parameter of a drill string is a ratio of like quantities: the defaults lie in
    #: [0.05, 365] and a steel string's in [0.005, 1e4]; the averaging and the simulator keep
    #: their precision well inside this range (overflow and underflow lie outside it)
    _RANGE = SCALED_RANGE

    @property
    def tau_n0(self) -> float:
        """Nominal delay ``2 pi/(n omega0)``: the time between two blades at nominal speed (15)."""
        return 2.0 * math.pi / (self.n * self.omega0)

    @property
    def nominal_torque(self) -> float:
        """Scaled nominal torque on bit ``R0 = n (v0 tau_n0 + beta lam)``: (8) over the torque scale ``C``
        (``n`` blades cutting the nominal depth ``v0 tau_n0`` with full wearflat contact ``g = 1``).
        The top-drive torque of the simulation is ``R0 + torque``; a torque range is in these units."""
        return self.n * (self.v0 * self.tau_n0 + self.beta * self.lam)

    @property
    def sqrt_npsi(self) -> float:
        """``sqrt(n psi)``: the ratio of the fast axial to the slow torsional time scale (19)."""
        return math.sqrt(self.n * self.psi)

    @property
    def eta_bar(self) -> float:
        """Fast-time stiffness ``eta/sqrt(n psi)`` of (19)."""
        return self.eta / self.sqrt_npsi

    @property
    def gamma_bar(self) -> float:
        """Fast-time damping ``gamma/sqrt(n psi)`` of (19)."""
        return self.gamma / self.sqrt_npsi

    @property
    def v0_bar(self) -> float:
        """Fast-time axial speed ``v0/sqrt(n psi)`` of (19)-(20)."""
        return self.v0 / self.sqrt_npsi

    @property
    def tau_n0_bar(self) -> float:
        """Fast-time nominal delay ``tau_n0 sqrt(n psi)`` of (19)-(20)."""
        return self.tau_n0 * self.sqrt_npsi


@dataclass(frozen=True)
class PhysicalDrillingSystem(_Validated):
    """SI description of the lumped drill-string model (1)-(8).

    Attributes
    ----------
    M : bottom-hole mass [kg];  D : axial viscous damping [N s/m];  K : axial stiffness [N/m];
    C : torsional stiffness [N m/rad];  I1 : bottom inertia [kg m^2];  I2 : top-drive inertia [kg m^2];
    n : number of blades;  a : bit radius [m];  eps : intrinsic specific energy [Pa];
    zeta : cutting-face orientation [-];  sigma : contact stress [Pa];  l : wearflat length [m];
    mu : friction coefficient [-];  xi : wearflat distribution parameter [-];
    V0 : nominal rate of penetration [m/s];  Omega0 : nominal rotary speed [rad/s].
    """

    M: float
    D: float
    K: float
    C: float
    I1: float
    I2: float
    n: int
    a: float
    eps: float
    zeta: float
    sigma: float
    l: float  # noqa: E741 - the paper's symbol for the wearflat length
    mu: float
    xi: float
    V0: float
    Omega0: float

    _POSITIVE = ("M", "K", "C", "I1", "I2", "a", "eps", "zeta", "sigma", "l", "V0", "Omega0")
    _NONNEGATIVE = ("D", "mu", "xi")
    _COUNTS = ("n",)
    _UNITS = {
        "M": "kg",
        "D": "N s/m",
        "K": "N/m",
        "C": "N m/rad",
        "I1": "kg m^2",
        "I2": "kg m^2",
        "a": "m",
        "eps": "Pa",
        "zeta": "-",
        "sigma": "Pa",
        "l": "m",
        "mu": "-",
        "xi": "-",
        "V0": "m/s",
        "Omega0": "rad/s",
    }

    @property
    def time_scale(self) -> float:
        """``t* = sqrt(I1/C)`` [s]."""
        return math.sqrt(self.I1 / self.C)

    @property
    def length_scale(self) -> float:
        """``L* = 2 C/(eps a^2)`` [m]."""
        return 2.0 * self.C / (self.eps * self.a**2)

    @property
    def nominal_delay(self) -> float:
        """``t_n0 = 2 pi/(n Omega0)`` [s], the time between two blades at nominal speed."""
        return 2.0 * math.pi / (self.n * self.Omega0)

    @property
    def nominal_depth_of_cut(self) -> float:
        """``d0 = V0 t_n0`` [m] of (8)."""
        return self.V0 * 2.0 * math.pi / (self.n * self.Omega0)

    @property
    def nominal_torque(self) -> float:
        """``R0 = n a^2 eps d0/2 + n a^2 xi mu l sigma/2`` [N m], from (8)."""
        half_na2 = 0.5 * self.n * self.a**2
        return half_na2 * self.eps * self.nominal_depth_of_cut + half_na2 * self.xi * self.mu * self.l * self.sigma

    #: the SI fields each scaled parameter of (16)-(17) is computed from
    SCALED_FROM = {
        "n": ("n",),
        "psi": ("zeta", "eps", "a", "I1", "M", "C"),
        "eta": ("K", "I1", "M", "C"),
        "gamma": ("D", "M", "I1", "C"),
        "lam": ("a", "l", "sigma", "zeta", "C"),
        "beta": ("zeta", "mu", "xi"),
        "rho": ("I2", "I1"),
        "omega0": ("Omega0", "I1", "C"),
        "v0": ("V0", "I1", "C", "zeta", "eps", "a"),
    }

    def scaled(self) -> DrillingParameters:
        """The dimensionless parameters (16)-(17) of this system.

        Returns
        -------
        DrillingParameters

        Raises
        ------
        ArgumentError
            A scaled parameter out of its range or not finite (SI values far outside a drill
            string's): the message names the SI fields it comes from, with their values and units.
        """
        try:
            return self._scaled()
        except ArithmeticError as exc:
            raise ArgumentError(f"the SI values overflow in the scaling (16)-(17): {exc}") from None
        except ValueError as exc:
            field = next((name for name in self.SCALED_FROM if f"DrillingParameters.{name} " in str(exc)), None)
            if field is None:
                raise
            sources = ", ".join(
                f"{k} = {getattr(self, k):.6g} [{self._UNITS.get(k, '-')}]" for k in self.SCALED_FROM[field]
            )
            raise ArgumentError(f"{exc}; the scaled {field} comes from {sources}: check those values") from None

    def _scaled(self) -> DrillingParameters:
        t_star = self.time_scale
        return DrillingParameters(
            n=self.n,
            psi=self.zeta * self.eps * self.a * self.I1 / (self.M * self.C),
            eta=math.sqrt(self.K * self.I1 / (self.M * self.C)),
            gamma=self.D / self.M * t_star,
            lam=self.a**2 * self.l * self.sigma / (2.0 * self.zeta * self.C),
            beta=self.zeta * self.mu * self.xi,
            rho=self.I2 / self.I1,
            omega0=self.Omega0 * t_star,
            v0=self.V0 * t_star / self.length_scale,
        )


def split_physical(target):
    """``(target scaled by (16)-(17), the SI system)`` for a :class:`PhysicalDrillingSystem`; any
    other target (scaled parameters, a model) as it is, with ``None``. What every function that
    accepts an SI system does first."""
    if isinstance(target, PhysicalDrillingSystem):
        return target.scaled(), target
    return target, None


def besselink2016() -> DrillingParameters:
    """The package's default scaled parameter set: a *reconstruction* of Table I of the paper.

    The paper's Table I did not survive in any copy available to us. The values
    here are reconstructed from the paper's own numbers, as follows: the torsional design model
    (32)-(34) depends only on ``c``, ``rho`` and ``tau_n0``, and the three spectral
    abscissae the paper reports pin them at ``rho = 10``, ``n omega0 = 24`` and
    ``c = -2.625``. The axial parameters reproduce the fast-time values of
    Figs. 5-6: ``psi`` is chosen so that ``tau_n0_bar = 10``,
    ``eta = sqrt(0.1 n psi)`` (``eta_bar**2 = 0.1``) and
    ``gamma = 0.05 sqrt(n psi)`` (``gamma_bar = 0.05``); these three are
    computed from their defining relations rather than rounded. ``v0 = 5.408``
    makes ``c = n v0 (beta A - 1)/omega0`` equal -2.625 with the slope ``A``
    that the averaging analysis gives; ``beta = 0.6`` (drag bits have beta < 1),
    ``lam = 7`` (large enough that the axial stick never saturates ``g``).

    Returns
    -------
    DrillingParameters
        The scaled parameters of (16)-(17): ``n = 4`` blades, ``omega0 = 6``, ``v0 = 5.408``,
        ``rho = 10`` and the axial parameters above.

    Examples
    --------
    >>> import math
    >>> from stickslip_ctrl import besselink2016
    >>> p = besselink2016()
    >>> p.n * p.omega0, p.rho, round(p.tau_n0_bar, 12), round(p.eta_bar ** 2, 12)
    (24.0, 10.0, 10.0, 0.1)
    """
    n, omega0 = 4, 6.0
    tau_n0 = 2.0 * math.pi / (n * omega0)
    n_psi = (10.0 / tau_n0) ** 2  # tau_n0_bar = tau_n0 sqrt(n psi) = 10
    return DrillingParameters(
        n=n,
        psi=n_psi / n,  # 364.756...
        eta=math.sqrt(0.1 * n_psi),  # 12.079...
        gamma=0.05 * math.sqrt(n_psi),  # 1.9099...
        lam=7.0,
        beta=0.6,
        rho=10.0,
        omega0=omega0,
        v0=5.408,
    )
