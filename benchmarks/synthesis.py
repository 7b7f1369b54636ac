"""Benchmark: controller synthesis on the default parameters (issue targets in brackets).

Run: python benchmarks/synthesis.py
"""

import time

import numpy as np

from stickslip_ctrl import besselink2016, design_output_feedback, design_state_feedback
from stickslip_ctrl.analysis import torsional_design_model
from stickslip_ctrl.dde import spectral_abscissa
from stickslip_ctrl.synthesis import paper_gains


def main():
    params = besselink2016()
    model = torsional_design_model(params)  # the averaging analysis, not timed below

    start = time.perf_counter()
    lmi = design_state_feedback(params, "lmi")
    print(f"LMI (Theorem 1): {time.perf_counter() - start:.2f} s [<= 10 s]; alpha* = {lmi.certificate.alpha:.4f}, "
          f"||F|| bound {lmi.certificate.objective:.1f} (||F|| = {np.linalg.norm(lmi.F):.1f}), "
          f"max eig of (37) {lmi.certificate.max_eigenvalue:.2e}, alpha(F) = {lmi.spectral_abscissa:.4f}, "
          f"domain level {lmi.domain_level:.4f}; F = {np.array2string(lmi.F[0], precision=2)}")

    start = time.perf_counter()
    sf = design_state_feedback(params, "spectral")
    print(f"spectral state feedback: {time.perf_counter() - start:.2f} s [<= 60 s]; alpha(F) = "
          f"{sf.spectral_abscissa:.4f} [<= -1.30; paper -1.3029]; F = {np.array2string(sf.F[0], precision=2)}")

    start = time.perf_counter()
    of = design_output_feedback(params, state_feedback_options={"starts": [sf.F]})
    observer_seconds = of.optimizer.seconds
    print(f"spectral observer: {observer_seconds:.2f} s [<= 60 s]; beta(G) = {of.beta:.4f} [<= -3.29; paper -3.2955]; "
          f"G = {np.array2string(of.G.ravel(), precision=2)} (whole output-feedback call "
          f"{time.perf_counter() - start:.2f} s)")

    gains = paper_gains()
    print("paper's printed gains on this design model (c = %.5f):" % model.c)
    print(f"  -F_opt of (50): alpha = {spectral_abscissa(model.system.with_state_feedback(gains['F_spectral'])):.4f} "
          "(paper -1.3029)")
    print(f"  G_opt of (50):  beta  = {spectral_abscissa(model.system.observer_error(gains['G_spectral'])):.4f} "
          "(paper -3.2955; sensitive to the 4th digit of c)")


if __name__ == "__main__":
    main()
