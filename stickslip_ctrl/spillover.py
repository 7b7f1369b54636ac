"""Spillover: every law checked on a string with more than one mode.

A design made on the one-mode model (32)-(34) puts its loop crossover where the real string has
its second and third torsional modes (:func:`~stickslip_ctrl.string.string_modes`). :func:`spillover`
checks each law on the rig's ``N``-element strings (:func:`~stickslip_ctrl.string.string_chain`)
beside the one-mode model, twice:

* linearly: the abscissa of the law's loop on the averaged string model
  (:func:`~stickslip_ctrl.analysis.string_model.string_design_model`, the loop of
  :func:`~stickslip_ctrl.drive_loop.drive_loop`, the neutral rotation left out);
* on the full model: the fraction of the benchmark box (a grid of
  :func:`~stickslip_ctrl.robustness.benchmark_box`) where the run on that string ends stick-slip,
  every run judged by :func:`~stickslip_ctrl.verdict.judge_run` with its reasons counted
  (:func:`~stickslip_ctrl.frontier.verdict_counts`).

``elements = 1`` is the paper's string (the rig's lumping), so each row compares like with like.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field

import numpy as np

from .errors import ArgumentError, ArgumentTypeError
from .simulate import SCENARIOS

__all__ = [
    "Spillover",
    "spillover",
    "string_design",
    "DEFAULT_ELEMENTS",
    "QUICK_ELEMENTS",
    "DESIGN_ELEMENTS",
    "loop_on_string",
]

#: the strings every law is checked on (1: the paper's)
DEFAULT_ELEMENTS = (1, 10, 20)
#: a quick check's
QUICK_ELEMENTS = (1, 10)
#: the left edge of :meth:`Spillover.figure`: the roots near the string's modes, not the delay's far chain
FIGURE_REAL_MIN = -6.0
#: the strings :func:`string_design` designs on (the first the nominal, the rest must hold too)
DESIGN_ELEMENTS = (10, 20)


def string_design(rig, model=None):
    """The package's law for a string with more than one mode: a static gain on the top drive's
    angle, speed and torque, designed on the rig's :data:`DESIGN_ELEMENTS`-element strings
    (:func:`~stickslip_ctrl.synthesis.surface.design_on_string`).

    Parameters
    ----------
    rig : Rig
        A rig with a ``[string]`` table.
    model : TorsionalDesignModel, optional
        Its design model (default computed).

    Returns
    -------
    (str, FixedOrderDesign)
        A name for tables and the design (its ``law(model)`` the simulator's law).
    """
    from .analysis import torsional_design_model
    from .string import string_chain
    from .synthesis.surface import design_on_string

    model = torsional_design_model(rig.params) if model is None else model
    first, *rest = (string_chain(rig, n) for n in DESIGN_ELEMENTS)
    design = design_on_string(model, first, strings=rest)
    return f"surface gains on the {DESIGN_ELEMENTS[0]}-element string", design


@dataclass(frozen=True)
class Spillover:
    """The outcome of :func:`spillover`.

    Attributes
    ----------
    table : pandas.DataFrame
        One row per law and string: ``law``, ``elements``, ``abscissa`` (the linear loop's; NaN
        with ``abscissa_status`` saying why when it could not be computed), ``points``,
        ``eliminated`` (the fraction of the grid where the full model's run ends stick-slip) and a
        count per verdict reason.
    roots : dict
        ``(law, elements) -> `` the loop's rightmost roots (scaled), for :meth:`figure`.
    sweeps : dict
        ``elements -> SweepResult``.
    modes : dict
        ``elements -> StringModes`` (:func:`~stickslip_ctrl.string.string_modes`) of each string.
    """

    table: object
    roots: dict = field(repr=False)
    sweeps: dict = field(repr=False)
    modes: dict = field(default_factory=dict, repr=False)

    def figure(self):
        """The closed-loop spectra on each string (a panel per law): the one-mode model's roots
        against the longer strings' right of :data:`FIGURE_REAL_MIN`, the imaginary axis marked.

        Returns
        -------
        matplotlib.figure.Figure
        """
        from matplotlib.figure import Figure

        laws = list(dict.fromkeys(law for law, _ in self.roots))
        columns = min(3, max(1, len(laws)))
        rows = math.ceil(len(laws) / columns)
        fig = Figure(figsize=(4.0 * columns, 3.4 * rows))
        axes = np.atleast_1d(fig.subplots(rows, columns, squeeze=False)).ravel()
        markers = {1: "o", 10: "x", 20: "+"}
        for ax, law in zip(axes, laws, strict=False):
            for (name, elements), roots in self.roots.items():
                shown = roots[roots.real > FIGURE_REAL_MIN] if name == law else roots[:0]
                if shown.size:
                    ax.plot(shown.real, shown.imag, markers.get(elements, "."), label=f"N = {elements}", ms=5)
            ax.axvline(0.0, color="k", lw=0.6)
            ax.set_xlim(left=FIGURE_REAL_MIN)
            ax.set_title(law, fontsize=9)
            ax.set_xlabel("Re s")
            ax.set_ylabel("Im s")
            ax.legend(fontsize=7)
        for ax in axes[len(laws) :]:
            ax.set_visible(False)
        fig.suptitle("Closed-loop roots on the one-mode and the N-element string")
        fig.tight_layout()
        return fig

    def markdown(self) -> list[str]:
        """The table as Markdown: per law and string the linear abscissa and the fraction ended.

        Returns
        -------
        list of str
        """
        strings = sorted(set(self.table["elements"]))
        points = int(self.table["points"].iloc[0]) if len(self.table) else 0
        lines = [
            f"The {n}-element string's first torsional modes {_listed(m.torsional)} rad/s, axial "
            f"{_listed(m.axial)} rad/s."
            for n, m in sorted(self.modes.items())
        ]
        lines += [
            "",
            f"Loop abscissa (linear, averaged string model) and fraction of {points} points of the box where the "
            "full model on the string ends stick-slip:",
            "",
            "| law | " + " | ".join(f"N = {n}" for n in strings) + " |",
            "|---|" + "---|" * len(strings),
        ]
        for law, group in self.table.groupby("law", sort=False):
            cells = []
            for n in strings:
                row = group[group["elements"] == n].iloc[0]
                abscissa = f"{row['abscissa']:+.3f}" if math.isfinite(row["abscissa"]) else row["abscissa_status"]
                cells.append(f"{abscissa}, {row['eliminated']:.0%}")
            lines.append(f"| {law} | " + " | ".join(cells) + " |")
        return [*lines, ""]


def _listed(frequencies, count: int = 3) -> str:
    return ", ".join(f"{w:.3g}" for w in frequencies[:count])


def loop_on_string(model, law, string):
    """The linear loop of ``law`` on ``string`` and its rotation, for an abscissa or a spectrum.

    Parameters
    ----------
    model : TorsionalDesignModel
    law : TorqueLaw
    string : StringChain or ScaledString

    Returns
    -------
    (LinearDDE, numpy.ndarray)
        The loop (:func:`~stickslip_ctrl.drive_loop.drive_loop`) and the plant's rigid rotation.
    """
    from .analysis.string_model import string_design_model
    from .drive_loop import drive_loop

    on_string = string_design_model(model, string)
    return drive_loop(model, law, string=on_string), on_string.rotation


def _linear(model, law, string, count: int):
    """``(abscissa, status, rightmost roots)`` of the law's loop on ``string``."""
    from .dde import characteristic_roots
    from .errors import NumericalError
    from .verdict import neutral_free_abscissa

    try:
        loop, rotation = loop_on_string(model, law, string)
    except ArgumentTypeError:  # a law of a kind the loop does not know (a scheduled or custom law)
        return math.nan, "no linear loop for this law", np.zeros(0, complex)
    try:
        abscissa, status = neutral_free_abscissa(loop, rotation).abscissa, "ok"
    except (NumericalError, ArithmeticError) as exc:
        abscissa, status = math.nan, f"not computed: {exc}"
    try:
        roots = characteristic_roots(loop, count=count).roots
    except NumericalError as exc:  # the figure shows what was found
        partial = getattr(exc, "partial", None)
        roots = np.zeros(0, complex) if partial is None else np.asarray(getattr(partial, "roots", partial))
    return abscissa, status, roots


def spillover(
    rig,
    laws: dict | None = None,
    *,
    elements=None,
    quick: bool = False,
    grid: dict | None = None,
    start: str = "fig3",
    t_end: float = 200.0,
    top_drive=None,
    roots: int = 12,
    out=None,
    workers: int | None = None,
    progress: bool = False,
) -> Spillover:
    """Every law on the rig's ``N``-element strings beside the one-mode model (module docstring).

    Parameters
    ----------
    rig : Rig
        A rig with ``[physical]`` and ``[string]`` tables (:func:`~stickslip_ctrl.string.string_chain`).
    laws : dict, optional
        Name -> anything :func:`~stickslip_ctrl.robustness.sweep` takes (default the baselines and
        the paper's designs on the rig, as the frontiers').
    elements : sequence of int, optional
        The strings (default :data:`DEFAULT_ELEMENTS`, or :data:`QUICK_ELEMENTS` with ``quick``).
    quick : bool
        Fewer strings and a 4 x 4 grid where they are not given.
    grid : dict, optional
        Field -> values (default the benchmark box at 7 x 7 points).
    start : {"fig3", "nominal"}
    t_end : float
        The horizon of every run.
    top_drive : TopDrive, optional
        The machine of every run (default unlimited; :attr:`Rig.top_drive` for the rig's own).
    roots : int
        How many rightmost roots of each loop :meth:`Spillover.figure` shows.
    out : str or path, optional
        A folder for the sweeps' resumable chunks.
    workers : int, optional
    progress : bool

    Returns
    -------
    Spillover

    Raises
    ------
    ArgumentError
        A rig without a string, a bad element count, an unknown start.
    """
    import pandas as pd

    from .analysis import torsional_design_model
    from .frontier import _default_laws, box_grid, box_sweeps, verdict_counts
    from .simulate import as_law
    from .string import string_chain, string_modes

    if start not in ("fig3", "nominal"):
        raise ArgumentError(f"start must be 'fig3' or 'nominal', got {start!r}")
    elements = (QUICK_ELEMENTS if quick else DEFAULT_ELEMENTS) if elements is None else tuple(elements)
    chains = {n: string_chain(rig, n) for n in elements}
    params = rig.params
    model = torsional_design_model(params)
    laws = _default_laws(params) if laws is None else laws
    grid = box_grid(params, 4 if quick else 7) if grid is None else grid
    drive = {} if top_drive is None else {"top_drive": top_drive}
    cases = {n: (f"string-{n}", dataclasses.replace(SCENARIOS[start], string=c, **drive)) for n, c in chains.items()}
    sweeps = box_sweeps(params, laws, cases, grid=grid, t_end=t_end, out=out, workers=workers, progress=progress)
    rows, spectra = [], {}
    for n, result in sweeps.items():
        chain = chains[n]
        for name, group in result.table.groupby("design", sort=False):
            law = as_law(laws[name], model)
            abscissa, status, spectrum = _linear(model, law, chain, roots)
            spectra[(name, n)] = spectrum
            rows.append(
                {"law": name, "elements": n, "abscissa": abscissa, "abscissa_status": status, **verdict_counts(group)}
            )
    modes = {n: string_modes(rig, n) for n in elements}
    return Spillover(table=pd.DataFrame.from_records(rows), roots=spectra, sweeps=sweeps, modes=modes)
