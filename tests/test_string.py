"""The string from pipe data: its modes against the wave equation, its runs against the one-mode model."""

import dataclasses
import math
from pathlib import Path

import numpy as np
import pytest
from scipy.optimize import brentq

from stickslip_ctrl import besselink2016
from stickslip_ctrl.analysis import torsional_design_model
from stickslip_ctrl.analysis.string_model import string_design_model
from stickslip_ctrl.baselines import z_torque
from stickslip_ctrl.errors import ArgumentError
from stickslip_ctrl.rig import RigFileError, example_rig, example_rig_path, read_rig
from stickslip_ctrl.simulate import TopDrive, nominal_initial_conditions, simulate
from stickslip_ctrl.simulate.builders import observer_feedback
from stickslip_ctrl.string import PipeSection, string_chain, string_modes
from stickslip_ctrl.synthesis import paper_gains

REFERENCE = Path(__file__).parent / "data" / "one_element_reference.npz"


@pytest.fixture(scope="module")
def rig():
    return example_rig()


@pytest.fixture(scope="module")
def undamped(rig):
    """The example rig's string without its damping (the closed forms are the undamped string's)."""
    string = rig.string
    sections = [dataclasses.replace(s, damping_time=0.0) for s in (*string.pipe, string.collars)]
    return dataclasses.replace(rig, string=dataclasses.replace(string, pipe=tuple(sections[:-1]), collars=sections[-1]))


def bar_roots(count, f, step=0.01):
    """The first ``count`` positive roots of ``f``, bracketed on a fine grid and refined by brentq."""
    roots, x = [], step
    while len(roots) < count:
        if f(x) * f(x + step) < 0:
            roots.append(brentq(f, x, x + step, xtol=1e-14))
        x += step
    return np.array(roots)


def wave_equation_frequencies(rig, count=3):
    """The uniform pipe between the top drive's and the collars' inertias (torsional, free at both
    ends: ``(1 - a b x^2) sin x + (a + b) x cos x = 0``) and below a fixed hook with the collars'
    mass (axial: ``cos x = b x sin x``), ``x = w L / c``; rad/s."""
    pipe, collars = rig.string.pipe[0], rig.string.collars
    a, b = rig.physical.I2 / pipe.inertia, collars.inertia / pipe.inertia
    x = bar_roots(count, lambda x: (1 - a * b * x * x) * math.sin(x) + (a + b) * x * math.cos(x))
    torsional = x * math.sqrt(pipe.shear_modulus / pipe.density) / pipe.length
    b = collars.mass / pipe.mass
    x = bar_roots(count, lambda x: math.cos(x) - b * x * math.sin(x))
    axial = x * math.sqrt(pipe.youngs_modulus / pipe.density) / pipe.length
    return torsional, axial


def test_frequencies_converge_to_the_wave_equation_at_second_order(rig):
    torsional, axial = wave_equation_frequencies(rig)
    errors = {}
    for n in (10, 20, 40, 80):
        modes = string_modes(rig, n)
        errors[n] = (np.abs(modes.torsional[:3] / torsional - 1), np.abs(modes.axial[:3] / axial - 1))
    # the acceptance: N >= 20 within 1 % for the first three torsional modes
    assert np.all(errors[20][0] < 0.01), errors[20][0]
    for kind in (0, 1):
        order = np.log2(errors[40][kind] / errors[80][kind])
        assert np.all((1.9 < order) & (order < 2.1)), order  # the lumped-mass chain's N^-2


def test_one_element_is_the_rigs_lumped_model(rig):
    chain = string_chain(rig, 1).scaled()
    assert chain.elements == 1 and chain.top_inertia == 0.0
    for values in (chain.inertia, chain.stiffness, chain.mass, chain.axial_stiffness):
        assert values.tolist() == [1.0]
    # its one torsional mode: two inertias on a spring
    p = rig.physical
    assert string_modes(rig, 1).torsional[0] == pytest.approx(math.sqrt(p.C * (1 / p.I1 + 1 / p.I2)), rel=1e-12)


