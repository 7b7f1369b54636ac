"""Write ``controller_reference.npz``: the simulator's results for its three pre-2026-12-16 controller
kinds (the rig's speed loop, state feedback, the observer (42)), produced by the kernel *before* the
general linear controller replaced its special cases (commit 8430aee). ``tests/test_controllers.py``
checks that the general controller reproduces them to 1e-9.

The delay solve of (15) in that kernel carries the later changes of its arithmetic, which are
independent of the controller (``controller_reference_8430aee.patch``): the Hermite value and
derivatives of today's ``hermite_jet``, Newton's end after a correction whose error bound is below
rounding, applied without a confirming evaluation (``_newton_done``), and its start predicted to
second order from the previous solve (``_predicted_delay``). They move a result at rounding level
only, but 60 s of stick-slip amplify that to up to 4e-7 in ``u``, so the reference must be computed with
the same delay solve as the kernel under test. To write it::

    git worktree add /tmp/ref 8430aee && cd /tmp/ref && git apply <this directory>/controller_reference_8430aee.patch
    PYTHONPATH=/tmp/ref python <this directory>/make_controller_reference.py

Run it only to record a deliberate change of the simulator's results, and say so in the commit."""

from pathlib import Path

import numpy as np

from stickslip_ctrl import besselink2016
from stickslip_ctrl.analysis import torsional_design_model
from stickslip_ctrl.simulate import fig3_initial_conditions, observer_feedback, open_loop, simulate, state_feedback
from stickslip_ctrl.synthesis import paper_gains

FIELDS = ("u", "phi", "phi_dot", "theta", "theta_dot", "torque")


def scenarios():
    p = besselink2016()
    model = torsional_design_model(p)
    gains = paper_gains()
    F, G = gains["F_spectral"], gains["G_spectral"]
    return (
        p,
        model,
        {
            "speed_loop": open_loop(model),
            "state_feedback": state_feedback(model, F),
            "observer": observer_feedback(model, F, G),
        },
    )


def run(name, controller, p, model):
    r = simulate(p, t_end=60.0, controller=controller, initial=fig3_initial_conditions(p, model), output_step=0.5)
    data = {f"{name}/{f}": getattr(r, f) for f in FIELDS}
    data[f"{name}/xhat"] = r.xhat
    data[f"{name}/final_state"] = r.final_state
    data[f"{name}/stick"] = r.events.torsional_stick
    data[f"{name}/axial_stick"] = r.events.axial_stick
    data[f"{name}/status"] = np.array(r.status)
    return data


if __name__ == "__main__":
    import stickslip_ctrl.simulate

    if hasattr(stickslip_ctrl.simulate, "LinearController"):
        raise SystemExit(
            f"{stickslip_ctrl.simulate.__file__} has the general linear controller: run this "
            "script with the patched 8430aee tree first on PYTHONPATH (see its docstring)"
        )
    p, model, controllers = scenarios()
    data = {}
    for name, controller in controllers.items():
        data.update(run(name, controller, p, model))
    np.savez(Path(__file__).with_name("controller_reference.npz"), **data)
    print(sorted(data))
