"""The compiled model's index (issue 10): a warm process finds the library without generating C; a cold one compiles
while the truth is simulated (prepare), fits on a quickly built first library and leaves the final one building for the
next process; a bad index is never trusted."""

from __future__ import annotations

import pytest

from ggfit.estimation.consider import extended_model
from ggfit.estimation.fit import fitting_model
from ggfit.model import compiled
from ggfit.model.cases import CASES


def _no_codegen(*_):
    raise AssertionError("the C was generated although the index names a verified final library")


def _tier(folder, model):
    found = compiled._indexed_library(folder, compiled.model_key(model, compiled.find_compiler()))
    return None if found is None else ("final" if found[1] else "first")


def test_a_cold_cache_fits_on_the_first_library_and_the_next_process_finds_the_final_one(monkeypatch, tmp_path):
    if compiled.find_compiler() is None:
        pytest.skip("no C compiler")
    with compiled.settings(compile=True, cache_dir=str(tmp_path)):
        model = fitting_model(CASES["IV"])
        compiled.prepare(model)
        assert list(tmp_path.glob(".build-*"))  # gcc is running in its temporary folder
        assert compiled.kernels(model).compiled
        assert not compiled._PENDING
        assert compiled.wait_for_upgrades(tmp_path)
        assert _tier(tmp_path, model) == "final" and not list(tmp_path.glob(".build-*"))
        assert len(list(tmp_path.glob("ggfit-*.so"))) == 2  # the first (-O0) and the final (-O1) library
        monkeypatch.setattr(compiled, "generate_source", _no_codegen)
        compiled.prepare(fitting_model(CASES["IV"]))  # warm: nothing to start
        assert compiled.kernels(fitting_model(CASES["IV"])).compiled
        monkeypatch.undo()
        (index,) = tmp_path.glob("ggfit-model-*.index")
        for bad in ("../elsewhere.so", "ggfit-0000.so final", ""):
            index.write_text(bad + "\n")
            assert _tier(tmp_path, model) is None
            assert compiled.kernels(fitting_model(CASES["IV"])).compiled  # the libraries found again by their sources
            assert compiled.wait_for_upgrades(tmp_path)
            assert _tier(tmp_path, model) == "final"  # and the index rewritten
        assert len(list(tmp_path.glob("ggfit-*.so"))) == 2 and not list(tmp_path.glob(".build-*"))


def test_a_first_library_in_the_index_is_upgraded_once_even_if_asked_twice(tmp_path):
    if compiled.find_compiler() is None:
        pytest.skip("no C compiler")
    with compiled.settings(compile=True, cache_dir=str(tmp_path)):
        model = fitting_model(CASES["III"])
        compiled.prepare(model)
        compiled.kernels(model)
        compiled.kernels(fitting_model(CASES["III"]))  # a second process while the first upgrade runs
        assert len(list(tmp_path.glob("ggfit-model-*.upgrading"))) <= 1
        assert compiled.wait_for_upgrades(tmp_path)
        assert _tier(tmp_path, model) == "final"


def test_without_prepare_a_cold_cache_builds_the_final_library_at_once(tmp_path):
    if compiled.find_compiler() is None:
        pytest.skip("no C compiler")
    with compiled.settings(compile=True, cache_dir=str(tmp_path)):
        model = fitting_model(CASES["II"])
        assert compiled.kernels(model).compiled
        assert _tier(tmp_path, model) == "final" and not list(tmp_path.glob("ggfit-model-*.upgrading"))
        assert len(list(tmp_path.glob("ggfit-*.so"))) == 1


def test_the_model_key_follows_the_model_and_the_flags(monkeypatch):
    key = compiled.model_key(fitting_model(CASES["I"]), "gcc")
    assert compiled.model_key(fitting_model(CASES["I"]), "gcc") == key  # a fresh, equal model: the same key
    assert compiled.model_key(fitting_model(CASES["II"]), "gcc") != key
    assert compiled.model_key(fitting_model(CASES["I"], damper_bias=True), "gcc") != key
    monkeypatch.setattr(compiled, "FAST_CFLAGS", ("-O3", "-fPIC", "-shared"))  # the fit's models' final flags
    assert compiled.model_key(fitting_model(CASES["I"]), "gcc") != key
    assert compiled.final_flags(fitting_model(CASES["I"])) == ("-O3", "-fPIC", "-shared")
    assert compiled.final_flags(extended_model(fitting_model(CASES["I"]))) == compiled.CFLAGS  # the consider model


def test_a_first_library_is_kept_when_the_background_build_cannot_start(monkeypatch, tmp_path):
    if compiled.find_compiler() is None:
        pytest.skip("no C compiler")
    real = compiled.subprocess.run

    def no_shell(command, *args, **kwargs):
        if command[0] == "/bin/sh":
            raise FileNotFoundError(command[0])
        return real(command, *args, **kwargs)

    monkeypatch.setattr(compiled.subprocess, "run", no_shell)
    with compiled.settings(compile=True, cache_dir=str(tmp_path)):
        model = fitting_model(CASES["I"], damper_bias=True)
        compiled.prepare(model)
        assert compiled.kernels(model).compiled  # on the first library, not the virtual machine
        assert _tier(tmp_path, model) == "first"
        assert not list(tmp_path.glob("ggfit-model-*.upgrading")) and not list(tmp_path.glob(".build-*"))
