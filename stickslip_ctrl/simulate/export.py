"""A law as a drive runs it: a discrete-time ``control.StateSpace`` at the control period.

A sampled drive (:class:`~stickslip_ctrl.simulate.TopDrive` with a ``sample_period``) holds each
sample of the measurements over the period and runs the law's states on it, so the law it runs is
the zero-order-hold discretisation of the law (``method="zoh"``, exact), or the bilinear one
(``"tustin"``, what a drive's firmware often uses). :func:`discrete_law` gives it as a
python-control system:

* a state feedback ``R_fb = F x``: no states, inputs the four design states of (32) (the bit's
  angle less the feedforward twist (35), its speed, the top drive's angle and speed);
* a law on the surface measurements (:class:`~stickslip_ctrl.simulate.LinearController`, a
  baseline, a fixed-order design): its states, inputs the top-drive angle, speed and the string
  torque (``theta - phi - R_ff``) as deviations from the operating point. A law fed the torque it
  applies (``E``) is fed the command it computes (the drive unsaturated). A law that reads its own
  past through a delay (the observer (42): ``A_delayed x_c(t - tau)``) gets a delay line: the
  states the delayed matrix reads, at the sample ``d = round(tau / h)`` periods back (at least
  one) and held over the period, are further states ``x_c{i}(k-{j})`` (:func:`delay_line_length`),
  to be started from the law's history. The simulator's sampled law reads the exact delayed state,
  so the export differs from it to first order in ``h``.

The output is the feedback torque ``R_fb`` (the drive adds ``R0 + R_ff``). With a rig's
``system`` the system is in SI: the period in s, the measurements in rad, rad/s and N m (the
design states in rad and rad/s), the torque in N m.
"""

from __future__ import annotations

import numpy as np

from ..errors import ArgumentError, ArgumentTypeError

__all__ = [
    "discrete_law",
    "drive_record",
    "discrete_from_record",
    "delay_line_length",
    "DISCRETE_METHODS",
    "MEASUREMENT_NAMES",
    "STATE_INPUT_NAMES",
]

#: the discretisations :func:`discrete_law` offers (python-control's names after the arrow)
DISCRETE_METHODS = {"zoh": "zoh", "tustin": "bilinear"}
#: the inputs of a law on the surface measurements, in order
MEASUREMENT_NAMES = ("top-drive angle", "top-drive speed", "string torque")
#: the inputs of a state feedback, in order (the design state (32))
STATE_INPUT_NAMES = ("bit angle less twist", "bit speed", "top-drive angle", "top-drive speed")


def discrete_law(law, sample_period: float, method: str = "zoh", *, system=None):
    """``law`` at the control period ``sample_period`` (module docstring).

    Parameters
    ----------
    law : TorqueLaw
        A state feedback or a law on the surface measurements.
    sample_period : float
        The control period ``h`` (> 0), scaled (or in s with ``system``).
    method : {"zoh", "tustin"}
        The discretisation.
    system : PhysicalDrillingSystem, optional
        A rig: the system is then in SI.

    Returns
    -------
    control.StateSpace
        With ``dt`` the period, and named states, inputs and output.

    Raises
    ------
    ArgumentError
        A non-positive period or an unknown method.
    ArgumentTypeError
        A law of another kind, or a ``system`` that is not a rig.
    """
    import control

    from .controllers import StateFeedback
    from .laws import MeasurementLaw

    if method not in DISCRETE_METHODS:
        raise ArgumentError(f"method must be one of {tuple(DISCRETE_METHODS)}, got {method!r}")
    if isinstance(sample_period, bool) or not (np.isscalar(sample_period) and sample_period > 0):
        raise ArgumentError(f"sample_period must be a number > 0, got {sample_period!r}")
    to_scaled, period, dt = _scales(system, sample_period)
    gain = to_scaled["torque_out"]
    line = 0  # the delay line's samples
    if isinstance(law, StateFeedback):
        names, states = STATE_INPUT_NAMES, []
        matrices = (
            np.zeros((0, 0)),
            np.zeros((0, 4)),
            np.zeros((1, 0)),
            gain * np.atleast_2d(law.F) @ to_scaled["state"],
        )
    elif isinstance(law, MeasurementLaw):
        names, (matrices, states, line) = (
            MEASUREMENT_NAMES,
            _sampled_measurement_law(law.as_linear(), period, method, to_scaled),
        )
    else:
        raise ArgumentTypeError(
            f"discrete_law exports state feedback and laws on the measurements, got {type(law).__name__}"
        )
    labels = {"inputs": list(names), "outputs": ["R_fb"], **({"states": states} if states else {})}
    suffix = f", delay line of {line}" if line else ""
    return control.ss(*matrices, dt, name=f"{_name(law)} (sampled{suffix})".replace(".", ""), **labels)


