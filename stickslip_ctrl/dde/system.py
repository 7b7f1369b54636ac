"""Linear time-invariant delay differential equations with discrete delays.

    x'(t) = A0 x(t) + sum_k A_k x(t - tau_k) + B u(t),     y(t) = C x(t)

Nothing here knows about drilling.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from ..errors import ArgumentError, ArgumentTypeError

__all__ = [
    "LinearDDE",
    "ComplexCoefficientError",
    "as_real_matrix",
    "observer_based_loop",
    "dynamic_feedback_loop",
    "same_system",
]


class ComplexCoefficientError(ArgumentTypeError):
    """A coefficient matrix was complex: the delay equations here are real (their roots come in conjugate pairs)."""


def as_real_matrix(value, name: str, shape: tuple[int | None, int | None] | None = None) -> np.ndarray:
    """Return ``value`` as a finite real 2-D float array, or raise ``ValueError`` naming ``name``.

    ``shape`` entries that are not ``None`` are required exactly.

    Parameters
    ----------
    value : array_like
    name : str
        The argument's name in an error.
    shape : tuple, optional
        The required shape (``None`` entries free).

    Returns
    -------
    ndarray

    Raises
    ------
    ArgumentError
        Not finite, not 2-D or of the wrong shape.
    ArgumentTypeError
        Not numeric.
    ComplexCoefficientError
        Complex entries.
    """
    if np.iscomplexobj(value) or (isinstance(value, (list, tuple)) and np.iscomplexobj(np.asarray(value))):
        raise ComplexCoefficientError(
            f"{name} must be real, got a complex matrix (cast it with .real if the imaginary part is only rounding)"
        )
    try:
        arr = np.array(value, dtype=float)
    except TypeError as exc:
        raise ArgumentTypeError(f"{name} must be a real matrix, got {value!r}") from exc
    except ValueError as exc:
        raise ArgumentError(f"{name} must be a real matrix, got {value!r}") from exc
    if arr.ndim != 2:
        raise ArgumentError(f"{name} must be 2-D, got an array of shape {arr.shape}")
    if shape is not None:
        for axis, want in enumerate(shape):
            if want is not None and arr.shape[axis] != want:
                raise ArgumentError(
                    f"{name} must have shape ({'?' if shape[0] is None else shape[0]}, "
                    f"{'?' if shape[1] is None else shape[1]}), got {arr.shape}"
                )
    if not np.all(np.isfinite(arr)):
        raise ArgumentError(f"{name} must be finite; it contains NaN or inf")
    arr.setflags(write=False)
    return arr


@dataclass(frozen=True, eq=False)
class LinearDDE:
    """``x' = A0 x + sum_k A_k x(t - tau_k) + B u``, ``y = C x``.

    Parameters
    ----------
    A0 : (d, d) array
        Coefficient of the present state.
    delays : sequence of (A_k, tau_k)
        Delayed terms, each a (d, d) matrix and a delay ``tau_k >= 0``.
    B : (d, m) array, optional
        Input matrix (needed by :meth:`with_state_feedback`).
    C : (p, d) array, optional
        Output matrix (needed by :meth:`observer_error`).

    Raises
    ------
    ArgumentError
        Non-square or inconsistent matrices, negative or non-finite delays.
    """

    A0: np.ndarray
    delays: tuple[tuple[np.ndarray, float], ...] = ()
    B: np.ndarray | None = None
    C: np.ndarray | None = None
    _cache: dict = field(default_factory=dict, init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        A0 = as_real_matrix(self.A0, "A0")
        d = A0.shape[0]
        if A0.shape != (d, d) or d == 0:
            raise ArgumentError(f"A0 must be a non-empty square matrix, got shape {A0.shape}")
        object.__setattr__(self, "A0", A0)
        try:
            terms = list(self.delays)
        except TypeError as exc:
            raise ArgumentError("delays must be a sequence of (A_k, tau_k) pairs") from exc
        checked = []
        for k, term in enumerate(terms):
            try:
                Ak, tau = term
            except (TypeError, ValueError) as exc:
                raise ArgumentError(f"delays[{k}] must be a pair (A_{k + 1}, tau_{k + 1}), got {term!r}") from exc
            Ak = as_real_matrix(Ak, f"delays[{k}] matrix", (d, d))
            if isinstance(tau, bool) or not np.isscalar(tau) or not np.isreal(tau):
                raise ArgumentError(f"delays[{k}] delay must be a real number, got {tau!r}")
            tau = float(tau)
            if not math.isfinite(tau) or tau < 0.0:
                raise ArgumentError(f"delays[{k}] delay must be finite and >= 0 (accepted range [0, inf)), got {tau!r}")
            checked.append((Ak, tau))
        object.__setattr__(self, "delays", tuple(checked))
        if self.B is not None:
            object.__setattr__(self, "B", as_real_matrix(self.B, "B", (d, None)))
        if self.C is not None:
            object.__setattr__(self, "C", as_real_matrix(self.C, "C", (None, d)))

    @property
    def dimension(self) -> int:
        """The state dimension ``d``."""
        return self.A0.shape[0]

    @property
    def max_delay(self) -> float:
        """The largest delay (0 for an ODE)."""
        return max((tau for _, tau in self.delays), default=0.0)

    def with_A0(self, A0) -> LinearDDE:
        """The same system with ``A0`` replaced (delays, ``B`` and ``C`` kept).

        Only the new ``A0`` is checked: the rest was checked when this system was built. An
        optimiser builds a closed loop per evaluation, so this is on its path.

        Raises
        ------
        ArgumentError
            ``A0`` not finite or not of this system's shape.
        """
        d = self.dimension
        new = object.__new__(LinearDDE)
        object.__setattr__(new, "A0", as_real_matrix(A0, "A0", (d, d)))
        object.__setattr__(new, "delays", self.delays)
        object.__setattr__(new, "B", self.B)
        object.__setattr__(new, "C", self.C)
        object.__setattr__(new, "_cache", {})
        if "delay_part" in self._cache:  # what depends on the delays alone carries over
            new._cache["delay_part"] = self._cache["delay_part"]
        return new

    def with_state_feedback(self, F) -> LinearDDE:
        """The closed loop under ``u = F x``: ``A0 -> A0 + B F``."""
        if self.B is None:
            raise ArgumentError("with_state_feedback needs an input matrix B; this LinearDDE has B=None")
        F = as_real_matrix(F, "F", (self.B.shape[1], self.dimension))
        return self.with_A0(self.A0 + self.B @ F)

    def observer_error(self, G) -> LinearDDE:
        """The Luenberger observer error dynamics with gain ``G``: ``A0 -> A0 - G C``."""
        if self.C is None:
            raise ArgumentError("observer_error needs an output matrix C; this LinearDDE has C=None")
        G = as_real_matrix(G, "G", (self.dimension, self.C.shape[0]))
        return self.with_A0(self.A0 - G @ self.C)

    def to_statespace(self, pade_order: int):
        """A ``control.StateSpace`` with every delay replaced by its Pade approximant
        (:func:`~stickslip_ctrl.dde.bridge.to_statespace`)."""
        from .bridge import to_statespace

        return to_statespace(self, pade_order)

    @classmethod
    def from_statespace(cls, ss, delays=()) -> LinearDDE:
        """A ``control.StateSpace`` with the delayed terms ``[(A_k, tau_k), ...]`` added
        (:func:`~stickslip_ctrl.dde.bridge.from_statespace`; a nonzero ``D`` is rejected)."""
        from .bridge import from_statespace

        return from_statespace(ss, delays)

    def characteristic_matrix(self, s: complex) -> np.ndarray:
        """``Delta(s) = s I - A0 - sum_k A_k exp(-s tau_k)``."""
        M = s * np.eye(self.dimension, dtype=complex) - self.A0
        for Ak, tau in self.delays:
            M = M - Ak * np.exp(-s * tau)
        return M

    def characteristic_matrix_derivative(self, s: complex) -> np.ndarray:
        """``Delta'(s) = I + sum_k tau_k A_k exp(-s tau_k)``."""
        M = np.eye(self.dimension, dtype=complex)
        for Ak, tau in self.delays:
            M = M + tau * Ak * np.exp(-s * tau)
        return M


