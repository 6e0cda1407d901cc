"""magcal.dask on a LocalCluster with 2 worker processes: the distributed fit is the in-memory
fit of the concatenated data (<= 1e-9 relative in every parameter); fleet mode."""
import numpy as np
import pandas as pd
import pytest

dask = pytest.importorskip("dask")
distributed = pytest.importorskip("distributed")
import dask.array as da  # noqa: E402
import dask.dataframe as dd  # noqa: E402

import magcal  # noqa: E402
import magcal.dask as mdask  # noqa: E402

CH = ["i_px", "i_nx", "i_py", "i_ny"]


@pytest.fixture(scope="module")
def client():
    cluster = distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                                       dashboard_address=None, silence_logs=40)
    c = distributed.Client(cluster)
    yield c
    c.close()
    cluster.close()


@pytest.fixture(scope="module")
def frame():
    p = magcal.simulate(duration_s=2500.0)
    d = p.data
    f = pd.DataFrame(d.raw_nT, columns=["bx_nT", "by_nT", "bz_nT"])
    for i, n in enumerate(CH):
        f[n] = d.channels[:, i]
    f["bref_nT"] = d.reference_nT
    rows = np.random.default_rng(5).choice(len(f), 30, replace=False)
    f.loc[rows, ["bx_nT", "by_nT", "bz_nT"]] *= 1.15  # outliers for the robust fits
    return f


def same(a, b):
    assert a.status == b.status
    rel = np.abs(a.parameters - b.parameters) / np.maximum(np.abs(b.parameters), 1e-300)
    assert rel.max() <= 1e-9, (rel.max(), a.parameter_names[int(np.argmax(rel))])
    np.testing.assert_allclose(a.sigma, b.sigma, rtol=1e-7)
    assert a.outliers == b.outliers
    assert [x.code for x in a.diagnostics] == [x.code for x in b.diagnostics]
    assert a.num_samples == b.num_samples


@pytest.mark.parametrize("level,loss", [("full", "squared"), ("constant", "huber"),
                                        ("full", "cauchy"), ("bias-scale", "squared")])
def test_dataframe_partitions_equal_in_memory(client, frame, level, loss):
    mem = magcal.calibrate(data=frame, channel_columns=CH, reference_column="bref_nT",
                           level=level, loss=loss)
    ddf = dd.from_pandas(frame, npartitions=7)
    dist = mdask.calibrate(ddf, channel_columns=CH, reference_column="bref_nT", level=level,
                           loss=loss)
    same(dist, mem)


def test_dask_arrays_and_unknown_reference(client, frame):
    raw = frame[["bx_nT", "by_nT", "bz_nT"]].to_numpy()
    mem = magcal.calibrate(raw, reference_nT="unknown", level="constant")
    dist = mdask.calibrate(raw_nT=da.from_array(raw, chunks=(611, 3)), level="constant")
    same(dist, mem)
    assert dist.reference == "unknown"
    ch = frame[CH].to_numpy()
    ref = frame["bref_nT"].to_numpy()
    mem2 = magcal.calibrate(raw, ch, reference_nT=ref, channel_names=CH)
    dist2 = mdask.calibrate(raw_nT=da.from_array(raw, chunks=500), channels=da.from_array(ch, chunks=(900, 4)),
                            reference_nT=da.from_array(ref, chunks=500), channel_names=CH)
    same(dist2, mem2)


def test_list_of_delayed_chunks(client, frame):
    parts = [frame.iloc[a:b] for a, b in [(0, 1), (1, 800), (800, 801), (801, 2500)]]
    chunks = [dask.delayed(lambda p: p)(p) for p in parts]
    mem = magcal.calibrate(data=frame, channel_columns=CH, reference_column="bref_nT")
    # persist=False: every pass recomputes the chunks from their source.
    dist = mdask.calibrate(chunks, channel_columns=CH, reference_column="bref_nT", persist=False)
    same(dist, mem)