def delay_line_length(delay: float, period: float) -> int:
    """The samples of a law's delay line: ``delay / period`` rounded, at least one.

    Parameters
    ----------
    delay, period : float
        The law's own delay and the control period, in the same (scaled) time.

    Returns
    -------
    int
    """
    return max(1, int(round(delay / period)))


def _sampled_measurement_law(lin, period: float, method: str, to_scaled):
    """``((A, B, C, D), state names, samples of the delay line)`` of a law on the measurements at the
    period (module docstring).

    ``x_c' = A x_c + U V^T x_c(t - tau) + B m + E r``, ``R_fb = C x_c + D m``. With ``"zoh"`` the drive
    holds its command, so ``r`` is the command of the sample, held over the period: discretised as
    an input and then closed, ``r[k] = C x_c[k] + D m[k]`` (what the simulator's sampled law does);
    the bilinear rule is fed the command as it computes it (``A + E C``). The states the delayed
    matrix reads enter as an input held over the period, from a line of their ``d`` past samples
    (:func:`delay_line_length`), states ``x_c{i}(k-{j})`` after the law's own.
    """
    import control

    inputs, gain = to_scaled["measurements"], to_scaled["torque_out"]
    held = method == "zoh"
    fed = lin.E[:, None]
    A = lin.A if held else lin.A + fed @ lin.C
    B, C, D = (lin.B if held else lin.B + fed @ lin.D) @ inputs, lin.C, lin.D @ inputs
    U, V, read = _factors(lin.A_delayed)
    n, p, rank = lin.states, B.shape[1], U.shape[1]
    columns = np.hstack([B, fed if held else np.zeros((n, 1)), U])
    sampled = control.ss(A, columns, C, np.hstack([D, np.zeros((1, 1 + rank))])).sample(
        period, method=DISCRETE_METHODS[method]
    )
    Bm, Br, Bz = sampled.B[:, :p], sampled.B[:, p : p + 1], sampled.B[:, p + 1 :]
    Dm, Dr, Dz = sampled.D[:, :p], sampled.D[:, p : p + 1], sampled.D[:, p + 1 :]
    Ad, Bd, Cd, Dd = sampled.A + Br @ C, Bm + Br @ D, sampled.C + Dr @ C, Dm + Dr @ D  # r = C x + D m
    states, d = [f"x_c{i + 1}" for i in range(n)], 0
    if rank:
        d = delay_line_length(lin.delay, period)
        Ad, Bd, Cd = _with_line(Ad, Bd, Cd, Bz, Dz, V, d)
        states += [f"x_c{i + 1}(k-{j + 1})" for j in range(d) for i in read]
    return (Ad, Bd, gain * Cd, gain * Dd), states, d


def _factors(delayed: np.ndarray):
    """``(U, V, read)`` with ``delayed = U V^T``: ``read`` the states the delayed matrix reads (its
    nonzero columns), ``V`` their unit vectors, ``U`` those columns."""
    read = np.flatnonzero(np.any(delayed != 0.0, axis=0))
    return delayed[:, read], np.eye(delayed.shape[1])[:, read], read


