"""magcal.calibrate reads numpy arrays in place (the library's DatasetView): every float64 layout
numpy produces without a copy gives the fit of the library's own Dataset, and only what cannot
be read in place (float32, negative strides) is converted."""
import numpy as np
import pytest

import magcal
from conftest import CHANNELS


@pytest.fixture(scope="module")
def pass_arrays(sim_pass):
    d = sim_pass.data
    return d.raw_nT, d.channels, d.reference_nT, d


@pytest.fixture(scope="module")
def reference_fit(pass_arrays):
    *_, d = pass_arrays
    return magcal.calibrate(data=d)  # the owning Dataset


def layouts(raw, ch):
    """(name, raw, channels) in every strided layout that needs no copy."""
    wide = np.zeros((raw.shape[0], 9))  # raw and channels as columns of one wider table
    wide[:, 1:4], wide[:, 4:8] = raw, ch
    yield "C (N,3)", np.ascontiguousarray(raw), np.ascontiguousarray(ch)
    yield "F (N,3)", np.asfortranarray(raw), np.asfortranarray(ch)
    yield "C (3,N)", np.ascontiguousarray(raw.T), np.ascontiguousarray(ch.T)
    yield "F (3,N)", np.asfortranarray(raw.T), np.asfortranarray(ch.T)
    yield "columns of a table", wide[:, 1:4], wide[:, 4:8]


@pytest.mark.parametrize("which", range(5))
def test_every_layout_is_read_in_place_and_fits_the_same(pass_arrays, reference_fit, which):
    raw, ch, ref, _ = pass_arrays
    name, r, c = list(layouts(raw, ch))[which]
    assert magcal._magcal._array_layout(r, c, ref) == {
        "raw_nT": "view", "channels": "view", "reference_nT": "view", "time_s": "none"}, name
    fit = magcal.calibrate(r, c, reference_nT=ref, channel_names=CHANNELS)
    np.testing.assert_array_equal(fit.parameters, reference_fit.parameters, err_msg=name)
    np.testing.assert_array_equal(fit.sigma, reference_fit.sigma, err_msg=name)
    assert fit.outliers == reference_fit.outliers
    assert fit.rmse_after_nT == reference_fit.rmse_after_nT


def test_strided_subsample_equals_the_copied_subsample(pass_arrays):
    raw, ch, ref, _ = pass_arrays
    view = magcal.calibrate(raw[::3], ch[::3], reference_nT=ref[::3], channel_names=CHANNELS)
    copy = magcal.calibrate(raw[::3].copy(), ch[::3].copy(), reference_nT=ref[::3].copy(),
                            channel_names=CHANNELS)
    assert magcal._magcal._array_layout(raw[::3], ch[::3], ref[::3])["raw_nT"] == "view"
    np.testing.assert_array_equal(view.parameters, copy.parameters)
    assert view.num_samples == len(raw[::3])


def test_constant_reference_is_a_stride_zero_view(pass_arrays):
    raw, ch, _, _ = pass_arrays
    const = np.broadcast_to(np.float64(48000.0), (len(raw),))
    assert magcal._magcal._array_layout(raw, ch, const)["reference_nT"] == "view"
    a = magcal.calibrate(raw, ch, reference_nT=48000.0, channel_names=CHANNELS, level="constant")
    b = magcal.calibrate(raw, ch, reference_nT=np.full(len(raw), 48000.0),
                         channel_names=CHANNELS, level="constant")
    np.testing.assert_array_equal(a.parameters, b.parameters)


def test_what_cannot_be_read_in_place_is_converted(pass_arrays, reference_fit):
    raw, ch, ref, _ = pass_arrays
    r32 = raw.astype(np.float32)
    assert magcal._magcal._array_layout(r32)["raw_nT"] == "copy"
    flipped = raw[::-1]
    assert magcal._magcal._array_layout(flipped)["raw_nT"] == "copy"
    assert magcal._magcal._array_layout(raw.astype(">f8"))["raw_nT"] == "copy"
    # A reversed copy of the samples is the same data set in another order: same fit.
    fit = magcal.calibrate(flipped, ch[::-1], reference_nT=ref[::-1], channel_names=CHANNELS)
    np.testing.assert_allclose(fit.parameters, reference_fit.parameters, rtol=1e-8, atol=1e-9)
    fit32 = magcal.calibrate(r32, ch, reference_nT=ref, channel_names=CHANNELS)
    assert fit32.usable  # float32 rounding moves the fit slightly, but it fits
    np.testing.assert_allclose(fit32.parameters, reference_fit.parameters, rtol=1e-3, atol=0.5)


def test_level_all_on_arrays_equals_the_dataset_path(pass_arrays):
    raw, ch, ref, d = pass_arrays
    a = magcal.calibrate(np.asfortranarray(raw), ch, reference_nT=ref, channel_names=CHANNELS,
                         level="all").levels
    b = magcal.calibrate(data=d, level="all").levels
    assert [f.level for f in a] == [f.level for f in b]
    for x, y in zip(a, b):
        np.testing.assert_array_equal(x.parameters, y.parameters)
        assert x.holdout_rmse_nT == y.holdout_rmse_nT


def test_shape_errors_are_value_errors(pass_arrays):
    raw, ch, ref, _ = pass_arrays
    with pytest.raises(ValueError, match=r"\(N, 3\) or \(3, N\)"):
        magcal.calibrate(raw[:, :2], ch, reference_nT=ref)
    with pytest.raises(ValueError, match="channels has 10 rows but raw_nT has"):
        magcal.calibrate(raw, ch[:10], reference_nT=ref)
    with pytest.raises(ValueError, match="reference_nT has 5 values"):
        magcal.calibrate(raw, ch, reference_nT=ref[:5])
    bad = raw.copy()
    bad[7, 1] = np.nan
    with pytest.raises(ValueError, match="sample 8: value is not finite"):
        magcal.calibrate(np.asfortranarray(bad), ch, reference_nT=ref)
