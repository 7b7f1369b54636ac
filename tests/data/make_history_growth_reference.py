"""Write ``history_growth_reference.npz``: a constant-torque run whose bit sticks for about half of
tau in [0, 60], so that the state-dependent delay grows to about 33 (12,500 steps) and the kernel's
history must grow past its initial 4,096 samples twice. Written by the kernel of commit fe85e87
(unchanged up to 6d0b421), before the kernel used borrowed (reference-count-free) views of its arrays;
``tests/test_simulate.py::test_a_history_that_outgrows_its_storage_is_reproduced`` checks that
today's kernel reproduces it to 1e-12. Run ``python tests/data/make_history_growth_reference.py``
only to record a deliberate change of the simulator's results, and say so in the commit."""

from pathlib import Path

import numpy as np

from stickslip_ctrl import besselink2016
from stickslip_ctrl.analysis import torsional_design_model
from stickslip_ctrl.simulate import OpenLoop, simulate

FIELDS = ("phi_dot", "u", "tau_n", "torque")


def run():
    params = besselink2016()
    return simulate(
        params, t_end=60.0, controller=OpenLoop(torsional_design_model(params).feedforward), output_step=0.05
    )


if __name__ == "__main__":
    result = run()
    np.savez_compressed(
        Path(__file__).parent / "history_growth_reference.npz",
        t=result.t,
        stick_time=result.stick_time,
        **{field: getattr(result, field) for field in FIELDS},
    )
