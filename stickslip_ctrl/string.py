"""A drill string built from pipe data: an ``N``-element torsional and axial chain and its modes.

The paper's model (1)-(3) lumps the string into one spring between two inertias (the top drive's
``I2`` and the bottom-hole assembly's ``I1``, the collars plus a third of the pipe) and, axially,
one spring between the hook and the bottom-hole mass ``M``. A real string has many modes: its
pipe is a bar whose own inertia and compliance are spread over kilometres. This module builds
the string from its sections (:class:`PipeSection`: length, diameters, material, optional
Kelvin-Voigt damping) and discretises it into ``N`` elements (:func:`string_chain`):

* torsionally, ``N + 1`` nodes from the top drive (node 0, the top drive's inertia plus half of
  the first element's) to the bit (node ``N``, the collars, lumped rigidly, plus half of the last
  element's), joined by the elements' springs ``G J / l`` (and dashpots ``t_d G J / l``);
* axially, ``N`` nodes below the hook (which moves at the prescribed rate of penetration, so its
  perturbation is zero), the bit's node holding the collars' mass, joined by ``E A / l``.

This is the lumped-mass finite-element string: its natural frequencies converge to the distributed
string's (the wave equation between the two end inertias) at the rate ``N^-2``. ``N = 1`` is by
definition the paper's lumped model with the rig's own lumping (``C, I1, I2, K, M`` of its
``[physical]`` table), so that a one-element run is today's model exactly.

:func:`string_modes` gives the undamped string's natural frequencies in rad/s (no controller, no
bit-rock interaction: torsionally free at both ends, the rigid-body rotation left out; axially
fixed at the hook). :class:`StringChain` also carries the chain in the simulator's scaled units
(:meth:`StringChain.scaled`), ratios to the rig's lumped ``I1, C, M, K`` and time scale ``t*``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import scipy.linalg

from ._checks import check_count, check_real
from .errors import ArgumentError, ArgumentTypeError
from .params import PhysicalDrillingSystem

__all__ = [
    "PipeSection",
    "DrillString",
    "StringChain",
    "ScaledString",
    "StringModes",
    "string_chain",
    "string_modes",
    "STEEL",
    "MAX_ELEMENTS",
]

#: handbook steel: shear modulus [Pa], Young's modulus [Pa], density [kg/m^3]
STEEL = (79.3e9, 206e9, 7850.0)

#: the most elements a chain may have (the simulator's state grows by four per element)
MAX_ELEMENTS = 200


@dataclass(frozen=True)
class PipeSection:
    """A length of pipe (or collars) of one cross-section and material, SI units.

    Parameters
    ----------
    length : float
        [m] (> 0).
    outer_diameter, inner_diameter : float
        [m] (``0 <= inner < outer``).
    shear_modulus, youngs_modulus, density : float
        [Pa], [Pa], [kg/m^3]; default steel (:data:`STEEL`).
    damping_time : float
        [s] (>= 0): the Kelvin-Voigt retardation time of the pipe with its mud: an element's
        dashpot is its stiffness times this time, so a mode of frequency ``w`` has the damping
        ratio ``w t_d / 2``.

    Raises
    ------
    ArgumentError
        A value out of its range, an inner diameter not below the outer.
    """

    length: float
    outer_diameter: float
    inner_diameter: float
    shear_modulus: float = STEEL[0]
    youngs_modulus: float = STEEL[1]
    density: float = STEEL[2]
    damping_time: float = 0.0

    def __post_init__(self) -> None:
        for name in ("length", "outer_diameter", "shear_modulus", "youngs_modulus", "density"):
            object.__setattr__(self, name, check_real(f"PipeSection.{name}", getattr(self, name), positive=True))
        for name in ("inner_diameter", "damping_time"):
            object.__setattr__(self, name, check_real(f"PipeSection.{name}", getattr(self, name), nonnegative=True))
        if not self.inner_diameter < self.outer_diameter:
            raise ArgumentError(
                f"PipeSection.inner_diameter = {self.inner_diameter} m must be below outer_diameter = "
                f"{self.outer_diameter} m"
            )

    @property
    def polar_moment(self) -> float:
        """``J = pi (D^4 - d^4) / 32`` [m^4]."""
        return math.pi * (self.outer_diameter**4 - self.inner_diameter**4) / 32.0

    @property
    def area(self) -> float:
        """``A = pi (D^2 - d^2) / 4`` [m^2]."""
        return math.pi * (self.outer_diameter**2 - self.inner_diameter**2) / 4.0

    @property
    def inertia(self) -> float:
        """The section's polar mass moment of inertia ``rho J L`` [kg m^2]."""
        return self.density * self.polar_moment * self.length

    @property
    def mass(self) -> float:
        """``rho A L`` [kg]."""
        return self.density * self.area * self.length

    @property
    def torsional_stiffness(self) -> float:
        """``G J / L`` [N m/rad] of the whole section."""
        return self.shear_modulus * self.polar_moment / self.length

    @property
    def axial_stiffness(self) -> float:
        """``E A / L`` [N/m] of the whole section."""
        return self.youngs_modulus * self.area / self.length