def test_runs_of_one_element_are_todays_bit_for_bit(rig):
    """Against runs recorded by the simulator before its string had elements (the script in the
    reference's docstring of tests/data: open loop, Z-Torque on a sampled noisy lagged drive, observer)."""
    reference = np.load(REFERENCE)
    p = besselink2016()
    m = torsional_design_model(p)
    g = paper_gains()
    drive = TopDrive(
        torque_range=(0.0, 3 * p.nominal_torque), sample_period=0.01, latency=0.02, torque_lag=0.005,
        noise=(1e-3, 1e-2, 1e-2),
    )  # fmt: skip
    for string in (None, string_chain(rig, 1)):
        runs = {
            "open_loop": simulate(p, t_end=30.0, output_step=0.25, string=string),
            "z_torque_on_drive": simulate(
                p, t_end=20.0, output_step=0.25, controller=z_torque(m).controller, top_drive=drive, string=string
            ),
            "observer": simulate(
                p, t_end=10.0, output_step=0.25, string=string,
                controller=observer_feedback(m, g["F_spectral"], g["G_spectral"]),
            ),
        }  # fmt: skip
        for name, run in runs.items():
            np.testing.assert_array_equal(run.data, reference[name], err_msg=name)


def test_design_model_on_the_string_has_the_strings_modes(undamped):
    """With the bit's averaged torque off (``c = 0``) the loop is the free string: its roots are
    the chain's natural frequencies (in the scaled time) and the rigid rotation's double root at 0."""
    rig = undamped
    model = torsional_design_model(rig.params)
    for n in (1, 10):
        free = string_design_model(dataclasses.replace(model, c=0.0), string_chain(rig, n))
        roots = np.linalg.eigvals(free.system.A0)
        expected = string_modes(rig, n).torsional * rig.physical.time_scale
        imag = np.sort(roots.imag[roots.imag > 1e-9])
        np.testing.assert_allclose(imag, expected, rtol=1e-10)
        assert np.sum(np.abs(roots) < 1e-6) == 2
    lumped = string_design_model(model, string_chain(rig, 1)).system
    np.testing.assert_array_equal(lumped.A0, model.system.A0)
    np.testing.assert_array_equal(lumped.delays[0][0], model.system.delays[0][0])


def test_energy_balance_of_the_undamped_string(undamped):
    """The string's torsional energy changes by the work of the top drive and of the bit: the
    averaged model (30) (a smooth bit torque, so the trapezoid rule on a fine grid is exact to
    its ``h^2``), a step that makes the RK4 error as small, a kicked start."""
    rig = undamped
    p, n = rig.params, 6
    chain = string_chain(rig, n)
    scaled = chain.scaled()
    run = simulate(
        p, t_end=3.0, string=chain, output_step=2e-4, step=2.5e-4, dynamics="averaged",
        controller=z_torque(torsional_design_model(p)).controller,
        initial=dataclasses.replace(nominal_initial_conditions(p), phi_dot0=-1.0),
    )  # fmt: skip
    assert run.status == "ok"
    top_inertia = p.rho + scaled.top_inertia

    def energy(theta, theta_dot, phi, phi_dot, inner):
        angles = np.concatenate([[theta], inner[:, 0], [phi]])
        speeds = np.concatenate([[theta_dot], inner[:, 1], [phi_dot]])
        kinetic = 0.5 * top_inertia * speeds[0] ** 2 + 0.5 * np.sum(scaled.inertia * speeds[1:] ** 2)
        return kinetic + 0.5 * np.sum(scaled.stiffness * np.diff(angles) ** 2)

    twist = run.phi[0] - run.theta[0]  # the start: the static twist along the chain, speeds likewise
    fractions = scaled.compliance_fractions()[0][:-1]
    start_inner = np.stack(
        [run.theta[0] + fractions * twist, run.theta_dot[0] + fractions * (run.phi_dot[0] - run.theta_dot[0])], 1
    )
    e0 = energy(run.theta[0], run.theta_dot[0], run.phi[0], run.phi_dot[0], start_inner)
    e1 = energy(run.theta[-1], run.theta_dot[-1], run.phi[-1], run.phi_dot[-1], run.final_string_state[:, :2])
    power = run.torque * run.theta_dot - run.torque_on_bit * run.phi_dot
    work = np.trapezoid(power, run.t)
    assert e1 - e0 == pytest.approx(work, rel=1e-7)


