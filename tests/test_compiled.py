"""The compiled model (issue 10): same numbers as the SX virtual machine, and a cache that is never trusted blindly."""

from __future__ import annotations

import casadi as ca
import numpy as np
import pytest

from ggfit.estimation.fit import FitOptions, Fitter, fitting_model
from ggfit.estimation.measurements import readings_from_record
from ggfit.estimation.settle import settle_functions
from ggfit.estimation.shooting import MultipleShooting
from ggfit.model import compiled
from ggfit.model.cases import CASES
from ggfit.model.satellite import ACTUAL
from ggfit.simulation.integrators import Stepping, interval, interval_jacobian
from ggfit.simulation.observe import simulate_record

MODEL = fitting_model(CASES["I"])
P = np.array([0.5e-3, 3e-3, 9e-3, 0.3, -0.2, 0.1, -1.6e-6, 0.7e-6, -3.3e-6])  # near the case I fit
X = np.r_[np.radians([0.3, 2.0, -4.0]), 1e-5, -2e-5, 3e-5, np.radians(7.0), 1e-4]
DT_S = 0.3 / CASES["I"].orbit.mean_motion_rad_s  # one 0.3 rad interval
STEPPINGS = (MultipleShooting().stepping, Stepping("rk4", 3))  # the fit's (Dormand-Prince 5) and RK4's


def _relative(a, b) -> float:
    a, b = np.array(a, dtype=float), np.array(b, dtype=float)
    return float(np.max(np.abs(a - b)) / max(np.max(np.abs(b)), 1e-300))


@pytest.fixture(scope="module")
def both():
    vm = compiled.symbolic_kernels(MODEL)
    with compiled.settings(compile=True):
        kern = compiled.kernels(MODEL)
    if not kern.compiled:
        pytest.skip("no C compiler")
    return kern, vm


@pytest.mark.parametrize("stepping", STEPPINGS, ids=str)
def test_compiled_interval_and_its_jacobian_equal_the_virtual_machine(both, stepping):
    kern, vm = both
    for lit in (0.0, 1.0):
        ours = interval_jacobian(MODEL, stepping, kernels=kern)(1234.0, X, P, DT_S, lit)
        theirs = interval_jacobian(MODEL, stepping, kernels=vm)(1234.0, X, P, DT_S, lit)
        for a, b in zip(ours, theirs):
            assert _relative(a, b) <= 1e-12
        assert _relative(interval(MODEL, stepping, kernels=kern)(1234.0, X, P, DT_S, lit),
                         interval(MODEL, stepping, kernels=vm)(1234.0, X, P, DT_S, lit)) <= 1e-12


def test_compiled_settle_and_its_jacobian_equal_the_virtual_machine(both):
    kern, vm = both
    ours, theirs = (settle_functions(MODEL, 0.0, 20.0, STEPPINGS[0], k)[1](P) for k in (kern, vm))
    for a, b in zip(ours, theirs):
        assert _relative(a, b) <= 1e-12


def test_compiled_and_virtual_machine_fits_agree_to_1e_12_standard_errors(both):
    record, _ = simulate_record(ACTUAL, CASES["I"], ("sun",), seed=1, count=40)
    readings = readings_from_record(record, ("sun",))
    results = {}
    for flag in (True, False):
        with compiled.settings(compile=flag):
            results[flag] = Fitter(MODEL, readings, FitOptions()).run(check=False)
    ours, theirs = results[True], results[False]
    assert ours.converged and theirs.converged
    assert ours.iterations == theirs.iterations
    assert np.max(np.abs(ours.params - theirs.params) / theirs.stderr) <= 1e-12
    assert np.max(np.abs(ours.stderr - theirs.stderr) / theirs.stderr) <= 1e-12


def _library(folder):
    # A tiny pair of kernels: the cache does not care what it compiles, and gcc takes ms, not s.
    x = ca.SX.sym("x", 2)
    tiny = compiled.Kernels(ca.Function(compiled.RHS, [x], [ca.sin(x)]),
                            ca.Function(compiled.RHS_VAR, [x], [ca.sin(x), ca.jacobian(ca.sin(x), x)]), compiled=False)
    source = compiled.generate_source(tiny)
    compiler = compiled.find_compiler()
    if compiler is None:
        pytest.skip("no C compiler")
    return source, compiler, compiled.kernel_library(source, folder, compiler)


