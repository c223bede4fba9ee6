"""The compiled model's index (issue 10): a warm process finds the library without generating C; prepare() compiles
in the background and kernels() collects it; a bad index is never trusted."""

from __future__ import annotations

import pytest

from ggfit import compiled
from ggfit.cases import CASES
from ggfit.fit import fitting_model


def _no_codegen(*_):
    raise AssertionError("the C was generated although the index names a verified library")


def test_prepare_then_kernels_then_a_warm_model_loads_through_the_index(monkeypatch, tmp_path):
    if compiled.find_compiler() is None:
        pytest.skip("no C compiler")
    with compiled.settings(compile=True, cache_dir=str(tmp_path)):
        model = fitting_model(CASES["IV"])
        compiled.prepare(model)
        assert list(tmp_path.glob(".build-*"))  # gcc is running in its temporary folder
        assert compiled.kernels(model).compiled
        assert not list(tmp_path.glob(".build-*")) and not compiled._PENDING
        (index,) = tmp_path.glob("ggfit-model-*.index")
        monkeypatch.setattr(compiled, "generate_source", _no_codegen)
        compiled.prepare(fitting_model(CASES["IV"]))  # warm: nothing to start
        assert compiled.kernels(fitting_model(CASES["IV"])).compiled
        monkeypatch.undo()
        key = compiled.model_key(model, compiled.find_compiler())
        for bad in ("../elsewhere.so", "ggfit-0000.so", ""):
            index.write_text(bad + "\n")
            assert compiled._indexed_library(tmp_path, key) is None
            assert compiled.kernels(fitting_model(CASES["IV"])).compiled  # found again by its source's key
            assert compiled._indexed_library(tmp_path, key) is not None  # and the index rewritten


def test_the_model_key_follows_the_model_and_the_flags(monkeypatch):
    key = compiled.model_key(fitting_model(CASES["I"]), "gcc")
    assert compiled.model_key(fitting_model(CASES["I"]), "gcc") == key  # a fresh, equal model: the same key
    assert compiled.model_key(fitting_model(CASES["II"]), "gcc") != key
    assert compiled.model_key(fitting_model(CASES["I"], damper_bias=True), "gcc") != key
    monkeypatch.setattr(compiled, "CFLAGS", ("-O3", "-fPIC", "-shared"))
    assert compiled.model_key(fitting_model(CASES["I"]), "gcc") != key
