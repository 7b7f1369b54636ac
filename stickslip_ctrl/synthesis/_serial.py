"""JSON forms of the design results (schema ``stickslip-ctrl/design``, version 1).

A saved design keeps what a user needs to run, check and compare it: the gains, the abscissae,
the convergence, the Theorem 1 certificate (``S``, ``X`` and the matrices it was checked on, so
``certificate.verify()`` works again after loading), the certified intervals, the observer's
model. Not kept: the optimiser's runs (``optimizer``), the LMI line search (``record``) and the
robustness report (``robustness``, saved as a summary under ``"robustness_summary"`` and loaded as
``None``): they are the search's history, not the design.
"""

from __future__ import annotations

import json
import math

import numpy as np

from ..errors import ArgumentError

SCHEMA, VERSION = "stickslip-ctrl/design", 1


# the schema of a saved design: every key with the check its value must pass (a key absent from a
# file or present but not here is an error naming it)
def _is_number(value) -> bool:
    return isinstance(value, (int, float)) and not isinstance(value, bool)


def _number_check(value, where):
    if not _is_number(value):
        raise ArgumentError(f"{where} must be a number, got {value!r}")


def _count_check(value, where):
    if isinstance(value, bool) or not isinstance(value, int) or value < 0:
        raise ArgumentError(f"{where} must be a whole number >= 0, got {value!r}")


def _bool_check(value, where):
    if not isinstance(value, bool):
        raise ArgumentError(f"{where} must be true or false, got {value!r}")


def _text_check(value, where):
    if not isinstance(value, str):
        raise ArgumentError(f"{where} must be a string, got {value!r}")


def _optional(check):
    def checked(value, where):
        if value is not None:
            check(value, where)

    return checked


def _matrix_check(shape):
    def checked(value, where):
        try:
            array = np.asarray(value, dtype=float)
        except (TypeError, ValueError):
            raise ArgumentError(f"{where} must be a {shape[0]} x {shape[1]} matrix of numbers, got {value!r}") from None
        if array.shape != shape or not np.all(np.isfinite(array)):
            raise ArgumentError(f"{where} must be a finite {shape[0]} x {shape[1]} matrix, got shape {array.shape}")

    return checked


def _list_check(value, where):
    if not isinstance(value, list):
        raise ArgumentError(f"{where} must be a list, got {value!r}")


def _pair_check(value, where):
    if not (isinstance(value, list) and len(value) == 2 and all(_is_number(v) for v in value)):
        raise ArgumentError(f"{where} must be a pair of numbers, got {value!r}")


def _table_check(spec):
    def checked(value, where):
        if not isinstance(value, dict):
            raise ArgumentError(f"{where} must be a table, got {value!r}")
        _check_keys(value, spec, f"{where}.")

    return checked


def _system_check(value, where):
    if not isinstance(value, dict) or not all(isinstance(k, str) for k in value):
        raise ArgumentError(f"{where} must be a table of parameters, got {value!r}")


def _check_keys(data: dict, spec: dict, where: str = "") -> None:
    """``data`` holds exactly the keys of ``spec``, each passing its check (errors name the key)."""
    unknown = sorted(set(data) - set(spec))
    if unknown:
        raise ArgumentError(f"unknown key{'s' if len(unknown) > 1 else ''} {', '.join(where + k for k in unknown)}")
    missing = [k for k in spec if k not in data and k not in ABSENT_ALLOWED]
    if missing:
        raise ArgumentError(f"missing key{'s' if len(missing) > 1 else ''} {', '.join(where + k for k in missing)}")
    for key, check in spec.items():
        if key in data:
            check(data[key], where + key)