def test_multi_element_runs_the_same_laws(rig):
    p = rig.params
    law = z_torque(torsional_design_model(p)).controller
    run = simulate(p, t_end=20.0, string=string_chain(rig, 10), controller=law)
    assert run.status == "ok" and run.final_string_state.shape == (9, 4)
    timing = {"torque_range": (0.0, 5e4), "sample_period": 0.01, "latency": 0.02}
    drive = TopDrive.from_si(rig.physical, **timing)
    sampled = simulate(p, t_end=20.0, string=string_chain(rig, 10), controller=law, top_drive=drive)
    # the sampled law (reading the top element's torque) tracks the continuous one; a noisy lagged drive runs
    assert sampled.status == "ok" and sampled.torque.min() + p.nominal_torque >= -1e-9
    assert np.abs(sampled.theta_dot - run.theta_dot).max() < 0.05 * np.abs(run.theta_dot).max()
    noisy = TopDrive.from_si(rig.physical, **timing, torque_lag=0.005, noise=(1e-3, 0.5, 0.5))
    assert simulate(p, t_end=20.0, string=string_chain(rig, 10), controller=law, top_drive=noisy).status == "ok"


def test_the_inner_nodes_are_recorded_on_the_output_grid(rig):
    p, chain, dt = rig.params, string_chain(rig, 6), 0.002  # fine enough for the axial nodes' rates
    plain = simulate(p, t_end=20.0, string=chain, output_step=dt)
    recorded = simulate([p, p], t_end=20.0, string=chain, output_step=dt, record_string=True)
    # recording changes nothing else, and its last row is the state the run ended in
    assert np.array_equal(recorded.data[1, :, : plain.data.shape[2]], plain.data[0], equal_nan=True)
    nodes = recorded.string_nodes[1]
    assert nodes.shape == (plain.t.size, 5, 4)
    assert np.array_equal(nodes[-1], plain.final_string_state)
    # each node's recorded speed is the rate of its recorded angle (central differences, O(dt^2))
    for field, rate in ((0, 1), (2, 3)):
        central = (nodes[2:, :, field] - nodes[:-2, :, field]) / (2 * dt)
        assert np.abs(central - nodes[1:-1, :, rate]).max() <= 1e-3 * np.abs(nodes[:, :, rate]).max()
    with pytest.raises(ArgumentError, match="record_string=True"):
        _ = plain.string_nodes
    assert simulate(p, t_end=1.0, record_string=True).string_nodes.shape == (101, 0, 4)  # one element: none


def test_string_errors(rig):
    with pytest.raises(ArgumentError, match="elements"):
        string_chain(rig, 0)
    with pytest.raises(ArgumentError, match="no \\[string\\] table"):
        string_chain(dataclasses.replace(rig, string=None), 4)
    with pytest.raises(ArgumentError, match="inner_diameter"):
        PipeSection(100.0, 0.1, 0.2)
    with pytest.raises(TypeError, match="string must be"):
        simulate(rig.params, t_end=1.0, string="ten")
    text = example_rig_path().read_text()
    with pytest.raises(RigFileError, match="lumps to C"):
        read_rig(text.replace("outer_diameter = 127.0", "outer_diameter = 130.0"))
    with pytest.raises(RigFileError, match="unknown key"):
        read_rig(text.replace("length = 3000.0", "length = 3000.0\nwall = 1"))
    with pytest.raises(RigFileError, match="misses"):
        read_rig(text.replace("inner_diameter = 108.6     # mm", ""))
