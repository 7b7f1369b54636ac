"""Bad and edge inputs by category, each judged as a user would: prints the tally.

Every case is a call that must either refuse its input or succeed. A refusal is

* **clear** when it is one of the package's errors (``StickSlipError`` and its subclasses,
  ``FileNotFoundError`` for a missing file, ``SystemExit`` with a usage line from the CLI, or a
  CLI exit code 1 with one line on stderr) and its message names what the case says it must
  (the argument, key or field, the file);
* **unclear** when it is one of them but its message does not;
* **deep traceback** when it is anything else (numpy's, Python's own, a ``KeyError``).

A call that must succeed and does, with the result the case checks, is **ok**; a call that should
have refused but returned is **silent**; one that returned a wrong result is **wrong**; one that
does not return within ``TIMEOUT`` seconds is a **hang**. Run: ``python benchmarks/input_probe.py``
(about two minutes; ``--list`` prints every case and its outcome).
"""

from __future__ import annotations

import argparse
import contextlib
import dataclasses
import io
import json
import math
import signal
import sys
import tempfile
from collections import Counter
from pathlib import Path

import numpy as np

from stickslip_ctrl import LinearDDE, besselink2016, characteristic_roots, design_state_feedback
from stickslip_ctrl.errors import StickSlipError
from stickslip_ctrl.params import DrillingParameters, PhysicalDrillingSystem

TIMEOUT = 120
BAD_REALS = [math.nan, math.inf, -math.inf, -1.0, 0.0, "a", None, True, 1e300, [1.0]]


@dataclasses.dataclass
class Case:
    category: str
    name: str
    call: object
    token: str | None = None  # a refusal must name this; None: the call must succeed
    check: object = None  # for a success: result -> bool


class _Timeout(Exception):
    pass


def _alarm(signum, frame):
    raise _Timeout


def judge(case: Case) -> str:
    signal.signal(signal.SIGALRM, _alarm)
    signal.alarm(TIMEOUT)
    stderr = io.StringIO()
    try:
        with contextlib.redirect_stderr(stderr), contextlib.redirect_stdout(io.StringIO()):
            result = case.call()
    except _Timeout:
        return "hang"
    except (StickSlipError, FileNotFoundError) as exc:
        return "clear" if case.token is None or case.token in str(exc) else "unclear"
    except SystemExit:  # argparse's usage error: one line naming the argument
        return "clear" if case.token is None or case.token in stderr.getvalue() else "unclear"
    except Exception:
        return "deep traceback"
    finally:
        signal.alarm(0)
    if isinstance(result, int) and not isinstance(result, bool) and case.token is not None:
        # a CLI exit code: 1 is a refusal on one stderr line
        if result == 1:
            return "clear" if case.token in stderr.getvalue() else "unclear"
        return "silent"
    if case.token is not None:
        return "silent"
    return "ok" if case.check is None or case.check(result) else "wrong"


def _params_cases():
    p = besselink2016()
    for field in dataclasses.fields(DrillingParameters):
        for bad in BAD_REALS:
            if field.name in ("gamma", "beta") and bad == 0.0:
                continue  # zero damping and zero wearflat ratio are valid
            yield Case(
                "parameters", f"{field.name}={bad!r}", lambda f=field.name, b=bad: p.replace(**{f: b}), field.name
            )
    from stickslip_ctrl.analysis import torsional_design_model
    from stickslip_ctrl.params import SCALED_RANGE
    from stickslip_ctrl.simulate import simulate

    for field in dataclasses.fields(DrillingParameters):
        for value in SCALED_RANGE:
            if field.name == "n":
                continue
            # at the edge of the accepted range: the design model and a short run either work (a run
            # that stops says why) or are refused by name (no overflow, no linear-algebra error)
            yield Case(
                "parameters",
                f"{field.name}={value:g}, then used",
                lambda f=field.name, v=value: (
                    torsional_design_model(p.replace(**{f: v})),
                    simulate(p.replace(**{f: v}), t_end=2.0),
                ),
                None,
                lambda result: (result[1].status == "ok") == result[1].success,
            )
    yield Case("parameters", "n=1e30", lambda: p.replace(n=10**30), "n")
    yield Case("parameters", "n=2.5", lambda: p.replace(n=2.5), "n")
    yield Case("parameters", "unknown field", lambda: p.replace(omega=6.0), "omega")
    yield Case("parameters", "gamma=0 is valid", lambda: p.replace(gamma=0.0), None, lambda r: r.gamma == 0.0)


