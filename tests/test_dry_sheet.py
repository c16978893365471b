"""The dry trailing-sheet study on a tiny grid, and its figure."""

import numpy as np

from sandsim.plots.dry_sheet import save_trailing_sheet_figure
from sandsim.quality import dry_sheet


def test_dry_sheet_study_splits_each_gauge_and_draws(tmp_path):
    ds = dry_sheet.run_dry_sheet(sand_meshes=(40, 80), gas_meshes=(20,), merge_scales=(1.0, 0.5), standoffs=(0.5, 0.9))
    assert ds.p_d_peak_trailing.dims == ("n_sand", "n_gas", "merge_scale", "standoff")
    lead, trail = ds.p_d_peak_leading.values, ds.p_d_peak_trailing.values
    assert np.all(np.isfinite(lead)) and np.all(np.isfinite(trail))
    assert np.all(np.maximum(lead, trail) <= ds.p_d_peak.values * (1 + 1e-12))  # bin averages within the true peak
    for name in ("mass_fraction_trailing", "trailing_impulse_share"):
        assert np.all((ds[name].values > 0.0) & (ds[name].values < 1.0)), name
    assert np.all(ds.rel_density_trailing_peak.values > 0.0)
    np.testing.assert_allclose(ds.merge_dt.values[:, :, 1], 0.5 * ds.merge_dt.values[:, :, 0])
    for name, var in ds.data_vars.items():
        assert "units" in var.attrs and "long_name" in var.attrs, name
    assert "trail MPa" in dry_sheet.summary(ds)
    path = save_trailing_sheet_figure(ds, tmp_path / "dry_sheet.png")
    assert path.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
