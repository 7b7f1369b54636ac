"""Every public callable that takes ``**kwargs`` rejects an unknown keyword with a TypeError naming it.

In the spirit of python-control's ``control/tests/kwargs_test.py``: the public callables are found
by walking the package, so a new one with ``**kwargs`` fails this test until it is listed below
with a minimal valid call.
"""

import importlib
import inspect
import pkgutil

import numpy as np
import pytest

import stickslip_ctrl
from stickslip_ctrl.analysis import torsional
from stickslip_ctrl.jobs import MOVED

#: the jobs' old module paths, which only re-export and warn
SHIMS = {f"stickslip_ctrl.{name}" for name in MOVED}


def _public_callables_with_kwargs():
    found = {}
    for info in pkgutil.walk_packages(stickslip_ctrl.__path__, "stickslip_ctrl."):
        if any(part.startswith("_") for part in info.name.split(".")) or info.name in SHIMS:
            continue
        module = importlib.import_module(info.name)
        for name in getattr(module, "__all__", []):
            obj = getattr(module, name)
            members = [obj]
            if inspect.isclass(obj):
                members = [getattr(obj, a) for a, v in vars(obj).items() if callable(v) and not a.startswith("_")]
            for member in members:
                try:
                    parameters = inspect.signature(member).parameters.values()
                except (TypeError, ValueError):
                    continue
                if any(p.kind is p.VAR_KEYWORD for p in parameters):
                    found[f"{member.__module__}.{member.__qualname__}"] = member
    return found


def _calls(params, model):
    """A minimal valid call of each, as a function of the extra keywords."""
    from stickslip_ctrl.simulate import SCENARIOS, open_loop
    from stickslip_ctrl.synthesis.robust import as_uncertainty

    box = as_uncertainty(params, {"omega0": (4.0, 6.0)})
    start_F, start_G = [np.zeros((1, 4))], [np.zeros((4, 2))]
    return {
        "stickslip_ctrl.analysis.torsional.torsional_design_model": lambda **kw: torsional.torsional_design_model(
            params, **kw
        ),
        "stickslip_ctrl.analysis.torsional.averaged_torques": lambda **kw: torsional.averaged_torques(
            params, 1.0, **kw
        ),
        "stickslip_ctrl.analysis.torsional.linearised_torsional_poles": lambda **kw: (
            torsional.linearised_torsional_poles(params, **kw)
        ),
        "stickslip_ctrl.synthesis.design.design_state_feedback": lambda **kw: stickslip_ctrl.design_state_feedback(
            params, "spectral", max_evaluations=1, **kw
        ),
        "stickslip_ctrl.synthesis.observer_design.design_output_feedback": lambda **kw: (
            stickslip_ctrl.design_output_feedback(params, max_evaluations=1, **kw)
        ),
        "stickslip_ctrl.synthesis.tradeoff.tradeoff": lambda **kw: stickslip_ctrl.synthesis.tradeoff(
            params, [10.0], max_evaluations=1, **kw
        ),
        "stickslip_ctrl.synthesis.robust.worst_case_state_feedback": lambda **kw: (
            stickslip_ctrl.synthesis.robust.worst_case_state_feedback(
                box, start_F, gain_limit=10.0, max_evaluations=1, **kw
            )
        ),
        "stickslip_ctrl.synthesis.robust.worst_case_observer": lambda **kw: (
            stickslip_ctrl.synthesis.robust.worst_case_observer(
                box, np.zeros((1, 4)), start_G, gain_limit=10.0, max_evaluations=1, **kw
            )
        ),
        "stickslip_ctrl.synthesis.spectral.minimize_feedback_abscissa": lambda **kw: (
            stickslip_ctrl.synthesis.spectral.minimize_feedback_abscissa(
                model.system, n_starts=1, max_evaluations=1, **kw
            )
        ),
        "stickslip_ctrl.simulate.scenario.Scenario.simulate": lambda **kw: SCENARIOS["fig3"].simulate(
            params, open_loop(model), t_end=1.0, **kw
        ),
        "stickslip_ctrl.synthesis.spectral.minimize_observer_abscissa": lambda **kw: (
            stickslip_ctrl.synthesis.spectral.minimize_observer_abscissa(
                model.system, n_starts=1, max_evaluations=1, **kw
            )
        ),
    }


def test_every_public_kwargs_callable_is_covered(params, model):
    assert sorted(_public_callables_with_kwargs()) == sorted(_calls(params, model))


@pytest.mark.parametrize("name", sorted(_public_callables_with_kwargs()))
def test_an_unknown_keyword_is_a_type_error_naming_it(name, params, model):
    call = _calls(params, model)[name]
    with pytest.raises(TypeError, match="not_an_option"):
        call(not_an_option=1)


def test_the_design_methods_accept_every_option_of_their_solvers(params):
    # the options are read from the solvers' signatures: one from each layer is accepted
    design = stickslip_ctrl.design_state_feedback(
        params, "spectral", n_starts=1, max_evaluations=20, polish=1, bfgs_max_iter=5, sampling_max_iter=2, tol=1e-8
    )
    assert design.evaluations <= 20 + 2  # the budget held (each run may finish its line search step)


def test_search_keywords_do_not_apply_to_the_lmi_and_contradictions_are_errors(params):
    with pytest.raises(ValueError, match="gain_limit.*spectral"):
        stickslip_ctrl.design_state_feedback(params, "lmi", gain_limit=100.0)
    with pytest.raises(ValueError, match="not both"):
        stickslip_ctrl.design_state_feedback(params, "spectral", starts=[np.zeros((1, 4))], n_starts=2)
    with pytest.raises(ValueError, match="not both"):
        stickslip_ctrl.design_state_feedback(params, "spectral", starts=[np.zeros((1, 4))], start_from_lmi=False)
    lmi = stickslip_ctrl.design_state_feedback(params, "lmi")
    with pytest.raises(ValueError, match="not both"):
        stickslip_ctrl.design_output_feedback(params, state_feedback=lmi, state_feedback_method="lmi")


def test_renamed_public_names_still_work_with_a_deprecation_warning(params, model):
    from stickslip_ctrl import synthesis
    from stickslip_ctrl.simulate import OpenLoop, fig3_initial_conditions, simulate

    with pytest.warns(DeprecationWarning, match="state_and_error_loop"):
        old = synthesis.closed_loop_43
    assert old is synthesis.state_and_error_loop
    init, ctrl = fig3_initial_conditions(params, model), OpenLoop(model.feedforward)
    with pytest.warns(DeprecationWarning, match="dynamics"):
        before = simulate(params, t_end=1.0, controller=ctrl, initial=init, model="averaged")
    after = simulate(params, t_end=1.0, controller=ctrl, initial=init, dynamics="averaged")
    assert np.array_equal(before.data, after.data, equal_nan=True)
