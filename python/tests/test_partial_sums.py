"""The partial-sum API from Python: chunked sums in a plain loop give the in-memory fit."""
import pickle

import numpy as np
import pytest

import magcal


def test_chunk_loop_equals_in_memory_fit(sim_pass):
    d = sim_pass.data
    mem = magcal.calibrate(data=d, loss="huber")
    bounds = [0, 1, 700, 701, 2000, d.size]
    chunks = [d.slice(a, b - a) for a, b in zip(bounds[:-1], bounds[1:])]
    passes = []

    def sums(request):
        passes.append(request)
        request = pickle.loads(pickle.dumps(request))  # as sent to another process
        parts = [magcal.accumulate_chunk(c, a, request) for c, a in zip(chunks, bounds)]
        parts = [pickle.loads(pickle.dumps(p)) for p in parts]
        total = parts[-1]
        for p in reversed(parts[:-1]):
            total = total + p
        return total

    fit = magcal.calibrate_sums(sums, d.channel_names, level="full", loss="huber")
    rel = np.abs(fit.parameters - mem.parameters) / np.abs(mem.parameters)
    assert rel.max() <= 1e-9
    assert fit.outliers == mem.outliers
    assert len(passes) > 5


def test_sums_refuse_mismatch(sim_pass):
    d = sim_pass.data
    with pytest.raises(ValueError, match="telemetry channels"):
        magcal.calibrate_sums(lambda r: magcal.accumulate_chunk(d, 0, r), ["only_one"],
                              level="full")
    with pytest.raises(ValueError, match="serialised"):
        magcal.PartialSums.from_vector(np.array([1.0, 2.0]))
