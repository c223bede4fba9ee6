"""The truth cache (simulate.TruthCache): the same bytes as CVODES, one key for all a truth depends on, a corrupt
file simulated again."""

import numpy as np

from ggfit.model import compiled
from ggfit.model.cases import CASES
from ggfit.model.dynamics import Physics
from ggfit.model.satellite import ACTUAL, ASSUMED
from ggfit.simulation import simulate as sim
from ggfit.simulation.observe import schedule


def _files(folder):
    return sorted((folder / "truths").glob("*.npz"))


def test_a_cached_truth_is_the_simulated_one_and_a_corrupt_file_is_not_used(tmp_path, monkeypatch):
    monkeypatch.delenv(sim.ENV_NO_TRUTH_CACHE, raising=False)
    case = CASES["I"]
    times = schedule(case, 12)

    def simulated(**kwargs):  # a fresh cache each time: what a new process finds (the disk only)
        return sim.simulate(ACTUAL, case, times, settle_orbits=2, truths=sim.TruthCache(), **kwargs)

    with compiled.settings(cache_dir=str(tmp_path)):
        first = simulated()
        (path,) = _files(tmp_path)
        assert np.array_equal(first.x, simulated().x)
        monkeypatch.setenv(sim.ENV_NO_TRUTH_CACHE, "1")
        assert np.array_equal(first.x, simulated().x)  # bit for bit what CVODES gives
        monkeypatch.delenv(sim.ENV_NO_TRUTH_CACHE)
        with np.load(path) as data:
            x, digest = np.array(data["x"]), str(data["sha256"])
        x[3, 2] += 1.0  # a corrupt state with the old digest
        np.savez(path, x=x, sha256=np.array(digest))
        assert np.array_equal(simulated().x, first.x)
        path.write_bytes(path.read_bytes()[:100])  # truncated
        assert np.array_equal(simulated().x, first.x)
        with np.load(path) as data:
            assert np.array_equal(data["x"][1:], first.x)  # rewritten (row 0: the start of the settle)
        other = sim.simulate(ACTUAL, case, times[:-1], settle_orbits=2)  # other times: another key
        assert len(_files(tmp_path)) == 2 and np.allclose(other.x, first.x[:-1], atol=1e-9)
        assert not list((tmp_path / "truths").glob(".*"))  # no temporary left behind


def test_one_truth_is_simulated_once_per_cache_and_kept_apart_from_others(tmp_path, monkeypatch):
    monkeypatch.setenv(sim.ENV_NO_TRUTH_CACHE, "1")  # memory only: every miss is a CVODES run
    calls = []
    real = sim.cvodes_propagate
    monkeypatch.setattr(sim, "cvodes_propagate", lambda *a, **k: calls.append(1) or real(*a, **k))
    truths, case, times = sim.TruthCache(), CASES["I"], schedule(CASES["I"], 6)
    first = sim.simulate(ACTUAL, case, times, settle_orbits=1, truths=truths)
    first.x[0, 0] = 99.0  # a caller's change does not reach the cache
    again = sim.simulate(ACTUAL, case, times, settle_orbits=1, truths=truths)
    assert len(calls) == 1 and again.x[0, 0] != 99.0
    for other in ({"satellite": ASSUMED}, {"physics": Physics(magnetic=False)}, {"settle_orbits": 2},
                  {"params": np.r_[1e-3, np.zeros(8)]}):
        sim.simulate(other.pop("satellite", ACTUAL), case, times, truths=truths, **{"settle_orbits": 1, **other})
    assert len(calls) == 5  # each of what a truth depends on is in its key


def test_the_key_follows_the_code_that_computes_the_truth(tmp_path):
    truths = sim.TruthCache()
    module = tmp_path / "module.py"
    module.write_text("x = 1\n")
    key = truths.key("simulate", ACTUAL, CASES["I"], np.arange(3.0), code=(module,))
    assert truths.key("simulate", ACTUAL, CASES["I"], np.arange(3.0), code=(module,)) == key
    module.write_text("x = 2\n")
    assert sim.TruthCache().key("simulate", ACTUAL, CASES["I"], np.arange(3.0), code=(module,)) != key
    assert truths.key("simulate", ACTUAL, CASES["II"], np.arange(3.0), code=(module,)) != key
    assert all((sim._PACKAGE / name).is_file() for name in sim.TRUTH_MODULES)


def test_a_warm_cache_gives_the_record_with_no_model_of_the_truth_built(tmp_path, monkeypatch):
    from ggfit.simulation import observe as obs

    monkeypatch.delenv(sim.ENV_NO_TRUTH_CACHE, raising=False)
    case = CASES["I"]
    built = []
    real = obs.shared_model
    for module in (obs, sim):
        monkeypatch.setattr(module, "shared_model", lambda *a: built.append(a) or real(*a))
    for module in (obs, sim):  # a cold process: nothing in memory from the tests before this one
        monkeypatch.setattr(module, "TRUTHS", sim.TruthCache())
    with compiled.settings(cache_dir=str(tmp_path)):
        first, _ = obs.simulate_record(ACTUAL, case, ("sun",), 1, 12)
        assert built  # cold: the truth's model simulated and read
        built.clear()
        for module in (obs, sim):  # a new process: an empty cache in memory, the files on disk
            monkeypatch.setattr(module, "TRUTHS", sim.TruthCache())
        again, _ = obs.simulate_record(ACTUAL, case, ("sun",), 1, 12)
    assert not built
    assert np.array_equal(again.angle_1_deg, first.angle_1_deg)