def _rig_text() -> str:
    from stickslip_ctrl.rig import example_rig_path

    return example_rig_path().read_text(encoding="utf-8")


def _rig_with(line_key: str, new_line: str | None):
    from stickslip_ctrl.rig import read_rig

    lines = _rig_text().splitlines()
    out = []
    for line in lines:
        if line.split("=")[0].strip() == line_key:
            if new_line is not None:
                out.append(new_line)
        else:
            out.append(line)
    return read_rig("\n".join(out), source="probe.toml")


def _rig_cases(folder: Path):
    from stickslip_ctrl.rig import load_rig

    for field in dataclasses.fields(PhysicalDrillingSystem):
        key = field.name
        yield Case("rig files", f"missing {key}", lambda k=key: _rig_with(k, None), key)
        yield Case("rig files", f"{key} a string", lambda k=key: _rig_with(k, f'{k} = "x"'), key)
        for bad in ("-1.0", "0.0", "1e-300", "1e308", "nan"):
            if key in ("D", "mu", "xi") and bad == "0.0":
                continue
            yield Case("rig files", f"{key} = {bad}", lambda k=key, b=bad: _rig_with(k, f"{k} = {b}"), "probe.toml")
    yield Case("rig files", "unknown key", lambda: _rig_with("n", "n = 4\nsurprise = 1"), "surprise")
    yield Case("rig files", "not TOML", lambda: _rig_with("n", "n = = 4"), "TOML")
    for name, data in {
        "binary": bytes(range(256)),
        "latin-1": "name = 'caf\xe9'".encode("latin-1"),
        "utf-16 with BOM": _rig_text().encode("utf-16"),
        "utf-8 with BOM": _rig_text().encode("utf-8-sig"),
        "empty": b"",
    }.items():
        path = folder / f"{name}.toml"
        path.write_bytes(data)
        good = "BOM" in name
        yield Case(
            "rig files",
            name,
            lambda p=path: load_rig(p),
            None if good else str(path),
            (lambda r: r.params.omega0 > 0) if good else None,
        )
    yield Case("rig files", "no such file", lambda: load_rig(folder / "absent.toml"), "absent.toml")
    yield Case("rig files", "a folder", lambda: load_rig(folder), str(folder))