#: keys a file written before they existed lacks (read as None)
ABSENT_ALLOWED = frozenset(
    {
        "parameters",
        "physical",
        "F_si",
        "F_si_units",
        "G_si",
        "G_si_units",
        "latency",
        "drive",
        "latency_margin",
        "string_elements",
    }
)
_HEADER = {
    "schema": _text_check,
    "schema_version": _count_check,
    "package_version": _text_check,
    "kind": _text_check,
    "parameters": _optional(_system_check),
    "physical": _optional(_system_check),
}
_CERTIFICATE = {
    "S": _matrix_check((4, 4)),
    "X": _matrix_check((1, 4)),
    "F": _matrix_check((1, 4)),
    "A0": _matrix_check((4, 4)),
    "A1": _matrix_check((4, 4)),
    "B": _matrix_check((4, 1)),
    "alpha": _number_check,
    "objective": _number_check,
    "max_eigenvalue": _number_check,
    "min_eigenvalue_S": _number_check,
    "vertices": _list_check,
}
_SEARCH = {
    "converged": _bool_check,
    "stationarity": _optional(_number_check),
    "evaluations": _count_check,
    "message": _text_check,
    "active_roots": _count_check,
}
#: the keys of a saved state-feedback design and their checks
STATE_FEEDBACK_KEYS = {
    **_HEADER,
    "method": _text_check,
    "F": _matrix_check((1, 4)),
    "alpha": _number_check,
    "seconds": _number_check,
    **_SEARCH,
    "certificate": _optional(_table_check(_CERTIFICATE)),
    "domain_level": _optional(_number_check),
    "domain_radius": _optional(_number_check),
    "certified_c": _optional(_pair_check),
    "certified_inverse_rho": _optional(_pair_check),
    "robustness_summary": _optional(_system_check),
    "latency": _number_check,
    "string_elements": _count_check,
    "F_si": _matrix_check((1, 4)),
    "F_si_units": _list_check,
    "drive": _optional(_system_check),
    "latency_margin": _optional(_system_check),
}
#: the keys of a saved output-feedback design and their checks (its ``state_feedback`` is checked
#: as a state-feedback design)
OUTPUT_FEEDBACK_KEYS = {
    **_HEADER,
    "F": _matrix_check((1, 4)),
    "G": _matrix_check((4, 2)),
    "alpha": _number_check,
    "beta": _number_check,
    "roots": _list_check,
    "observer": _table_check(
        {"A0": _matrix_check((4, 4)), "delays": _list_check, "B": _matrix_check((4, 1)), "C": _matrix_check((2, 4))}
    ),
    "state_feedback": _system_check,
    "seconds": _optional(_number_check),
    **_SEARCH,
    "F_si": _matrix_check((1, 4)),
    "F_si_units": _list_check,
    "G_si": _matrix_check((4, 2)),
    "G_si_units": _list_check,
    "drive": _optional(_system_check),
    "latency_margin": _optional(_system_check),
}


def _number(value):
    return None if value is None or (isinstance(value, float) and math.isnan(value)) else float(value)


def _float(value) -> float:
    """The inverse of :func:`_number`: ``None`` (a NaN that JSON cannot hold) back to NaN."""
    return math.nan if value is None else float(value)


def _pair(value):
    return None if value is None else [float(v) for v in value]


def _matrix(value):
    return None if value is None else np.asarray(value, float).tolist()


#: the fields of a RazumikhinCertificate kept in a saved design
_CERT_ARRAYS = ("S", "X", "F", "A0", "A1", "B")
_CERT_SCALARS = ("alpha", "objective", "max_eigenvalue", "min_eigenvalue_S")


def _certificate(cert) -> dict | None:
    if cert is None:
        return None
    return {
        **{k: _matrix(getattr(cert, k)) for k in _CERT_ARRAYS},
        **{k: getattr(cert, k) for k in _CERT_SCALARS},
        "vertices": [[_matrix(m) for m in v] for v in cert.vertices],
    }


def _load_certificate(data):
    from .lmi import RazumikhinCertificate

    if data is None:
        return None
    arrays = {k: np.array(data[k]) for k in _CERT_ARRAYS}
    vertices = tuple(tuple(np.array(m) for m in v) for v in data["vertices"])
    scalars = {k: data[k] for k in _CERT_SCALARS}
    return RazumikhinCertificate(vertices=vertices, **scalars, **arrays)


