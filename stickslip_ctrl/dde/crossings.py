"""Tau-decomposition for scalar quasi-polynomials ``P(s; tau) = q(s) + p(s) exp(-s tau)``.

Stability of a retarded equation with one delay changes only when a root crosses the
imaginary axis. At ``s = i w`` the crossing condition ``|q(i w)| = |p(i w)|`` is a polynomial
equation in ``w``; each positive solution gives the delays ``tau_k = tau_0 + 2 pi k/w`` at
which ``exp(-i w tau) = -q(i w)/p(i w)``, and the crossing direction ``sign Re ds/dtau``
(Cooke & van den Driessche; Michiels & Niculescu, *Stability and Stabilization of Time-Delay
Systems*, ch. 1). Counting unstable roots at ``tau = 0`` and adding two per destabilising
crossing gives the stability intervals.
Generic: nothing here knows about drilling.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..errors import ArgumentError

__all__ = ["Crossing", "DelayCrossings", "delay_crossings"]


@dataclass(frozen=True)
class Crossing:
    """A pair of roots ``s = +-i omega`` on the imaginary axis at delay ``tau``.

    ``direction`` is +1 when the pair moves into the right half-plane as ``tau`` grows,
    -1 when it moves out of it.

    Attributes
    ----------
    tau : float
        The delay of the crossing.
    omega : float
        The crossing frequency (> 0).
    direction : int
        +1 (into the right half-plane) or -1.
    """

    tau: float
    omega: float
    direction: int


def _poly(coeffs, name: str) -> np.ndarray:
    arr = np.atleast_1d(np.asarray(coeffs, dtype=complex))
    if arr.ndim != 1 or arr.size == 0 or not np.all(np.isfinite(arr)):
        raise ArgumentError(f"{name} must be a non-empty 1-D sequence of finite coefficients (highest power first)")
    return np.trim_zeros(arr, "f") if np.any(arr) else np.array([0j])


@dataclass(frozen=True)
class DelayCrossings:
    """Imaginary-axis crossings of ``q(s) + p(s) exp(-s tau)`` for a real-coefficient pair.

    Attributes
    ----------
    q, p : coefficient arrays, highest power first (``deg q > deg p``: retarded type).
    frequencies : the crossing frequencies ``omega > 0``.
    unstable_at_zero : roots with ``Re s > 0`` for ``tau -> 0+``.
    """

    q: np.ndarray
    p: np.ndarray
    frequencies: np.ndarray
    unstable_at_zero: int

    def _phase_delay(self, omega: float) -> float:
        """The smallest ``tau >= 0`` with ``exp(-i omega tau) = -q(i omega)/p(i omega)``."""
        z = -np.polyval(self.q, 1j * omega) / np.polyval(self.p, 1j * omega)
        return (-math.atan2(z.imag, z.real)) % (2.0 * math.pi) / omega

    def _direction(self, omega: float, tau: float) -> int:
        s = 1j * omega
        e = np.exp(-s * tau)
        p_s = np.polyval(self.p, s)
        dP_ds = np.polyval(np.polyder(self.q), s) + (np.polyval(np.polyder(self.p), s) - tau * p_s) * e
        ds_dtau = s * p_s * e / dP_ds
        return 1 if ds_dtau.real > 0 else -1

    def first_crossing(self) -> Crossing | None:
        """The crossing with the smallest positive delay (``None`` when the roots never cross)."""
        if self.frequencies.size == 0:
            return None
        firsts = []
        for omega in self.frequencies:
            tau = self._phase_delay(omega)
            if tau <= 1e-12 * 2.0 * math.pi / omega:
                tau += 2.0 * math.pi / omega
            firsts.append((tau, omega))
        tau, omega = min(firsts)
        return Crossing(float(tau), float(omega), self._direction(omega, tau))

    def crossings(self, tau_max: float) -> list[Crossing]:
        """Every crossing with ``0 < tau <= tau_max``, by increasing delay."""
        if not (math.isfinite(tau_max) and tau_max > 0):
            raise ArgumentError(f"tau_max must be finite and > 0, got {tau_max!r}")
        found = []
        for omega in self.frequencies:
            period = 2.0 * math.pi / omega
            tau = self._phase_delay(omega)
            if tau <= 1e-12 * period:
                tau += period  # tau = 0 is the delay-free system itself, counted in unstable_at_zero
            while tau <= tau_max:
                found.append(Crossing(float(tau), float(omega), self._direction(omega, tau)))
                tau += period
        return sorted(found, key=lambda c: c.tau)

    def unstable_count(self, tau: float) -> int:
        """Roots in the open right half-plane at delay ``tau`` (not on a crossing)."""
        count = self.unstable_at_zero
        for crossing in self.crossings(tau) if tau > 0 else []:
            count += 2 * crossing.direction
        return count

    def stable_intervals(self, tau_max: float) -> list[tuple[float, float]]:
        """The delay intervals in ``[0, tau_max]`` with every root in the left half-plane."""
        intervals, count, start = [], self.unstable_at_zero, 0.0
        for crossing in self.crossings(tau_max):
            new = count + 2 * crossing.direction
            if count == 0 and new > 0:
                intervals.append((start, crossing.tau))
            elif count > 0 and new == 0:
                start = crossing.tau
            count = new
        if count == 0:
            intervals.append((start, float(tau_max)))
        return intervals


def delay_crossings(q, p) -> DelayCrossings:
    """The crossing structure of ``q(s) + p(s) exp(-s tau)``; coefficients highest power first.

    The root count at ``tau = 0+`` treats roots of ``q + p`` on the imaginary axis by the
    direction in which they leave it as ``tau`` grows from zero.

    Parameters
    ----------
    q, p : sequence of float
        Polynomial coefficients, highest power first (``deg p < deg q``).

    Returns
    -------
    DelayCrossings
        The crossing frequencies, the crossings up to any delay, and the count at ``tau = 0+``.

    Raises
    ------
    ArgumentError
        Complex coefficients, ``deg q <= deg p``, ``p = 0``, or ``q(0) + p(0) = 0``.
    """
    q, p = _poly(q, "q"), _poly(p, "p")
    if np.any(np.abs(q.imag) > 0) or np.any(np.abs(p.imag) > 0):
        raise ArgumentError("q and p must have real coefficients")
    if len(q) <= len(p):
        raise ArgumentError("deg q must exceed deg p (retarded type)")
    if not np.any(p):
        raise ArgumentError("p must not be the zero polynomial (no delay term)")
    q, p = q.real.astype(float), p.real.astype(float)
    # |q(i w)|^2 - |p(i w)|^2 as a polynomial in w.
    iw = np.poly1d([1j, 0])
    qq, pp = np.poly1d(q)(iw), np.poly1d(p)(iw)
    qq_conj, pp_conj = np.poly1d(np.conj(qq.coeffs)), np.poly1d(np.conj(pp.coeffs))
    H = (qq * qq_conj - pp * pp_conj).coeffs.real
    roots = np.roots(H) if np.any(H) else np.array([])
    scale = max(1.0, float(np.max(np.abs(roots)))) if roots.size else 1.0
    omegas = sorted({round(float(r.real), 12) for r in roots if abs(r.imag) <= 1e-9 * scale and r.real > 1e-12 * scale})
    # polish each frequency with a few Newton steps on H
    dH = np.polyder(H)
    polished = []
    for w in omegas:
        for _ in range(5):
            d = np.polyval(dH, w)
            if d == 0:
                break
            w -= np.polyval(H, w) / d
        polished.append(w)
    frequencies = np.array(sorted(polished))
    # Unstable roots of q + p at tau = 0; roots on the axis are decided by their motion.
    base = np.roots(np.polyadd(q, p))
    unstable = int(np.sum(base.real > 1e-10 * max(1.0, float(np.max(np.abs(base), initial=0.0)))))
    result = DelayCrossings(q=q, p=p, frequencies=frequencies, unstable_at_zero=unstable)
    on_axis = [r for r in base if abs(r.real) <= 1e-10 * max(1.0, abs(r)) and r.imag > 0]
    extra = sum(1 for r in on_axis if result._direction(float(r.imag), 0.0) > 0)
    if any(abs(r) <= 1e-12 for r in base):
        raise ArgumentError("q(0) + p(0) = 0: a root at s = 0 for every delay; the crossing analysis does not apply")
    object.__setattr__(result, "unstable_at_zero", unstable + 2 * extra)
    return result