def _design_cases():
    p = besselink2016()
    for name, bad in [("nan", math.nan), ("-1", -1.0), ("0", 0.0), ("'x'", "x"), ("inf", math.inf)]:
        yield Case(
            "design options",
            f"gain_limit={name}",
            lambda b=bad: design_state_feedback(p, "spectral", gain_limit=b),
            "gain_limit",
        )
    for name, bad in [("0", 0), ("-1", -1), ("1.5", 1.5), ("'a'", "a")]:
        yield Case(
            "design options",
            f"n_starts={name}",
            lambda b=bad: design_state_feedback(p, "spectral", n_starts=b),
            "n_starts",
        )
    for name, bad in [("'a'", "a"), ("-1", -1), ("1.5", 1.5), ("True", True), ("2**70", 2**70)]:
        yield Case(
            "design options",
            f"seed={name}",
            lambda b=bad: design_state_feedback(p, "spectral", seed=b, max_evaluations=5),
            "seed",
        )
    for name, bad in [("0", 0), ("-1", -1), ("'a'", "a")]:
        yield Case(
            "design options",
            f"max_evaluations={name}",
            lambda b=bad: design_state_feedback(p, "spectral", max_evaluations=b),
            "max_evaluations",
        )
    for name, bad in [("0", 0.0), ("-1", -1.0), ("nan", math.nan)]:
        yield Case(
            "design options",
            f"time_limit={name}",
            lambda b=bad: design_state_feedback(p, "spectral", time_limit=b),
            "time_limit",
        )
    yield Case("design options", "method 'fast'", lambda: design_state_feedback(p, "fast"), "method")
    yield Case("design options", "unknown option", lambda: design_state_feedback(p, "spectral", speedy=True), "speedy")
    yield Case("design options", "lmi with n_starts", lambda: design_state_feedback(p, "lmi", n_starts=3), "n_starts")
    for name, box, token in [
        ("unknown field", {"omega": (3, 9)}, "omega"),
        ("reversed", {"omega0": (9, 3)}, "omega0"),
        ("empty dict", {}, "uncertainty"),
        ("not a pair", {"omega0": 3}, "omega0"),
        ("nan bound", {"omega0": (math.nan, 9)}, "omega0"),
        ("negative v0", {"v0": (-1.0, 1.0)}, "v0"),
    ]:
        yield Case(
            "design options",
            f"uncertainty {name}",
            lambda b=box: design_state_feedback(p, "spectral", uncertainty=b, max_evaluations=5),
            token,
        )
    yield Case(
        "design options",
        "check_points=0",
        lambda: design_state_feedback(p, "spectral", uncertainty={"omega0": (5, 7)}, check_points=0),
        "check_points",
    )
    yield Case("design options", "a string target", lambda: design_state_feedback("besselink", "lmi"), "params")
    from stickslip_ctrl.synthesis import tradeoff

    yield Case("design options", "tradeoff '100'", lambda: tradeoff(p, "100"), "gain_limits")
    yield Case("design options", "tradeoff []", lambda: tradeoff(p, []), "gain_limits")
    yield Case("design options", "tradeoff [-1]", lambda: tradeoff(p, [-1.0]), "gain_limits")
    yield Case("design options", "tradeoff kind", lambda: tradeoff(p, [10.0], kind="x"), "kind")


