"""The compiled model: same numbers as the SX virtual machine, and a cache that is never trusted blindly."""

from __future__ import annotations

import hashlib
import subprocess
import sys
from pathlib import Path

import casadi as ca
import numpy as np
import pytest

from ggfit.estimation.consider import extended_model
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
    compiler = compiled.find_compiler()
    if compiler is None:
        pytest.skip("no C compiler")
    source = (hashlib.sha256(b"tiny").hexdigest(), lambda: compiled.generate_source(tiny))
    return source, compiler, compiled.kernel_library(*source, folder, compiler)


@pytest.mark.parametrize("damage", ["truncate", "corrupt", "no-sidecar", "truncate-and-rehash"])
def test_a_damaged_cache_file_is_detected_and_rebuilt(tmp_path, damage):
    source, compiler, (library, built) = _library(tmp_path)
    assert built and compiled.verified_bytes(library) is not None
    assert compiled.kernel_library(*source, tmp_path, compiler) == (library, False)  # warm: loaded, not built
    good = library.read_bytes()
    if damage.startswith("truncate"):
        library.write_bytes(good[: len(good) // 2])
    elif damage == "corrupt":
        library.write_bytes(good[:1000] + bytes(b ^ 0xFF for b in good[1000:1100]) + good[1100:])
    else:
        library.with_suffix(".sha256").unlink()
    if damage == "truncate-and-rehash":  # the sidecar rewritten to match: only the ELF header tells
        short = library.read_bytes()
        library.with_suffix(".sha256").write_text(f"{hashlib.sha256(short).hexdigest()} {len(short)}\n")
    assert compiled.verified_bytes(library) is None
    again, rebuilt = compiled.kernel_library(*source, tmp_path, compiler)
    assert again == library and rebuilt and compiled.verified_bytes(library) is not None
    assert library.read_bytes() == good  # the build is reproducible: the same bytes as the first
    assert not list(tmp_path.glob(".build-*")) and not list(tmp_path.glob(".*.tmp"))  # no temporary left behind
    assert (float(ca.external(compiled.RHS, str(library))(np.array([0.5, 1.0]))[0])
            == pytest.approx(np.sin(0.5), rel=1e-15))


def test_a_truncated_library_with_a_matching_hash_file_gives_one_note_and_a_recompile(monkeypatch, tmp_path):
    # In a fresh process (a SIGBUS would kill it, not this test): the kernels of a real model, then the library cut
    # and its sidecar rewritten to match, then the kernels asked for again.
    if compiled.find_compiler() is None:
        pytest.skip("no C compiler")
    script = f"""
import hashlib, sys
from pathlib import Path
import numpy as np
from ggfit.estimation.fit import fitting_model
from ggfit.model import compiled
from ggfit.model.cases import CASES
compiled.configure(compile=True, cache_dir={str(tmp_path)!r})
kern = compiled.kernels(fitting_model(CASES["I"]))
library = Path(kern.library)
data = library.read_bytes()[:60000]
library.write_bytes(data)
library.with_suffix(".sha256").write_text(hashlib.sha256(data).hexdigest() + " " + str(len(data)) + "\\n")
again = compiled.kernels(fitting_model(CASES["I"]))
x = np.r_[0.01, 0.02, -0.03, 1e-5, -2e-5, 3e-5, 0.1, 1e-4]
print(again.compiled, again.library == kern.library, float(again.rhs(0.0, x, np.zeros(9), 1.0)[0]) == float(
    kern.rhs(0.0, x, np.zeros(9), 1.0)[0]), compiled.verified_bytes(library) is not None)
"""
    run = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True, timeout=300, check=False)
    assert run.returncode == 0, run.stderr[-2000:]
    assert run.stdout.split() == ["True"] * 4
    notes = run.stderr.splitlines()
    assert sum("is damaged: compiling it again" in line for line in notes) == 1
    assert all(line.startswith("ggfit: ") for line in notes), notes  # no traceback, no other noise


def test_the_cache_key_follows_the_model_recipe_flags_compiler_and_casadi_version(monkeypatch):
    key = compiled.cache_key(fitting_model(CASES["I"]), "gcc")
    assert compiled.cache_key(fitting_model(CASES["I"]), "gcc") == key  # a fresh, equal model: the same key
    assert compiled.cache_key(fitting_model(CASES["II"]), "gcc") != key
    assert compiled.cache_key(fitting_model(CASES["I"], damper_bias=True), "gcc") != key
    assert compiled.cache_key(fitting_model(CASES["I"]), "clang") != key
    for name, value in (("CFLAGS", ("-O3", "-fPIC", "-shared")), ("RECIPE", "another recipe")):
        with monkeypatch.context() as patch:
            patch.setattr(compiled, name, value)
            assert compiled.cache_key(fitting_model(CASES["I"]), "gcc") != key
    monkeypatch.setattr(compiled.ca, "__version__", "0.0.0")
    assert compiled.cache_key(fitting_model(CASES["I"]), "gcc") != key


def test_cache_folder_from_flag_then_environment_then_xdg(monkeypatch, tmp_path):
    monkeypatch.delenv(compiled.ENV_CACHE_DIR, raising=False)
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "xdg"))
    with compiled.settings():
        assert compiled.cache_dir() == tmp_path / "xdg" / "ggfit"
        monkeypatch.setenv(compiled.ENV_CACHE_DIR, str(tmp_path / "env"))
        assert compiled.cache_dir() == tmp_path / "env"
    with compiled.settings(cache_dir=str(tmp_path / "flag")):
        assert compiled.cache_dir() == tmp_path / "flag"