def test_fleet_mode(client, frame):
    units = {}
    expected = {}
    for seed in (1, 2, 3):
        truth = magcal.default_truth()
        truth.bias_nT = truth.bias_nT + 300.0 * seed
        p = magcal.simulate(duration_s=1500.0, seed=seed, truth=truth)
        units[f"sat{seed}"] = dask.delayed(lambda d: d)(p.data)
        expected[f"sat{seed}"] = magcal.calibrate(data=p.data)
    units["frame"] = frame
    expected["frame"] = magcal.calibrate(data=frame, channel_columns=CH, reference_column="bref_nT")
    out = mdask.calibrate_fleet(units, channel_columns=CH, reference_column="bref_nT")
    assert set(out) == set(expected)
    for name, fit in out.items():
        np.testing.assert_array_equal(fit.parameters, expected[name].parameters)
    assert out["sat3"].model.bias_nT[0] > out["sat1"].model.bias_nT[0] + 500


def test_bad_partition_is_a_value_error(client, frame):
    bad = frame.copy()
    bad.loc[1234, "bx_nT"] = np.nan
    with pytest.raises(ValueError, match="not finite|finite"):
        mdask.calibrate(dd.from_pandas(bad, npartitions=3), channel_columns=CH,
                        reference_column="bref_nT")


def test_partitions_stay_on_their_workers(client, frame):
    ddf = dd.from_pandas(frame, npartitions=6)
    chunks = mdask._chunks_of(ddf, None, None, None, None, {
        "frame_args": dict(raw_columns=("bx_nT", "by_nT", "bz_nT"), channel_columns=CH,
                           reference_column="bref_nT", channel_names=None)})
    problem = mdask.DistributedProblem(chunks)
    fit = magcal.calibrate_sums(problem.sums, CH, level="full")
    assert fit.usable and problem.passes > 5 and problem.num_samples == len(frame)
    who = client.who_has(problem.futures)
    assert [list(who[f.key]) for f in problem.futures] == problem.homes  # never copied elsewhere


def same_ladder(dist, mem):
    assert [f.level for f in dist] == [f.level for f in mem]
    for a, b in zip(dist, mem):
        same(a, b)
        assert abs(a.holdout_rmse_nT - b.holdout_rmse_nT) <= 1e-9 * b.holdout_rmse_nT
        assert abs(a.bic - b.bic) <= 1e-9 * abs(b.bic)
    assert magcal.select_best_level(dist) == magcal.select_best_level(mem)


@pytest.mark.parametrize("loss", ["squared", "huber"])
def test_level_all_equals_in_memory(client, frame, loss):
    # Every level with its hold-out RMSE, as magcal.calibrate(level="all") fits them in memory.
    mem = magcal.calibrate(data=frame, channel_columns=CH, reference_column="bref_nT",
                           level="all", loss=loss).levels
    assert len(mem) == 4 and all(np.isfinite(f.holdout_rmse_nT) for f in mem)
    dist = mdask.calibrate(dd.from_pandas(frame, npartitions=5), channel_columns=CH,
                           reference_column="bref_nT", level="all", loss=loss).levels
    same_ladder(dist, mem)


def test_level_all_unknown_reference(client, frame):
    raw = frame[["bx_nT", "by_nT", "bz_nT"]].to_numpy()
    mem = magcal.calibrate(raw, reference_nT="unknown", level="all").levels
    dist = mdask.calibrate(raw_nT=da.from_array(raw, chunks=(700, 3)), level="all").levels
    assert [f.level for f in mem] == ["bias", "bias-scale", "constant"]
    same_ladder(dist, mem)


def test_prior_and_held_groups_equal_in_memory(client, frame):
    # Staged calibration (shape and bias from a prior, only S fitted) through the partial sums.
    ground = magcal.calibrate(data=frame, channel_columns=CH, reference_column="bref_nT",
                              level="constant")
    args = dict(channel_columns=CH, reference_column="bref_nT", prior=ground,
                hold="shape,bias", fixed={"s_z_i_py": 10.0})
    mem = magcal.calibrate(data=frame, **args)
    dist = mdask.calibrate(dd.from_pandas(frame, npartitions=4), **args)
    same(dist, mem)
    held = [not e for e in mem.estimated]
    np.testing.assert_array_equal(mem.parameters[:9][held[:9]], ground.parameters[:9][held[:9]])
    assert mem.parameters[mem.parameter_names.index("s_z_i_py")] == 10.0


def test_time_shift_is_refused_with_the_reason(client, frame):
    with pytest.raises(ValueError, match="neighbouring samples that cross chunk boundaries"):
        mdask.calibrate(dd.from_pandas(frame, npartitions=2), channel_columns=CH,
                        reference_column="bref_nT", estimate_time_shift=True)