def observer_based_loop(plant: LinearDDE, observer: LinearDDE, F, G) -> LinearDDE:
    """The closed loop of ``plant`` under observer-based feedback built on the model ``observer``.

    With ``u = F xhat`` and the observer ``xhat' = Ah0 xhat + sum_j Ah_j xhat(t - th_j) + Bh u
    + G (y - Ch xhat)`` fed by the plant's output ``y = C x``, the loop is returned in the
    coordinates ``[x; e]``, ``e = xhat - x`` (a constant similarity transform of ``[x; xhat]``, so
    the same spectrum):

    ``x' = (A0 + B F) x + B F e + sum_k A_k x(t - tau_k)``,
    ``e' = ((Ah0 - A0) + (Bh - B) F - G (Ch - C)) x + (Ah0 - G Ch + (Bh - B) F) e
    + sum_j Ah_j (x + e)(t - th_j) - sum_k A_k x(t - tau_k)``.

    The blocks are formed from the differences of the two models, so that they vanish exactly
    (not to rounding) where the models agree: near-multiple roots, which spectral designs
    produce, move by the p-th root of a perturbation.

    Where ``observer`` equals ``plant`` the matrices are block-triangular and the spectrum is that
    of ``A0 + B F`` together with that of ``A0 - G C`` (the separation principle); elsewhere it is
    not. A delay both share is one term.

    Parameters
    ----------
    plant, observer : LinearDDE
        Systems of one dimension with ``B`` and ``C``.
    F : array_like, shape (inputs, d)
        The feedback on the estimate.
    G : array_like, shape (d, outputs)
        The observer gain.

    Returns
    -------
    LinearDDE
        The loop in ``[x; e]``.

    Raises
    ------
    ArgumentError
        Systems without ``B`` or ``C``, of other dimensions, or gains of the wrong shape.
    """
    for name, sys in (("plant", plant), ("observer", observer)):
        if not isinstance(sys, LinearDDE) or sys.B is None or sys.C is None:
            raise ArgumentError(f"{name} must be a LinearDDE with an input matrix B and an output matrix C")
    d = plant.dimension
    if observer.dimension != d or observer.B.shape != plant.B.shape or observer.C.shape != plant.C.shape:
        raise ArgumentError(
            f"observer must have the plant's dimensions (d = {d}, B {plant.B.shape}, C {plant.C.shape})"
        )
    F = as_real_matrix(F, "F", (plant.B.shape[1], d))
    G = as_real_matrix(G, "G", (d, plant.C.shape[0]))
    BF = plant.B @ F
    mismatch = (observer.A0 - plant.A0) + (observer.B - plant.B) @ F - G @ (observer.C - plant.C)
    A0 = np.block([[plant.A0 + BF, BF], [mismatch, observer.A0 - G @ observer.C + (observer.B - plant.B) @ F]])
    terms: dict[float, np.ndarray] = {}
    for Ak, tau in plant.delays:
        term = terms.setdefault(tau, np.zeros((2 * d, 2 * d)))
        term[:d, :d] += Ak
        term[d:, :d] -= Ak
    for Ak, tau in observer.delays:
        term = terms.setdefault(tau, np.zeros((2 * d, 2 * d)))
        term[d:, :d] += Ak
        term[d:, d:] += Ak
    return LinearDDE(A0, [(Ak, tau) for tau, Ak in terms.items()])