def _simulate_cases():
    from stickslip_ctrl.analysis import torsional_design_model
    from stickslip_ctrl.simulate import (
        InitialConditions,
        LinearController,
        Scenario,
        TopDrive,
        simulate,
        state_feedback,
    )
    from stickslip_ctrl.validation import validate

    p = besselink2016()
    model = torsional_design_model(p)
    for arg in ("t_end", "output_step", "step", "event_tol"):
        for bad in (0.0, -1.0, math.nan, math.inf, "a"):
            kwargs = {"t_end": 1.0, arg: bad}
            yield Case("simulate/validate", f"simulate {arg}={bad!r}", lambda k=kwargs: simulate(p, **k), arg)
    for bad in (0, -5, 2.5, "a"):
        yield Case(
            "simulate/validate", f"max_steps={bad!r}", lambda b=bad: simulate(p, t_end=1.0, max_steps=b), "max_steps"
        )
    yield Case("simulate/validate", "t_end beyond max_steps", lambda: simulate(p, t_end=1e9), "max_steps")
    yield Case("simulate/validate", "dynamics 'fast'", lambda: simulate(p, t_end=1.0, dynamics="fast"), "dynamics")
    yield Case("simulate/validate", "controller a dict", lambda: simulate(p, t_end=1.0, controller={}), "controller")
    yield Case(
        "simulate/validate", "initial a list of 3", lambda: simulate([p, p], t_end=1.0, initial=[None] * 3), "initial"
    )
    yield Case("simulate/validate", "empty batch", lambda: simulate([], t_end=1.0), "params")
    yield Case("simulate/validate", "params a dict", lambda: simulate({}, t_end=1.0), "params")
    yield Case("simulate/validate", "top_drive a tuple", lambda: simulate(p, t_end=1.0, top_drive=(0, 1)), "top_drive")
    yield Case(
        "simulate/validate",
        "history too short",
        lambda: simulate(
            p, t_end=1.0, initial=InitialConditions.constant(u=0, phi=1.2, u_dot0=0, phi_dot0=0, length=0.01)
        ),
        "history",
    )
    yield Case(
        "simulate/validate",
        "backwards bit",
        lambda: simulate(
            p, t_end=1.0, initial=InitialConditions.constant(u=0, phi=1.2, u_dot0=0, phi_dot0=-10, length=2.0)
        ),
        "phi_dot0",
    )
    yield Case("simulate/validate", "F of shape (1, 3)", lambda: state_feedback(model, [[1.0, 2.0, 3.0]]), "F")
    yield Case("simulate/validate", "torque range reversed", lambda: TopDrive((5.0, 1.0)), "torque_range")
    yield Case("simulate/validate", "torque range a number", lambda: TopDrive(5.0), "torque_range")
    yield Case("simulate/validate", "rate limit 0", lambda: TopDrive(rate_limit=0.0), "rate_limit")
    yield Case(
        "simulate/validate",
        "controller with 5 states",
        lambda: LinearController(
            A=np.eye(5), B=np.zeros((5, 3)), C=np.zeros((1, 5)), D=np.zeros((1, 3)), feedforward=0.0
        ),
        "states",
    )
    yield Case(
        "simulate/validate",
        "a blown-up gain",
        lambda: simulate(p, t_end=20.0, controller=state_feedback(model, [[1e3] * 4])),
        None,
        lambda r: r.status == "diverged" and not r.success,
    )
    yield Case("simulate/validate", "scenario 'fig99'", lambda: validate(p, None, "fig99"), "scenario")
    yield Case("simulate/validate", "scenario switch_on -1", lambda: Scenario("x", switch_on=-1.0), "switch_on")
    yield Case("simulate/validate", "baseline 'zero'", lambda: validate(p, None, "fig3", baseline="zero"), "baseline")
    yield Case("simulate/validate", "validate t_end 10", lambda: validate(p, None, "fig3", t_end=10.0), "t_end")
    yield Case("simulate/validate", "validate design a string", lambda: validate(p, "F", "fig8"), "design")
    yield Case("simulate/validate", "validate a bare gain (1, 3)", lambda: validate(p, np.ones((1, 3)), "fig8"), "gain")
    yield Case(
        "simulate/validate",
        "paper Theorem 1 gain",
        lambda: validate(p, __import__("stickslip_ctrl.synthesis", fromlist=["x"]).paper_gains()["F_theorem1"], "fig8"),
        None,
        lambda r: r.status == "diverged" and not r.stick_slip_eliminated,
    )


