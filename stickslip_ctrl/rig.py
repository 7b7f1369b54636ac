"""Rig files: a drilling system described in a TOML file, in SI or in scaled units.

A rig file holds an optional ``name`` and exactly one table:

* ``[physical]``: the sixteen SI fields of :class:`~stickslip_ctrl.params.PhysicalDrillingSystem`
  (``M`` [kg], ``D`` [N s/m], ``K`` [N/m], ``C`` [N m/rad], ``I1``, ``I2`` [kg m^2], ``n``, ``a`` [m],
  ``eps`` [Pa], ``zeta``, ``sigma`` [Pa], ``l`` [m], ``mu``, ``xi``, ``V0`` [m/s], ``Omega0`` [rad/s]),
  scaled by (16)-(17);
* ``[scaled]``: the nine fields of :class:`~stickslip_ctrl.params.DrillingParameters`.

A ``[physical]`` rig may add a ``[top_drive]`` table: ``torque_range = [R_min, R_max]`` [kN m],
``rate_limit`` [kN m/s] and ``power_limit`` [kW] (both optional; the motor's ``|R Omega| <= P``),
and how the drive runs the law (all optional, :class:`~stickslip_ctrl.simulate.TopDrive`):
``sample_period``, ``latency`` and ``torque_lag`` [ms], ``noise = [angle, speed, torque]``
[rad, rpm, kN m], ``noise_seed`` and ``encoder_counts`` [per revolution],
read as :attr:`Rig.top_drive` (:class:`~stickslip_ctrl.simulate.TopDrive`, scaled by (16)).

A ``[physical]`` rig may also describe its string, read as :attr:`Rig.string`
(:class:`~stickslip_ctrl.string.DrillString`, for :func:`~stickslip_ctrl.string.string_chain`):
``[[string.pipe]]`` sections from the top down and one ``[string.collars]``, each with ``length``
[m], ``outer_diameter`` and ``inner_diameter`` [mm] and optionally ``shear_modulus``,
``youngs_modulus`` [GPa], ``density`` [kg/m^3] (default steel) and ``damping_time`` [ms] (the
Kelvin-Voigt retardation time; ``[string]`` may give one ``damping_time`` for all sections). The
string must be the one the ``[physical]`` table lumps: its ``C``, ``K``, ``I1`` and ``M`` (the
pipe's stiffnesses, the collars plus a third of the pipe) within ``STRING_LUMPING_TOLERANCE``.

Every key is checked: an unknown or missing one, a wrong type or a value out of range is a
:class:`RigFileError` naming the file, the key and (SI) its unit. The package ships one example,
:func:`example_rig` (``stickslip_ctrl/rigs/example.toml``, each value's source in a comment).
"""

from __future__ import annotations

import dataclasses
import tomllib
from dataclasses import dataclass
from importlib import resources
from pathlib import Path

from .errors import ArgumentError, StickSlipError
from .params import DrillingParameters, PhysicalDrillingSystem
from .simulate.laws import TopDrive
from .string import DrillString, PipeSection

__all__ = ["Rig", "RigFileError", "load_rig", "read_rig", "example_rig", "example_rig_path", "default_rig"]

#: the tables a rig file may hold, and the class each describes
TABLES = {"physical": PhysicalDrillingSystem, "scaled": DrillingParameters}


class RigFileError(ArgumentError):
    """A rig file that cannot be read as a drilling system (the message names the file and key)."""


@dataclass(frozen=True)
class Rig:
    """A drilling system read from a rig file.

    Attributes
    ----------
    name : str
        The file's ``name`` (its file name when it has none).
    params : DrillingParameters
        The scaled parameters (for a ``[physical]`` rig, ``physical.scaled()``).
    physical : PhysicalDrillingSystem or None
        The SI description, ``None`` for a ``[scaled]`` rig.
    source : str
        Where it was read from.
    top_drive : TopDrive or None
        The rig's top drive (its ``[top_drive]`` table), None when the file has none.
    string : DrillString or None
        The rig's string from pipe data (its ``[string]`` table), None when the file has none.
    """

    name: str
    params: DrillingParameters
    physical: PhysicalDrillingSystem | None
    source: str
    top_drive: TopDrive | None = None
    string: DrillString | None = None

    @property
    def design_target(self) -> DrillingParameters | PhysicalDrillingSystem:
        """What the design functions take: the SI system when there is one (gains then in SI too)."""
        return self.physical if self.physical is not None else self.params