@pytest.mark.parametrize("reason", ["environment", "no-compiler", "unwritable-cache"])
def test_without_compiling_the_model_runs_on_the_virtual_machine_and_says_so_once(monkeypatch, capsys, tmp_path,
                                                                                   reason):
    monkeypatch.setattr(compiled.SETTINGS, "said", set())
    folder = tmp_path / "cache"
    if reason == "environment":
        monkeypatch.setenv(compiled.ENV_NO_COMPILE, "1")
    else:
        monkeypatch.delenv(compiled.ENV_NO_COMPILE, raising=False)
    if reason == "no-compiler":
        monkeypatch.setattr(compiled, "find_compiler", lambda: None)
    if reason == "unwritable-cache":  # a cache that cannot be written (a file where its folder would be: even root)
        if compiled.find_compiler() is None:
            pytest.skip("no C compiler")
        folder.write_text("not a folder")
    with compiled.settings(cache_dir=str(folder)):
        assert not compiled.kernels(fitting_model(CASES["II"])).compiled
        assert not compiled.kernels(extended_model(fitting_model(CASES["III"]))).compiled  # another source
    err = capsys.readouterr().err
    assert err.count("virtual machine") == 1, err
    assert folder.is_file() if reason == "unwritable-cache" else not folder.exists()


def test_the_exact_hessian_names_its_own_reason_for_the_virtual_machine(monkeypatch, capsys):
    monkeypatch.setattr(compiled.SETTINGS, "said", set())
    monkeypatch.delenv(compiled.ENV_NO_COMPILE, raising=False)
    assert not compiled.kernels(fitting_model(CASES["II"]), allow_compile=False).compiled
    err = capsys.readouterr().err
    assert "exact Hessian" in err and "--no-compile" not in err, err


def test_a_library_is_loaded_from_a_private_copy_and_compiled_once(monkeypatch, capsys, tmp_path):
    if compiled.find_compiler() is None:
        pytest.skip("no C compiler")
    monkeypatch.setattr(compiled.SETTINGS, "said", set())
    with compiled.settings(compile=True, cache_dir=str(tmp_path)):
        first = compiled.kernels(fitting_model(CASES["II"]))
        assert compiled.kernels(fitting_model(CASES["II"])).library == first.library  # a fresh model: the same file
    assert first.compiled and capsys.readouterr().err.splitlines() == [compiled.COMPILING]
    (library,) = tmp_path.glob("ggfit-*.so")
    Path(library).write_bytes(b"")  # the cache file gone to nothing: the loaded kernels, on their copy, still run
    x = np.r_[0.01, 0.02, -0.03, 1e-5, -2e-5, 3e-5, 0.1, 1e-4]
    assert float(first.rhs(0.0, x, np.zeros(9), 1.0)[0]) == float(
        compiled.symbolic_kernels(fitting_model(CASES["II"])).rhs(0.0, x, np.zeros(9), 1.0)[0])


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