def _system(value):
    return None if value is None else value.as_dict()


def _load_systems(data) -> dict:
    """The ``parameters`` and ``physical`` of a saved design (absent in files written before them)."""
    from ..params import DrillingParameters, PhysicalDrillingSystem

    loaded = {}
    for key, cls in (("parameters", DrillingParameters), ("physical", PhysicalDrillingSystem)):
        value = data.get(key)
        try:
            loaded[key] = None if value is None else cls(**value)
        except TypeError as exc:  # an unknown or missing field
            raise ArgumentError(f"{key}: {exc}") from None
        except ValueError as exc:
            raise ArgumentError(f"{key}: {exc}") from None
    return loaded


def state_feedback_dict(design) -> dict:
    from .. import __version__

    robust = design.robustness
    return {
        "schema": SCHEMA,
        "schema_version": VERSION,
        "package_version": __version__,
        "kind": "state_feedback",
        "parameters": _system(design.parameters),
        "physical": _system(design.physical),
        "method": design.method,
        "F": _matrix(design.F),
        "alpha": design.alpha,
        "seconds": design.seconds,
        "converged": design.converged,
        "stationarity": _number(design.stationarity),
        "evaluations": design.evaluations,
        "message": design.message,
        "active_roots": design.active_roots,
        "certificate": _certificate(design.certificate),
        "domain_level": _number(design.domain_level),
        "domain_radius": _number(design.domain_radius),
        "certified_c": _pair(design.certified_c),
        "certified_inverse_rho": _pair(design.certified_inverse_rho),
        "latency": design.latency,
        "string_elements": design.string_elements,
        **_si_gains(design),
        "robustness_summary": None
        if robust is None
        else {
            "worst_abscissa": robust.check_worst_abscissa,
            "worst_point": robust.check_worst_point,
            "nominal_abscissa": robust.nominal_abscissa,
            "converged": robust.converged,
            "message": robust.message,
        },
    }


def _si_gains(design) -> dict:
    """``F_si`` (and ``G_si``) with their units for a design on a rig; nothing otherwise (reading a
    design back ignores them: the scaled gains and the rig's scales are the record)."""
    if design.physical is None:
        return {}
    from ..units import GAIN_UNITS, OUTPUT_UNITS

    gains = {"F_si": _matrix(design.F_si.si), "F_si_units": list(GAIN_UNITS)}
    if hasattr(design, "G"):
        gains["G_si"] = _matrix(design.G_si.si)
        gains["G_si_units"] = [f"(d x_i/dt) per {unit} of the measurement" for unit in OUTPUT_UNITS]
    return gains


def _si_checked(data: dict, design):
    """``design``, once its file's SI gains are checked against its scaled ones on its rig's scales
    (the scaled gains are the record; SI gains that disagree mean an edited file)."""
    for key, attribute in (("F_si", "F_si"), ("G_si", "G_si")):
        if key not in data:
            continue
        if design.physical is None:
            raise ArgumentError(f"{key} is given but the design has no physical rig to scale it by")
        if not np.allclose(getattr(design, attribute).si, np.asarray(data[key]), rtol=1e-9, atol=0.0):
            raise ArgumentError(
                f"{key} does not match the scaled gain on the rig's scales (the scaled gain is the record): "
                "the file was edited"
            )
    return design


def _parsed(data) -> dict:
    """A saved design's dict (parsed from JSON text), its schema and version checked."""
    if isinstance(data, str):
        try:
            data = json.loads(data)
        except json.JSONDecodeError as exc:
            raise ArgumentError(f"not a JSON design: {exc}") from exc
    if not isinstance(data, dict) or data.get("schema") != SCHEMA:
        raise ArgumentError(f"not a saved design (schema {SCHEMA!r} expected)")
    if data.get("schema_version") != VERSION:
        raise ArgumentError(
            f"a design saved with schema version {data.get('schema_version')!r}; this version of the "
            f"package reads version {VERSION}"
        )
    return data