@dataclass(frozen=True)
class DrillString:
    """The pipe from the top drive down (elastic, discretised) and the collars (lumped rigidly at the bit).

    Parameters
    ----------
    pipe : tuple of PipeSection
        From the top down (at least one).
    collars : PipeSection
        The bottom-hole assembly: far stiffer than the pipe, so taken as one rigid body at the bit.

    Raises
    ------
    ArgumentTypeError
        Sections that are not :class:`PipeSection`.
    """

    pipe: tuple[PipeSection, ...]
    collars: PipeSection

    def __post_init__(self) -> None:
        pipe = tuple(self.pipe) if isinstance(self.pipe, (list, tuple)) else (self.pipe,)
        if not pipe or not all(isinstance(s, PipeSection) for s in pipe):
            raise ArgumentTypeError("DrillString.pipe must be one or more PipeSection (top first)")
        if not isinstance(self.collars, PipeSection):
            raise ArgumentTypeError(f"DrillString.collars must be a PipeSection, got {type(self.collars).__name__}")
        object.__setattr__(self, "pipe", pipe)

    @property
    def length(self) -> float:
        """The pipe's length [m] (the collars not included)."""
        return sum(s.length for s in self.pipe)

    def lumped(self) -> dict[str, float]:
        """The paper's lumping of this string: ``C, K`` (the pipe's series stiffnesses) and ``I1, M``
        (the collars plus a third of the pipe's inertia and mass), SI."""
        return {
            "C": 1.0 / sum(1.0 / s.torsional_stiffness for s in self.pipe),
            "K": 1.0 / sum(1.0 / s.axial_stiffness for s in self.pipe),
            "I1": self.collars.inertia + sum(s.inertia for s in self.pipe) / 3.0,
            "M": self.collars.mass + sum(s.mass for s in self.pipe) / 3.0,
        }

    def elements(self, n: int) -> list[tuple[PipeSection, int]]:
        """Each pipe section with its share of ``n`` elements (by length, at least one each)."""
        n = check_count("elements", n, minimum=len(self.pipe), maximum=MAX_ELEMENTS)
        lengths = np.array([s.length for s in self.pipe])
        share = n * lengths / lengths.sum()
        counts = np.maximum(np.floor(share).astype(int), 1)
        while counts.sum() < n:  # largest remainder first
            counts[np.argmax(share - counts)] += 1
        while counts.sum() > n:
            counts[np.argmax(np.where(counts > 1, counts - share, -np.inf))] -= 1
        return list(zip(self.pipe, counts.tolist(), strict=True))