def _table(data: dict, source: str) -> tuple[str, dict]:
    extra = sorted(set(data) - set(TABLES) - {"name", "top_drive", "string"})
    if extra:
        raise RigFileError(
            f"{source}: unknown key(s) {extra}; a rig file holds 'name' and one table, [physical] (SI) or [scaled]"
        )
    tables = [t for t in TABLES if t in data]
    if len(tables) != 1:
        raise RigFileError(
            f"{source}: a rig file holds exactly one table, [physical] (SI) or [scaled]; "
            f"found {['[' + t + ']' for t in tables] or 'none'}"
        )
    table = data[tables[0]]
    if not isinstance(table, dict):
        raise RigFileError(f"{source}: '{tables[0]}' must be a table ([{tables[0]}]), got {type(table).__name__}")
    return tables[0], table


def _build(kind: str, table: dict, source: str):
    cls = TABLES[kind]
    fields = [f.name for f in dataclasses.fields(cls)]
    unknown, missing = sorted(set(table) - set(fields)), [f for f in fields if f not in table]
    if unknown or missing:
        units = getattr(cls, "_UNITS", {})
        named = [f"{f} [{units[f]}]" if f in units else f for f in missing]
        raise RigFileError(
            f"{source}: [{kind}] "
            + "; ".join(
                part
                for part in (
                    f"unknown key(s) {unknown}" if unknown else "",
                    f"missing key(s) {named}" if missing else "",
                )
                if part
            )
            + f"; the keys of [{kind}] are {fields}"
        )
    try:
        return cls(**table)
    except StickSlipError as exc:  # the field's own check, with its unit
        raise RigFileError(f"{source}: [{kind}] {exc}") from exc


def read_rig(text: str, *, source: str = "<string>") -> Rig:
    """A :class:`Rig` from the text of a rig file (see the module docstring for the format).

    Parameters
    ----------
    text : str
        The TOML text.
    source : str
        Where it came from, for errors.

    Returns
    -------
    Rig

    Raises
    ------
    RigFileError
        A malformed file, an unknown or missing key, or a value out of range (naming the key and its unit).
    """
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise RigFileError(f"{source}: not a valid TOML file: {exc}") from exc
    kind, table = _table(data, source)
    system = _build(kind, table, source)
    name = data.get("name", Path(source).stem)
    if not isinstance(name, str):
        raise RigFileError(f"{source}: 'name' must be a string, got {type(name).__name__}")
    if isinstance(system, PhysicalDrillingSystem):
        try:
            scaled = system.scaled()
        except StickSlipError as exc:  # names the SI keys the bad scaled value comes from
            raise RigFileError(f"{source}: [physical] {exc}") from None
        return Rig(
            name=name,
            params=scaled,
            physical=system,
            source=source,
            top_drive=_top_drive(data, system, source),
            string=_string(data, system, source),
        )
    for table in ("top_drive", "string"):
        if table in data:
            raise RigFileError(f"{source}: [{table}] is given in SI units, so it needs a [physical] rig")
    return Rig(name=name, params=system, physical=None, source=source)


#: the keys of a rig file's ``[top_drive]`` table and their units
TOP_DRIVE_KEYS = {
    "torque_range": "kN m",
    "rate_limit": "kN m/s",
    "power_limit": "kW",
    "sample_period": "ms",
    "latency": "ms",
    "torque_lag": "ms",
    "noise": "rad, rpm, kN m",
    "noise_seed": "-",
    "encoder_counts": "per revolution",
}