def dynamic_feedback_loop(
    plant: LinearDDE, A_c, B_c, C_c, D_c, *, E_c=None, A_c_delayed=None, controller_delay: float = 0.0
) -> LinearDDE:
    """The closed loop of ``plant`` under a linear controller with its own states (and delay).

    Plant ``x' = A0 x + sum_k A_k x(t - tau_k) + B u``, ``y = C x``; controller
    ``x_c' = A_c x_c + A_c1 x_c(t - tau_c) + B_c y + E_c u``, ``u = C_c x_c + D_c y``. In the
    coordinates ``z = [x; x_c]``:

    ``z' = [[A0 + B D_c C, B C_c], [(B_c + E_c D_c) C, A_c + E_c C_c]] z
    + sum_k diag(A_k, 0) z(t - tau_k) + diag(0, A_c1) z(t - tau_c)``.

    A controller without states (``A_c`` of shape (0, 0)) is static output feedback,
    ``A0 -> A0 + B D_c C``. A delay the plant and the controller share is one term.

    Parameters
    ----------
    plant : LinearDDE
        A system with ``B`` and ``C``.
    A_c, B_c, C_c, D_c : array_like
        The controller's matrices.
    E_c : array_like, optional
        The controller's input from ``u``.
    A_c_delayed : array_like, optional
        The controller's delayed term.
    controller_delay : float
        Its delay ``tau_c``.

    Returns
    -------
    LinearDDE
        The loop in ``[x; x_c]``.

    Raises
    ------
    ArgumentError
        Matrices of inconsistent shapes, or a delayed term without a delay.
    """
    if not isinstance(plant, LinearDDE) or plant.B is None or plant.C is None:
        raise ArgumentError("plant must be a LinearDDE with an input matrix B and an output matrix C")
    d, (p, m) = plant.dimension, (plant.C.shape[0], plant.B.shape[1])
    A_c = np.zeros((0, 0)) if np.size(A_c) == 0 else as_real_matrix(A_c, "A_c")
    nc = A_c.shape[0]
    if A_c.shape != (nc, nc):
        raise ArgumentError(f"A_c must be square, got shape {A_c.shape}")
    B_c = np.zeros((0, p)) if nc == 0 else as_real_matrix(B_c, "B_c", (nc, p))
    C_c = np.zeros((m, 0)) if nc == 0 else as_real_matrix(C_c, "C_c", (m, nc))
    D_c = as_real_matrix(D_c, "D_c", (m, p))
    E_c = np.zeros((nc, m)) if E_c is None or nc == 0 else as_real_matrix(np.reshape(E_c, (nc, m)), "E_c", (nc, m))
    if nc == 0:
        return LinearDDE(plant.A0 + plant.B @ D_c @ plant.C, plant.delays)
    A0 = np.block([[plant.A0 + plant.B @ D_c @ plant.C, plant.B @ C_c], [(B_c + E_c @ D_c) @ plant.C, A_c + E_c @ C_c]])
    terms: dict[float, np.ndarray] = {}
    for Ak, tau in plant.delays:
        terms.setdefault(tau, np.zeros((d + nc, d + nc)))[:d, :d] += Ak
    if A_c_delayed is not None and np.any(np.asarray(A_c_delayed) != 0.0):
        terms.setdefault(float(controller_delay), np.zeros((d + nc, d + nc)))[d:, d:] += as_real_matrix(
            A_c_delayed, "A_c_delayed", (nc, nc)
        )
    return LinearDDE(A0, [(Ak, tau) for tau, Ak in terms.items()])


def same_system(a: LinearDDE, b: LinearDDE) -> bool:
    """Whether two delay systems hold exactly the same matrices and delays (``B`` and ``C`` included).

    Parameters
    ----------
    a, b : LinearDDE

    Returns
    -------
    bool
    """
    return (
        np.array_equal(a.A0, b.A0)
        and np.array_equal(a.B, b.B)
        and np.array_equal(a.C, b.C)
        and len(a.delays) == len(b.delays)
        and all(ta == tb and np.array_equal(Aa, Ab) for (Aa, ta), (Ab, tb) in zip(a.delays, b.delays, strict=True))
    )