@dataclass(frozen=True)
class ScaledString:
    """A chain in the simulator's scaled units: ratios to the lumped model's ``I1, C, M, K`` and ``t*``.

    Attributes
    ----------
    elements : int
    top_inertia : float
        The pipe's inertia at the top node over ``I1`` (added to ``rho``; 0 for ``N = 1``).
    inertia : numpy.ndarray
        ``(N,)``: the nodes below the top (the bit's last) over ``I1``.
    stiffness, damping : numpy.ndarray
        ``(N,)``: each element's ``G J / l`` over ``C`` and its dashpot over ``C t*``.
    mass : numpy.ndarray
        ``(N,)``: the axial nodes below the hook over ``M``.
    axial_stiffness, axial_damping : numpy.ndarray
        ``(N,)``: each element's ``E A / l`` over ``K`` and its dashpot over ``M / t*``.
    """

    elements: int
    top_inertia: float
    inertia: np.ndarray
    stiffness: np.ndarray
    damping: np.ndarray
    mass: np.ndarray
    axial_stiffness: np.ndarray
    axial_damping: np.ndarray

    @property
    def arrays(self) -> tuple[np.ndarray, ...]:
        """The six arrays in field order (the order of the simulator's ``S_*`` blocks)."""
        return (self.inertia, self.stiffness, self.damping, self.mass, self.axial_stiffness, self.axial_damping)

    def torsional_matrices(self, rho: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """``(inertias, damping, stiffness)`` of the free torsional chain on its ``N + 1`` nodes
        (the top drive's first, its inertia ``rho`` plus the pipe's share), scaled.

        Parameters
        ----------
        rho : float
            The top drive's inertia over ``I1`` (:attr:`~stickslip_ctrl.params.DrillingParameters.rho`).

        Returns
        -------
        (numpy.ndarray, numpy.ndarray, numpy.ndarray)
            The ``(N + 1,)`` inertias and the tridiagonal ``(N + 1, N + 1)`` matrices.
        """
        inertias = np.concatenate([[rho + self.top_inertia], self.inertia])
        return inertias, _chain_matrix(self.damping, False), _chain_matrix(self.stiffness, False)

    def compliance_fractions(self) -> tuple[np.ndarray, np.ndarray]:
        """Where each node below the top lies along the torsional and axial compliance, from 0 at
        the top (hook) to 1 at the bit: the shape of a static twist (stretch) of the chain."""
        tor = np.cumsum(1.0 / self.stiffness)
        ax = np.cumsum(1.0 / self.axial_stiffness)
        return tor / tor[-1], ax / ax[-1]


@dataclass(frozen=True)
class StringChain:
    """An ``N``-element string (module docstring), SI, with the lumped system it is scaled by.

    Attributes
    ----------
    elements : int
    inertia : numpy.ndarray
        ``(N + 1,)`` torsional nodes' inertias [kg m^2], the top drive's first, the bit's last.
    stiffness, damping : numpy.ndarray
        ``(N,)`` the elements' ``G J / l`` [N m/rad] and dashpots [N m s/rad], top first.
    mass : numpy.ndarray
        ``(N,)`` axial nodes' masses below the hook [kg], the bit's last.
    axial_stiffness, axial_damping : numpy.ndarray
        ``(N,)`` ``E A / l`` [N/m] and dashpots [N s/m].
    physical : PhysicalDrillingSystem
        The lumped system of the rig (its ``I2`` the top drive's, its ``D`` on the bit).
    """

    elements: int
    inertia: np.ndarray
    stiffness: np.ndarray
    damping: np.ndarray
    mass: np.ndarray
    axial_stiffness: np.ndarray
    axial_damping: np.ndarray
    physical: PhysicalDrillingSystem

    def scaled(self) -> ScaledString:
        """The chain in the simulator's units (:class:`ScaledString`)."""
        p = self.physical
        t_star = p.time_scale
        return ScaledString(
            elements=self.elements,
            top_inertia=(self.inertia[0] - p.I2) / p.I1,
            inertia=self.inertia[1:] / p.I1,
            stiffness=self.stiffness / p.C,
            damping=self.damping / (p.C * t_star),
            mass=self.mass / p.M,
            axial_stiffness=self.axial_stiffness / p.K,
            axial_damping=self.axial_damping * t_star / p.M,
        )

    def matrices(self, kind: str = "torsional") -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """``(mass, damping, stiffness)`` matrices of the free chain, SI.

        Parameters
        ----------
        kind : {"torsional", "axial"}
            ``"torsional"`` on the ``N + 1`` nodes (free at both ends), ``"axial"`` on the ``N``
            nodes below the fixed hook.

        Returns
        -------
        (numpy.ndarray, numpy.ndarray, numpy.ndarray)

        Raises
        ------
        ArgumentError
            An unknown kind.
        """
        if kind == "torsional":
            masses, springs, dashpots, fixed_top = self.inertia, self.stiffness, self.damping, False
        elif kind == "axial":
            masses, springs, dashpots, fixed_top = self.mass, self.axial_stiffness, self.axial_damping, True
        else:
            raise ArgumentError(f"kind must be 'torsional' or 'axial', got {kind!r}")
        return np.diag(masses), _chain_matrix(dashpots, fixed_top), _chain_matrix(springs, fixed_top)


def _chain_matrix(values: np.ndarray, fixed_top: bool) -> np.ndarray:
    """The tridiagonal matrix of springs ``values`` in series (the top node dropped when it is fixed)."""
    n = values.size + 1
    matrix = np.zeros((n, n))
    for e, k in enumerate(values):
        matrix[e : e + 2, e : e + 2] += k * np.array([[1.0, -1.0], [-1.0, 1.0]])
    return matrix[1:, 1:] if fixed_top else matrix


def string_chain(rig, elements: int) -> StringChain:
    """The rig's string as an ``elements``-element chain (module docstring).

    Parameters
    ----------
    rig : Rig
        A rig with a ``[physical]`` table and, for ``elements > 1``, a ``[string]`` table.
    elements : int
        ``N`` in ``[1, MAX_ELEMENTS]`` (and at least one per pipe section); 1 is the rig's lumped model.

    Returns
    -------
    StringChain

    Raises
    ------
    ArgumentError
        A rig without the tables it needs, or a bad count.
    """
    physical = getattr(rig, "physical", None)
    if not isinstance(physical, PhysicalDrillingSystem):
        raise ArgumentError("string_chain needs a rig with a [physical] table (its lumped system scales the chain)")
    n = check_count("elements", elements, maximum=MAX_ELEMENTS)
    if n == 1:
        one = np.ones(1)
        return StringChain(
            1, np.array([physical.I2, physical.I1]), physical.C * one, 0.0 * one, physical.M * one,
            physical.K * one, 0.0 * one, physical,
        )  # fmt: skip
    string = getattr(rig, "string", None)
    if string is None:
        raise ArgumentError(f"{getattr(rig, 'name', 'the rig')} has no [string] table: only elements = 1 is defined")
    return _element_chain(string, n, physical)


def _element_chain(string: DrillString, n: int, physical: PhysicalDrillingSystem) -> StringChain:
    inertia, mass = np.zeros(n + 1), np.zeros(n + 1)
    stiffness, damping, axial, axial_damping = (np.zeros(n) for _ in range(4))
    e = 0
    for section, count in string.elements(n):
        for _ in range(count):
            inertia[e : e + 2] += section.inertia / count / 2.0
            mass[e : e + 2] += section.mass / count / 2.0
            stiffness[e] = section.torsional_stiffness * count
            axial[e] = section.axial_stiffness * count
            damping[e], axial_damping[e] = section.damping_time * stiffness[e], section.damping_time * axial[e]
            e += 1
    inertia[0] += physical.I2
    inertia[-1] += string.collars.inertia
    mass[-1] += string.collars.mass
    return StringChain(n, inertia, stiffness, damping, mass[1:], axial, axial_damping, physical)


@dataclass(frozen=True)
class StringModes:
    """Natural frequencies of the undamped string (:func:`string_modes`).

    Attributes
    ----------
    torsional : numpy.ndarray
        [rad/s], ascending, the rigid-body rotation left out (``N`` of them).
    axial : numpy.ndarray
        [rad/s], ascending (``N`` of them).
    torsional_shapes, axial_shapes : numpy.ndarray
        The mode shapes as columns, on the nodes (top first), each scaled to a largest entry of 1.
    """

    torsional: np.ndarray
    axial: np.ndarray
    torsional_shapes: np.ndarray
    axial_shapes: np.ndarray


def string_modes(rig, elements: int) -> StringModes:
    """The natural frequencies and mode shapes of the rig's ``elements``-element string.

    Parameters
    ----------
    rig : Rig
    elements : int

    Returns
    -------
    StringModes

    Examples
    --------
    >>> from stickslip_ctrl.rig import example_rig
    >>> from stickslip_ctrl.string import string_modes
    >>> modes = string_modes(example_rig(), 40)
    >>> [round(float(w), 3) for w in modes.torsional[:3]]
    [1.101, 3.764, 6.895]
    """
    chain = string_chain(rig, elements)
    shapes = []
    frequencies = []
    for kind, drop in (("torsional", 1), ("axial", 0)):
        mass, _, stiffness = chain.matrices(kind)
        values, vectors = scipy.linalg.eigh(stiffness, mass)
        values, vectors = values[drop:], vectors[:, drop:]
        frequencies.append(np.sqrt(np.maximum(values, 0.0)))
        shapes.append(vectors / np.abs(vectors).max(axis=0))
    return StringModes(frequencies[0], frequencies[1], shapes[0], shapes[1])