def _checked(data, kind: str) -> dict:
    data = _parsed(data)
    if data.get("kind") != kind:
        raise ArgumentError(f"kind: a saved {data.get('kind')!r} design, not a {kind!r} one")
    _check_keys(data, STATE_FEEDBACK_KEYS if kind == "state_feedback" else OUTPUT_FEEDBACK_KEYS)
    return data


def load_design(data):
    """A design saved by ``to_json()``, of either kind (``StateFeedbackDesign`` or
    ``OutputFeedbackDesign``, read off its ``kind``); ``data`` the JSON text or its parsed dict."""
    data = _parsed(data)
    loaders = {"state_feedback": load_state_feedback, "output_feedback": load_output_feedback}
    if data.get("kind") not in loaders:
        raise ArgumentError(
            f"a saved design of unknown kind {data.get('kind')!r}; this version of the package reads {sorted(loaders)}"
        )
    return loaders[data["kind"]](data)


def load_state_feedback(data):
    from .results import StateFeedbackDesign

    data = _checked(data, "state_feedback")
    return _si_checked(
        data,
        StateFeedbackDesign(
            F=np.array(data["F"]),
            method=data["method"],
            alpha=data["alpha"],
            seconds=data["seconds"],
            converged=data["converged"],
            stationarity=_float(data["stationarity"]),
            evaluations=data["evaluations"],
            message=data["message"],
            active_roots=data["active_roots"],
            certificate=_load_certificate(data["certificate"]),
            domain_level=data["domain_level"],
            domain_radius=data["domain_radius"],
            certified_c=None if data["certified_c"] is None else tuple(data["certified_c"]),
            certified_inverse_rho=None
            if data["certified_inverse_rho"] is None
            else tuple(data["certified_inverse_rho"]),
            latency=data.get("latency", 0.0),
            string_elements=data.get("string_elements", 1),
            **_load_systems(data),
        ),
    )


def output_feedback_dict(design) -> dict:
    from .. import __version__

    observer = design.observer
    return {
        "schema": SCHEMA,
        "schema_version": VERSION,
        "package_version": __version__,
        "kind": "output_feedback",
        "parameters": _system(design.parameters),
        "physical": _system(design.physical),
        "F": _matrix(design.F),
        "G": _matrix(design.G),
        "alpha": design.alpha,
        "beta": design.beta,
        "roots": [[float(z.real), float(z.imag)] for z in design.roots],
        "observer": {
            "A0": _matrix(observer.A0),
            "delays": [[_matrix(A), tau] for A, tau in observer.delays],
            "B": _matrix(observer.B),
            "C": _matrix(observer.C),
        },
        **_si_gains(design),
        "state_feedback": state_feedback_dict(design.state_feedback),
        "seconds": _number(design.seconds),
        "converged": design.converged,
        "stationarity": _number(design.stationarity),
        "evaluations": design.evaluations,
        "message": design.message,
        "active_roots": design.active_roots,
    }


def load_output_feedback(data):
    from ..dde import LinearDDE
    from .results import OutputFeedbackDesign

    data = _checked(data, "output_feedback")
    obs = data["observer"]
    observer = LinearDDE(
        np.array(obs["A0"]),
        [(np.array(A), tau) for A, tau in obs["delays"]],
        B=np.array(obs["B"]),
        C=np.array(obs["C"]),
    )
    design = OutputFeedbackDesign(
        F=np.array(data["F"]),
        G=np.array(data["G"]),
        alpha=data["alpha"],
        beta=data["beta"],
        roots=np.array([complex(re, im) for re, im in data["roots"]]),
        observer=observer,
        state_feedback=load_state_feedback(data["state_feedback"]),
        optimizer=None,
        seconds=_float(data["seconds"]),
        converged=data["converged"],
        stationarity=_float(data["stationarity"]),
        evaluations=data["evaluations"],
        message=data["message"],
        active_roots=data["active_roots"],
        **_load_systems(data),
    )
    return _si_checked(data, design)