def _top_drive(data: dict, system: PhysicalDrillingSystem, source: str) -> TopDrive | None:
    """The ``[top_drive]`` table as a :class:`~stickslip_ctrl.simulate.TopDrive` (scaled), or None."""
    table = data.get("top_drive")
    if table is None:
        return None
    if not isinstance(table, dict):
        raise RigFileError(f"{source}: 'top_drive' must be a table ([top_drive]), got {type(table).__name__}")
    unknown = sorted(set(table) - set(TOP_DRIVE_KEYS))
    if unknown or "torque_range" not in table:
        raise RigFileError(
            f"{source}: [top_drive] "
            + (f"unknown key(s) {unknown}; " if unknown else "misses torque_range [kN m]; ")
            + f"its keys are {', '.join(f'{k} [{u}]' for k, u in TOP_DRIVE_KEYS.items())} "
            + "(all but torque_range optional)"
        )
    rng = table["torque_range"]
    rate, power = table.get("rate_limit"), table.get("power_limit")
    try:
        timing = _drive_timing(table)
        if not isinstance(rng, list) or len(rng) != 2:
            raise ArgumentError(f"torque_range must be a pair [R_min, R_max], got {rng!r}")
        low, high = (1e3 * _si_number(v, "torque_range") for v in rng)
        rate = None if rate is None else 1e3 * _si_number(rate, "rate_limit")
        power = None if power is None else 1e3 * _si_number(power, "power_limit")
        label = f"{low / 1e3:g}-{high / 1e3:g} kN m" + ("" if rate is None else f", {rate / 1e3:g} kN m/s")
        label += "" if power is None else f", {power / 1e3:g} kW"
        if timing.get("sample_period") is not None:
            label += f", {1e3 * timing['sample_period']:g} ms period"
        return TopDrive.from_si(
            system,
            torque_range=(low, high),
            rate_limit=rate,
            power_limit=power,
            name=f"rig top drive ({label})",
            **timing,
        )
    except StickSlipError as exc:
        raise RigFileError(
            f"{source}: [top_drive] {exc} (torque_range in kN m, rate_limit in kN m/s, power_limit in kW, "
            "sample_period, latency and torque_lag in ms, noise as [rad, rpm, kN m], encoder_counts per revolution)"
        ) from None


def _drive_timing(table: dict) -> dict:
    """The ``[top_drive]`` table's control period, latency and lag (ms, returned in s), noise and seed."""
    timing: dict = {}
    for key in ("sample_period", "latency", "torque_lag"):
        if key in table:
            timing[key] = 1e-3 * _si_number(table[key], key)
    period, latency = timing.get("sample_period"), timing.get("latency", 0.0)
    if period and latency and abs(latency / period - round(latency / period)) > 1e-6 * max(1.0, latency / period):
        raise ArgumentError(
            f"latency = {1e3 * latency:g} ms must be a whole number of control periods of {1e3 * period:g} ms"
        )
    if "noise" in table:
        noise = table["noise"]
        if not isinstance(noise, list) or len(noise) != 3:
            raise ArgumentError(f"noise must be [angle rad, speed rpm, torque kN m], got {noise!r}")
        timing["noise"] = tuple(_si_number(v, "noise") for v in noise)
    for key in ("noise_seed", "encoder_counts"):
        if key in table:
            timing[key] = table[key]
    return timing


#: the keys of a ``[string]`` section and their units (the first three required)
SECTION_KEYS = {
    "length": "m",
    "outer_diameter": "mm",
    "inner_diameter": "mm",
    "shear_modulus": "GPa",
    "youngs_modulus": "GPa",
    "density": "kg/m^3",
    "damping_time": "ms",
}
#: the SI factor of each section key
_SECTION_SI = {"outer_diameter": 1e-3, "inner_diameter": 1e-3, "shear_modulus": 1e9, "youngs_modulus": 1e9,
               "damping_time": 1e-3}  # fmt: skip
#: how far a ``[string]`` table's lumping may lie from its rig's ``[physical]`` table (relative)
STRING_LUMPING_TOLERANCE = 0.02


def _string(data: dict, system: PhysicalDrillingSystem, source: str) -> DrillString | None:
    """The ``[string]`` table as a :class:`~stickslip_ctrl.string.DrillString`, checked against ``system``."""
    table = data.get("string")
    if table is None:
        return None
    keys = f"[[string.pipe]] and [string.collars], each with {', '.join(f'{k} [{u}]' for k, u in SECTION_KEYS.items())}"
    if not isinstance(table, dict) or sorted(set(table) - {"pipe", "collars", "damping_time"}):
        raise RigFileError(f"{source}: [string] holds {keys} (and an optional damping_time [ms])")
    pipe, collars = table.get("pipe"), table.get("collars")
    if not isinstance(pipe, list) or not pipe or not isinstance(collars, dict):
        raise RigFileError(f"{source}: [string] needs {keys}")
    shared = {} if "damping_time" not in table else {"damping_time": table["damping_time"]}
    sections = [_section({**shared, **s}, f"[[string.pipe]] {k + 1}", source) for k, s in enumerate(pipe)]
    string = DrillString(tuple(sections), _section({**shared, **collars}, "[string.collars]", source))
    lumped = string.lumped()
    for key, value in lumped.items():
        given = getattr(system, key)
        if abs(value - given) > STRING_LUMPING_TOLERANCE * given:
            raise RigFileError(
                f"{source}: [string] lumps to {key} = {value:.4g} [{system._UNITS[key]}], but [physical] has "
                f"{key} = {given:.4g}: the string and the lumped model must describe one rig (within "
                f"{100 * STRING_LUMPING_TOLERANCE:g} %; C and K the pipe's G J / L and E A / L, I1 and M the "
                "collars plus a third of the pipe)"
            )
    return string


