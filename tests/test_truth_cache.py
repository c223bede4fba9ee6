"""The truth kept on disk (simulate._cached_truth): the same bytes as CVODES, a corrupt file simulated again."""

import numpy as np

from ggfit.model import compiled
from ggfit.model.cases import CASES
from ggfit.model.satellite import ACTUAL
from ggfit.simulation import simulate as sim
from ggfit.simulation.observe import schedule


def _files(folder):
    return sorted((folder / "truths").glob("*.npz"))


def test_a_cached_truth_is_the_simulated_one_and_a_corrupt_file_is_not_used(tmp_path, monkeypatch):
    monkeypatch.delenv(sim.ENV_NO_TRUTH_CACHE, raising=False)
    case = CASES["I"]
    times = schedule(case, 12)
    with compiled.settings(cache_dir=str(tmp_path)):
        first = sim.simulate(ACTUAL, case, times, settle_orbits=2)
        (path,) = _files(tmp_path)
        again = sim.simulate(ACTUAL, case, times, settle_orbits=2)
        assert np.array_equal(first.x, again.x)
        monkeypatch.setenv(sim.ENV_NO_TRUTH_CACHE, "1")
        fresh = sim.simulate(ACTUAL, case, times, settle_orbits=2)
        assert np.array_equal(first.x, fresh.x)  # bit for bit what CVODES gives
        monkeypatch.delenv(sim.ENV_NO_TRUTH_CACHE)
        with np.load(path) as data:
            x, digest = np.array(data["x"]), str(data["sha256"])
        x[3, 2] += 1.0  # a corrupt state with the old digest
        np.savez(path, x=x, sha256=np.array(digest))
        assert np.array_equal(sim.simulate(ACTUAL, case, times, settle_orbits=2).x, first.x)
        path.write_bytes(path.read_bytes()[:100])  # truncated
        assert np.array_equal(sim.simulate(ACTUAL, case, times, settle_orbits=2).x, first.x)
        with np.load(path) as data:
            assert np.array_equal(data["x"][1:], first.x)  # rewritten (row 0: the start of the settle)
        other = sim.simulate(ACTUAL, case, times[:-1], settle_orbits=2)  # other times: another key
        assert len(_files(tmp_path)) == 2 and np.allclose(other.x, first.x[:-1], atol=1e-9)
