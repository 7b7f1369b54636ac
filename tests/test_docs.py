"""The public entry points have numpydoc sections, and their examples run (as doctests)."""

import doctest

import pytest

import stickslip_ctrl
from stickslip_ctrl import analysis, dde, robustness, validation
from stickslip_ctrl.simulate import simulate

ENTRY_POINTS = {
    "design_state_feedback": stickslip_ctrl.design_state_feedback,
    "design_output_feedback": stickslip_ctrl.design_output_feedback,
    "simulate": simulate,
    "validate": validation.validate,
    "sweep": robustness.sweep,
    "characteristic_roots": dde.characteristic_roots,
    "spectral_abscissa": dde.spectral_abscissa,
    "torsional_design_model": analysis.torsional_design_model,
    "besselink2016": stickslip_ctrl.besselink2016,
}
#: numpydoc sections every entry point has (a function without parameters has no Parameters section)
SECTIONS = ("Parameters", "Returns", "Raises", "Examples")


@pytest.mark.parametrize("name", sorted(ENTRY_POINTS))
def test_numpydoc_sections(name):
    doc = ENTRY_POINTS[name].__doc__
    needed = SECTIONS if name != "besselink2016" else ("Returns", "Examples")
    for section in needed:
        assert f"\n    {section}\n    {'-' * len(section)}\n" in doc, f"{name} lacks a {section} section"


@pytest.mark.slow
@pytest.mark.parametrize("name", sorted(ENTRY_POINTS))
def test_examples_run(name):
    function = ENTRY_POINTS[name]
    runner = doctest.DocTestRunner(optionflags=doctest.ELLIPSIS | doctest.NORMALIZE_WHITESPACE)
    tests = doctest.DocTestFinder().find(function, name, globs={})
    assert tests and sum(len(t.examples) for t in tests) > 0
    for test in tests:
        runner.run(test)
    result = runner.summarize(verbose=False)
    assert result.failed == 0