def _dde_cases():
    good = LinearDDE(-np.eye(2), [(0.5 * np.eye(2), 1.0)])
    for name, a0 in [
        ("non-square", np.ones((2, 3))),
        ("nan", np.array([[math.nan]])),
        ("empty", np.zeros((0, 0))),
        ("complex", np.eye(2) * 1j),
        ("3-D", np.ones((2, 2, 2))),
        ("a string", "A"),
    ]:
        yield Case("LinearDDE and roots", f"A0 {name}", lambda a=a0: LinearDDE(a, []), "A0")
    for name, delays in [
        ("negative delay", [(np.eye(2), -1.0)]),
        ("nan delay", [(np.eye(2), math.nan)]),
        ("inf delay", [(np.eye(2), math.inf)]),
        ("wrong shape", [(np.eye(3), 1.0)]),
        ("not pairs", [np.eye(2)]),
        ("a string delay", [(np.eye(2), "1")]),
    ]:
        yield Case("LinearDDE and roots", f"delays {name}", lambda d=delays: LinearDDE(np.eye(2), d), "delays")
    for name, kwargs in [
        ("real_min nan", {"real_min": math.nan}),
        ("count 0", {"count": 0}),
        ("count 1.5", {"count": 1.5}),
        ("tol 0", {"tol": 0.0}),
        ("tol 2", {"tol": 2.0}),
        ("max_nodes 1", {"max_nodes": 1}),
        ("initial_nodes 1", {"initial_nodes": 1}),
    ]:
        token = next(iter(kwargs))
        yield Case("LinearDDE and roots", name, lambda k=kwargs: characteristic_roots(good, **k), token)
    yield Case("LinearDDE and roots", "real_min -1e6", lambda: characteristic_roots(good, real_min=-1e6), "real_min")
    A0 = np.array([[-1.0, 0, 0, 0], [0, 1, 0, 0], [0, 0, -10, -4], [0, 0, 4, -10]])
    A1 = np.array([[3.0, 3, 3, 3], [0, -1.5, 0, 0], [0, 0, 3, -5], [0, 5, 5, 5]])
    yield Case(
        "LinearDDE and roots",
        "full-rank real_min -25",
        lambda: characteristic_roots(LinearDDE(A0, [(A1, 1.0)]), real_min=-25),
        "real_min",
    )
    yield Case(
        "LinearDDE and roots",
        "delay 1e6",
        lambda: characteristic_roots(LinearDDE(-np.eye(2), [(0.5 * np.eye(2), 1e6)]), count=2),
        "delay",
    )
    yield Case("LinearDDE and roots", "not a LinearDDE", lambda: characteristic_roots(np.eye(2)), "sys")
    # a closed form: x' = -x + 0.5 x(t - 1) has a real root with s + 1 = 0.5 exp(-s)
    yield Case(
        "LinearDDE and roots",
        "scalar closed form",
        lambda: characteristic_roots(LinearDDE(np.array([[-1.0]]), [(np.array([[0.5]]), 1.0)]), count=1),
        None,
        lambda r: abs(r.roots[0] + 1 - 0.5 * np.exp(-r.roots[0])) < 1e-10,
    )


def _design_file_cases(folder: Path):
    from stickslip_ctrl.jobs.cli import main
    from stickslip_ctrl.synthesis import StateFeedbackDesign

    lmi = design_state_feedback(besselink2016(), "lmi")
    base = json.loads(lmi.to_json())
    edits = {
        "alpha 'fast'": (lambda d: d.update(alpha="fast"), "alpha"),
        "unknown key": (lambda d: d.update(surprise=1), "surprise"),
        "F (1, 3)": (lambda d: d.update(F=[[1.0, 2.0, 3.0]]), "F"),
        "F with nan": (lambda d: d.update(F=[[1.0, 2.0, 3.0, None]]), "F"),
        "no F": (lambda d: d.pop("F"), "F"),
        "no certificate": (lambda d: d.pop("certificate"), "certificate"),
        "certificate without S": (lambda d: d["certificate"].pop("S"), "certificate.S"),
        "certificate S (1, 1)": (lambda d: d["certificate"].update(S=[[1.0]]), "certificate.S"),
        "converged 'yes'": (lambda d: d.update(converged="yes"), "converged"),
        "evaluations -1": (lambda d: d.update(evaluations=-1), "evaluations"),
        "schema other": (lambda d: d.update(schema="x"), "schema"),
        "schema version 99": (lambda d: d.update(schema_version=99), "version"),
        "kind other": (lambda d: d.update(kind="pid"), "kind"),
        "parameters unknown field": (lambda d: d["parameters"].update(omega=1.0), "parameters"),
        "parameters bad value": (lambda d: d["parameters"].update(omega0=-1.0), "omega0"),
        "certified_c a number": (lambda d: d.update(certified_c=3.0), "certified_c"),
        "method a number": (lambda d: d.update(method=3), "method"),
    }
    for name, (edit, token) in edits.items():
        data = json.loads(json.dumps(base))
        edit(data)
        text = json.dumps(data)
        yield Case("design files", f"from_json: {name}", lambda t=text: StateFeedbackDesign.from_json(t), token)
        path = folder / f"design-{len(name)}-{abs(hash(name)) % 10**6}.json"
        path.write_text(text)
        yield Case(
            "design files",
            f"--gain: {name}",
            lambda q=path: main(["sweep", "--gain", str(q), "--grid", "omega0=6", "--out", str(folder / "never")]),
            str(path),
        )
    yield Case(
        "design files",
        "--gain not JSON",
        lambda: main(["sweep", "--gain", __file__, "--grid", "omega0=6", "--out", str(folder / "never")]),
        "not JSON",
    )
    yield Case(
        "design files",
        "--gain missing",
        lambda: main(
            ["sweep", "--gain", str(folder / "absent.json"), "--grid", "omega0=6", "--out", str(folder / "never")]
        ),
        "absent.json",
    )
    yield Case(
        "design files",
        "round trip",
        lambda: StateFeedbackDesign.from_json(lmi.to_json()),
        None,
        lambda d: np.array_equal(d.F, lmi.F),
    )