def _section(entry, where: str, source: str) -> PipeSection:
    if not isinstance(entry, dict):
        raise RigFileError(f"{source}: {where} must be a table, got {type(entry).__name__}")
    unknown = sorted(set(entry) - set(SECTION_KEYS))
    missing = [k for k in ("length", "outer_diameter", "inner_diameter") if k not in entry]
    if unknown or missing:
        raise RigFileError(
            f"{source}: {where} "
            + (f"unknown key(s) {unknown}; " if unknown else f"misses {missing}; ")
            + f"its keys are {', '.join(f'{k} [{u}]' for k, u in SECTION_KEYS.items())}"
        )
    try:
        values = {k: _si_number(v, k) * _SECTION_SI.get(k, 1.0) for k, v in entry.items()}
        return PipeSection(**values)
    except StickSlipError as exc:
        raise RigFileError(f"{source}: {where} {exc} (diameters in mm, moduli in GPa, damping_time in ms)") from None


def _si_number(value, key: str) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise ArgumentError(f"{key} must hold numbers, got {value!r}")
    return float(value)


def load_rig(path) -> Rig:
    """A :class:`Rig` from the rig file at ``path`` (``FileNotFoundError`` when there is none).

    Parameters
    ----------
    path : str or path
        The rig file.

    Returns
    -------
    Rig

    Raises
    ------
    FileNotFoundError
        No file at ``path``.
    RigFileError
        As :func:`read_rig`.
    """
    path = Path(path)
    if not path.is_file():
        raise FileNotFoundError(f"no rig file at {str(path)!r}")
    return read_rig(_decoded(path.read_bytes(), str(path)), source=str(path))


def _decoded(raw: bytes, source: str) -> str:
    """A rig file's text: UTF-8 (with or without a byte-order mark) or UTF-16 with its mark."""
    if raw.startswith((b"\xff\xfe", b"\xfe\xff")):
        encoding = "utf-16"
    else:
        encoding = "utf-8-sig"
        if b"\x00" in raw:
            raise RigFileError(f"{source}: not a text file (it holds NUL bytes); a rig file is TOML text")
    try:
        return raw.decode(encoding)
    except UnicodeDecodeError as exc:
        name = encoding.upper().replace("-SIG", "")
        bad = raw[exc.start : exc.start + 1]
        raise RigFileError(
            f"{source}: not {name} text (byte {exc.start}: {bad!r}); save the rig file as UTF-8"
        ) from None


def example_rig_path() -> Path:
    """The example rig shipped with the package (``stickslip_ctrl/rigs/example.toml``).

    Returns
    -------
    pathlib.Path
    """
    return Path(str(resources.files("stickslip_ctrl") / "rigs" / "example.toml"))


def default_rig() -> Rig:
    """The package's default parameters (:func:`~stickslip_ctrl.params.besselink2016`) as a scaled rig.

    Returns
    -------
    Rig
        What ``stickslip-ctrl design`` and ``reproduce`` run on without ``--rig``.
    """
    from .params import besselink2016

    return Rig(name="besselink2016()", params=besselink2016(), physical=None, source="besselink2016() (no rig file)")


def example_rig() -> Rig:
    """The example rig: 3,000 m of 5-inch pipe, 150 m of 8-inch collars, an 8.5-inch four-bladed
    drag bit in medium-hard rock at 60 rpm and 11 m/h (every value's source is in the file).

    Its torsional design model (32)-(34) is that of :func:`~stickslip_ctrl.besselink2016` to a
    fraction of a per cent; its axial parameters cannot be (a steel string has ``eta`` near 2,
    the default 12.08), and the file states each deviation.

    Returns
    -------
    Rig

    Examples
    --------
    >>> from stickslip_ctrl.rig import example_rig
    >>> p = example_rig().params
    >>> round(p.omega0, 3), p.rho, round(p.psi, 1), round(p.eta, 3), round(p.eta_bar ** 2, 5)
    (6.007, 10.0, 131.2, 1.885, 0.00677)
    """
    return load_rig(example_rig_path())