@pytest.mark.parametrize("damage", ["truncate", "corrupt", "no-sidecar"])
def test_a_damaged_cache_file_is_detected_and_rebuilt(tmp_path, damage):
    source, compiler, (library, built) = _library(tmp_path)
    assert built and compiled.verified(library)
    assert compiled.kernel_library(source, tmp_path, compiler) == (library, False)  # warm: loaded, not built
    good = library.read_bytes()
    if damage == "truncate":
        library.write_bytes(good[: len(good) // 2])
    elif damage == "corrupt":
        library.write_bytes(good[:1000] + bytes(b ^ 0xFF for b in good[1000:1100]) + good[1100:])
    else:
        library.with_suffix(".sha256").unlink()
    assert not compiled.verified(library)
    again, rebuilt = compiled.kernel_library(source, tmp_path, compiler)
    assert again == library and rebuilt and compiled.verified(library)
    assert library.read_bytes() == good  # the build is reproducible: the same bytes as the first
    assert not list(tmp_path.glob(".build-*"))  # no temporary left behind
    assert (float(ca.external(compiled.RHS, str(library))(np.array([0.5, 1.0]))[0])
            == pytest.approx(np.sin(0.5), rel=1e-15))


def test_the_cache_key_follows_the_source_flags_casadi_version_and_cpu(monkeypatch):
    key = compiled.cache_key("int x;", "gcc")
    assert compiled.cache_key("int y;", "gcc") != key
    monkeypatch.setattr(compiled, "CFLAGS", ("-O3", "-fPIC", "-shared"))
    assert compiled.cache_key("int x;", "gcc") != key
    monkeypatch.setattr(compiled, "CFLAGS", ("-O2", "-fPIC", "-shared"))
    monkeypatch.setattr(compiled.ca, "__version__", "0.0.0")
    assert compiled.cache_key("int x;", "gcc") != key
    before = compiled.cache_key("int x;", "gcc")
    monkeypatch.setattr(compiled, "CPU", "another CPU")  # -march=native code is this CPU's own
    assert compiled.cache_key("int x;", "gcc") != before


def test_cache_folder_from_flag_then_environment_then_xdg(monkeypatch, tmp_path):
    monkeypatch.delenv(compiled.ENV_CACHE_DIR, raising=False)
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "xdg"))
    with compiled.settings():
        assert compiled.cache_dir() == tmp_path / "xdg" / "ggfit"
        monkeypatch.setenv(compiled.ENV_CACHE_DIR, str(tmp_path / "env"))
        assert compiled.cache_dir() == tmp_path / "env"
    with compiled.settings(cache_dir=str(tmp_path / "flag")):
        assert compiled.cache_dir() == tmp_path / "flag"


@pytest.mark.parametrize("reason", ["environment", "no-compiler"])
def test_without_compiling_the_model_runs_on_the_virtual_machine_and_says_so_once(monkeypatch, capsys, tmp_path,
                                                                                   reason):
    monkeypatch.setattr(compiled, "_SAID", set())
    if reason == "environment":
        monkeypatch.setenv(compiled.ENV_NO_COMPILE, "1")
    else:
        monkeypatch.delenv(compiled.ENV_NO_COMPILE, raising=False)
        monkeypatch.setattr(compiled, "find_compiler", lambda: None)
    with compiled.settings(cache_dir=str(tmp_path)):
        model = fitting_model(CASES["II"])
        assert not compiled.kernels(model).compiled
        assert not compiled.kernels(fitting_model(CASES["III"])).compiled
    err = capsys.readouterr().err
    assert err.count("virtual machine") == 1
    assert not list(tmp_path.iterdir())


def test_the_gaps_callback_declares_the_true_structure_of_its_jacobian():
    # IPOPT's g reads the Jacobian sweep through a Callback, whose structure the problem declares
    # (nlpsol would assume it dense and take 20 s to set up): it must cover CasADi's own.
    record, _ = simulate_record(ACTUAL, CASES["I"], ("sun",), seed=1, count=40)
    problem = Fitter(MODEL, readings_from_record(record, ("sun",)), FitOptions()).problem
    keeper = problem.jac_g
    for index, declared in ((0, keeper.inner.sparsity_out(1)), (1, keeper._gaps.sparsity_p)):
        true = keeper.inner.jac_sparsity(0, index)
        assert declared.shape == true.shape
        assert (true + declared).nnz() == declared.nnz()  # the union adds nothing: all that is there is declared
