"""Robustness sweeps: resumable, backend-independent, consistent with the designs."""

import numpy as np
import pandas as pd
import pytest

from stickslip_ctrl.robustness import SweepSpec, parse_grid, sweep

GRID = {"omega0": [5.0, 6.0, 7.0], "v0": [5.0, 5.408]}


@pytest.fixture(scope="module")
def reference(lmi_design):
    return sweep({"open": None, "lmi": lmi_design}, grid=GRID, t_end=15.0, chunk_size=2, workers=1, progress=False)


def test_table_shape_and_linear_verdict_at_the_design_point(reference, lmi_design, params):
    table = reference.table
    assert len(table) == 6 * 2 and set(table.design) == {"open", "lmi"}
    at_design = table[(table.omega0 == params.omega0) & (table.v0 == params.v0)]
    lmi_row = at_design[at_design.design == "lmi"].iloc[0]
    assert lmi_row.linear_abscissa == pytest.approx(lmi_design.spectral_abscissa, abs=1e-12)
    open_row = at_design[at_design.design == "open"].iloc[0]
    assert open_row.linear_abscissa == pytest.approx(0.2813, abs=1e-3)
    summary = reference.robustness()
    assert summary.loc["lmi", "eliminated"] == 1.0 and summary.loc["lmi", "samples"] == 6


def test_interrupted_sweep_resumes_to_the_same_table(tmp_path, reference, lmi_design):
    designs = {"open": None, "lmi": lmi_design}
    first = sweep(designs, grid=GRID, t_end=15.0, chunk_size=2, workers=1, out=tmp_path, progress=False)
    assert first.chunks_run == 3
    (tmp_path / "chunk-00001.parquet").unlink()  # as if the sweep had stopped before this chunk
    again = sweep(designs, grid=GRID, t_end=15.0, chunk_size=2, workers=1, out=tmp_path, progress=False)
    assert (again.chunks_reused, again.chunks_run) == (2, 1)
    pd.testing.assert_frame_equal(again.table, reference.table)
    with pytest.raises(ValueError, match="different sweep"):
        sweep(designs, grid=GRID, t_end=20.0, chunk_size=2, workers=1, out=tmp_path, progress=False)


def test_process_pool_and_dask_backends_give_the_same_table(reference, lmi_design):
    designs = {"open": None, "lmi": lmi_design}
    pooled = sweep(designs, grid=GRID, t_end=15.0, chunk_size=2, workers=2, progress=False)
    pd.testing.assert_frame_equal(pooled.table, reference.table)
    dasked = sweep(designs, grid=GRID, t_end=15.0, chunk_size=2, workers=2, backend="dask", progress=False)
    pd.testing.assert_frame_equal(dasked.table, reference.table)


def test_random_samples_are_seeded():
    a = SweepSpec.build(samples=5, bounds={"omega0": (4, 8), "v0": (4, 6)}, seed=3)
    b = SweepSpec.build(samples=5, bounds={"omega0": (4, 8), "v0": (4, 6)}, seed=3)
    assert np.array_equal(a.values, b.values)
    assert np.all((a.values[:, 0] >= 4) & (a.values[:, 0] <= 8))


@pytest.mark.parametrize("kwargs, message", [
    (dict(grid={"omega": [1.0]}), "unknown or fixed parameter field 'omega'"),
    (dict(grid={"n": [3.0]}), "unknown or fixed parameter field 'n'"),
    (dict(grid={"omega0": []}), "empty range"),
    (dict(grid={"omega0": [1.0, np.inf]}), "non-finite"),
    (dict(samples=4, bounds={"v0": (1.0, np.nan)}), "finite"),
    (dict(samples=4, bounds={"v0": (2.0, 1.0)}), "empty range"),
    (dict(grid={"v0": [1.0]}, samples=3), "either grid"),
    (dict(grid={"omega0": [-1.0]}), "omega0"),
])
def test_bad_specifications_fail_before_any_work(kwargs, message):
    with pytest.raises(ValueError, match=message):
        sweep({"open": None}, progress=False, **kwargs)


def test_parse_grid():
    name, values = parse_grid("omega0=3:9:13")
    assert name == "omega0" and np.allclose(values, np.linspace(3, 9, 13))
    with pytest.raises(ValueError, match="start:stop:count"):
        parse_grid("omega0=3:9")