def _sweep_cli_cases(folder: Path):
    from stickslip_ctrl.jobs.cli import main

    out = str(folder / "sweep")
    cases = {
        "no design": (["sweep", "--grid", "omega0=6", "--out", out], "--design"),
        "unknown design": (["sweep", "--design", "fast", "--grid", "omega0=6", "--out", out], "--design"),
        "grid and samples": (
            ["sweep", "--design", "open", "--grid", "omega0=6", "--samples", "3", "--bounds", "v0=1:2", "--out", out],
            "both",
        ),
        "neither": (["sweep", "--design", "open", "--out", out], "neither"),
        "samples 0": (["sweep", "--design", "open", "--samples", "0", "--bounds", "v0=1:2", "--out", out], "--samples"),
        "samples without bounds": (["sweep", "--design", "open", "--samples", "3", "--out", out], "--bounds"),
        "bounds without samples": (
            ["sweep", "--design", "open", "--grid", "omega0=6", "--bounds", "v0=1:2", "--out", out],
            "--bounds",
        ),
        "workers 0": (["sweep", "--design", "open", "--grid", "omega0=6", "--workers", "0", "--out", out], "--workers"),
        "max-steps 0": (
            ["sweep", "--design", "open", "--grid", "omega0=6", "--max-steps", "0", "--out", out],
            "--max-steps",
        ),
        "empty out": (["sweep", "--design", "open", "--grid", "omega0=6", "--out", " "], "--out"),
        "grid twice": (
            ["sweep", "--design", "open", "--grid", "omega0=5", "--grid", "omega0=6", "--out", out],
            "twice",
        ),
        "bounds twice": (
            ["sweep", "--design", "open", "--samples", "2", "--bounds", "v0=1:2", "--bounds", "v0=2:3", "--out", out],
            "twice",
        ),
        "grid malformed": (["sweep", "--design", "open", "--grid", "omega0=3:9", "--out", out], "omega0=3:9"),
        "grid unknown field": (["sweep", "--design", "open", "--grid", "omega=6", "--out", out], "omega"),
        "grid count huge": (["sweep", "--design", "open", "--grid", "omega0=3:9:1000000000000", "--out", out], "count"),
        "bounds reversed": (["sweep", "--design", "open", "--samples", "2", "--bounds", "v0=2:1", "--out", out], "v0"),
        "t-end too short": (["sweep", "--design", "open", "--grid", "omega0=6", "--t-end", "5", "--out", out], "t_end"),
        "seed -1": (
            ["sweep", "--design", "open", "--samples", "2", "--bounds", "v0=1:2", "--seed", "-1", "--out", out],
            "seed",
        ),
        "rig missing": (
            ["sweep", "--design", "open", "--grid", "omega0=6", "--rig", str(folder / "absent.toml"), "--out", out],
            "absent.toml",
        ),
        "robust-bounds unknown": (
            ["sweep", "--design", "robust", "--robust-bounds", "omega=1:2", "--grid", "omega0=6", "--out", out],
            "omega",
        ),
        "design without method": (["design", "--out", out], "--method"),
        "design unknown method": (["design", "--method", "fast", "--out", out], "--method"),
        "compare workers 0": (["compare", "--workers", "0", "--out", out], "--workers"),
        "reproduce format": (["reproduce", "--format", "gif", "--out", out], "--format"),
    }
    for name, (argv, token) in cases.items():
        yield Case("sweep CLI", name, lambda a=argv: main(a), token)