def _with_line(Ad, Bd, Cd, Bz, Dz, V, d: int):
    """The discrete law with its delay line: ``V^T x_c[k - j]`` for ``j = 1 .. d``, the oldest fed in."""
    n, rank = Ad.shape[0], V.shape[1]
    size = n + rank * d
    A, B, C = np.zeros((size, size)), np.zeros((size, Bd.shape[1])), np.zeros((Cd.shape[0], size))
    oldest = slice(n + rank * (d - 1), size)
    A[:n, :n], A[:n, oldest], A[n : n + rank, :n] = Ad, Bz, V.T
    for j in range(1, d):  # the line shifts by one sample per period
        A[n + rank * j : n + rank * (j + 1), n + rank * (j - 1) : n + rank * j] = np.eye(rank)
    B[:n] = Bd
    C[:, :n], C[:, oldest] = Cd, Dz
    return A, B, C


def drive_record(law, top_drive, system) -> dict:
    """What a rig's ``design.json`` says of its sampled drive: the period, latency and lag in s, and
    the law at that period (``"zoh"``, in SI) as matrices, or why it could not be exported.

    Parameters
    ----------
    law : TorqueLaw
    top_drive : TopDrive
        A sampled drive (scaled, as the rig holds it).
    system : PhysicalDrillingSystem
        The rig.

    Returns
    -------
    dict
        ``sample_period_s``, ``latency_s``, ``torque_lag_s`` and ``discrete`` (``method``, ``dt``,
        ``A``, ``B``, ``C``, ``D``, ``inputs``, ``outputs``, ``states``; or None with ``note``).
        :func:`discrete_from_record` reads it back.
    """
    t_star = system.time_scale
    record = {
        "sample_period_s": top_drive.sample_period * t_star,
        "latency_s": top_drive.latency * t_star,
        "torque_lag_s": top_drive.torque_lag * t_star,
        "discrete": None,
    }
    try:
        exported = discrete_law(law, record["sample_period_s"], "zoh", system=system)
    except (ArgumentError, ArgumentTypeError) as exc:
        return {**record, "note": str(exc)}
    matrices = {name: np.atleast_2d(getattr(exported, name)).tolist() for name in ("A", "B", "C", "D")}
    labels = {"inputs": exported.input_labels, "outputs": exported.output_labels, "states": exported.state_labels}
    record["discrete"] = {"method": "zoh", "dt": exported.dt, **matrices, **labels}
    return record


def discrete_from_record(record: dict):
    """The ``control.StateSpace`` of a :func:`drive_record` (``design.json``'s ``drive``).

    Parameters
    ----------
    record : dict

    Returns
    -------
    control.StateSpace

    Raises
    ------
    ArgumentError
        A record without a discrete law (its ``note`` says why).
    """
    import control

    discrete = record.get("discrete")
    if discrete is None:
        raise ArgumentError(f"the drive record holds no discrete law: {record.get('note', 'no note')}")
    n = len(discrete["states"])
    A = np.reshape(np.asarray(discrete["A"], dtype=float), (n, n))
    B = np.reshape(np.asarray(discrete["B"], dtype=float), (n, len(discrete["inputs"])))
    C = np.reshape(np.asarray(discrete["C"], dtype=float), (len(discrete["outputs"]), n))
    labels = {
        "inputs": discrete["inputs"],
        "outputs": discrete["outputs"],
        **({"states": discrete["states"]} if n else {}),
    }
    return control.ss(A, B, C, np.asarray(discrete["D"], dtype=float), discrete["dt"], **labels)


def _scales(system, sample_period):
    """The input scalings to the scaled units, the output's from them, the period in scaled time and
    the period the result carries (in s for a rig)."""
    if system is None:
        identity = {"state": np.eye(4), "measurements": np.eye(3), "torque_out": 1.0}
        return identity, float(sample_period), float(sample_period)
    from ..params import PhysicalDrillingSystem

    if not isinstance(system, PhysicalDrillingSystem):
        raise ArgumentTypeError(f"system must be a PhysicalDrillingSystem, got {type(system).__name__}")
    t_star, C = system.time_scale, system.C
    # scaled angle = rad, scaled speed = (rad/s) t*, scaled torque = (N m) / C, scaled time = s / t*
    scales = {
        "state": np.diag([1.0, t_star, 1.0, t_star]),
        "measurements": np.diag([1.0, t_star, 1.0 / C]),
        "torque_out": C,
    }
    return scales, float(sample_period) / t_star, float(sample_period)


def _name(law) -> str:
    return getattr(law, "name", type(law).__name__)