def _fault_cases(folder: Path):
    import pandas as pd

    from stickslip_ctrl.robustness import sweep

    out = folder / "faults"
    kwargs = dict(grid={"omega0": [5.0, 6.0]}, workers=1, progress=False, out=out, chunk_size=1)

    def first():
        return sweep({"open": None}, **kwargs)

    def resumed():
        return sweep({"open": None}, **kwargs)

    def edited():
        chunk = out / "chunks" / "chunk-00000.parquet"
        frame = pd.read_parquet(chunk)
        frame.loc[0, "stick_slip_eliminated"] = True
        frame.to_parquet(chunk, index=False)
        import warnings

        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            return sweep({"open": None}, **kwargs)

    def corrupted():
        (out / "chunks" / "chunk-00001.parquet").write_bytes(b"garbage")
        import warnings

        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            return sweep({"open": None}, **kwargs)

    def other_sweep():
        return sweep({"open": None}, grid={"omega0": [4.0]}, workers=1, progress=False, out=out)

    def live_lock():
        import os
        import socket

        (out / "sweep.lock").write_text(json.dumps({"pid": os.getppid(), "host": socket.gethostname()}))
        try:
            return sweep({"open": None}, **kwargs)
        finally:
            (out / "sweep.lock").unlink(missing_ok=True)

    yield Case("faults", "first run", first, None, lambda r: r.chunks_run == 2)
    yield Case("faults", "resume", resumed, None, lambda r: r.chunks_reused == 2)
    yield Case(
        "faults",
        "edited chunk recomputed",
        edited,
        None,
        lambda r: r.chunks_run == 1 and not r.table.stick_slip_eliminated.any(),
    )
    yield Case("faults", "corrupted chunk recomputed", corrupted, None, lambda r: r.chunks_run == 1)
    yield Case("faults", "another sweep in the folder", other_sweep, "different sweep")
    yield Case("faults", "a live lock", live_lock, "in use by another sweep")
    yield Case(
        "faults",
        "out is a file",
        lambda: sweep({"open": None}, grid={"omega0": [6.0]}, workers=1, progress=False, out=__file__),
        "is a file",
    )


def cases(folder: Path):
    yield from _params_cases()
    yield from _rig_cases(folder)
    yield from _design_cases()
    yield from _simulate_cases()
    yield from _dde_cases()
    yield from _design_file_cases(folder)
    yield from _sweep_cli_cases(folder)
    yield from _fault_cases(folder)


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--list", action="store_true", help="print every case and its outcome")
    args = parser.parse_args(argv)
    tally, per_category, notable = Counter(), {}, []
    with tempfile.TemporaryDirectory() as tmp:
        for case in cases(Path(tmp)):
            outcome = judge(case)
            tally[outcome] += 1
            per_category.setdefault(case.category, Counter())[outcome] += 1
            if args.list or outcome not in ("clear", "ok"):
                notable.append(f"  {case.category} / {case.name}: {outcome}")
    print(f"{sum(tally.values())} cases")
    for category, counts in per_category.items():
        print(f"  {category}: " + ", ".join(f"{k} {v}" for k, v in sorted(counts.items())))
    print(
        "tally: "
        + ", ".join(f"{k} {tally[k]}" for k in ("clear", "ok", "unclear", "deep traceback", "silent", "wrong", "hang"))
    )
    if notable:
        print("cases not clear or ok:" if not args.list else "every case:")
        print("\n".join(notable))
    return 0


if __name__ == "__main__":
    sys.exit(main())
