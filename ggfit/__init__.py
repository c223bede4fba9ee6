"""ggfit: attitude estimation and prediction of the gravity-gradient satellite of NASA TN D-5592.

The public face: what a notebook, a study or the command line imports. Most names load on first
use (PEP 562), the notebook pipeline `ggfit.fit`, `ggfit.observe` and `ggfit.predict` (api.py) too,
so `python -m ggfit` installs its signal handlers before CasADi loads.
"""

from importlib import import_module

_HOME = {
    "ACTUAL": "model.satellite",
    "ASSUMED": "model.satellite",
    "SATELLITES": "model.satellite",
    "Satellite": "model.satellite",
    "CASES": "model.cases",
    "Case": "model.cases",
    "Physics": "model.dynamics",
    "build_model": "model.dynamics",
    "UNKNOWNS": "model.unknowns",
    "parse_unknowns": "model.unknowns",
    "parse_prior": "model.unknowns",
    "INSTRUMENTS": "model.instruments",
    "Trajectory": "simulation.simulate",
    "read_record": "io.record",
    "write_record": "io.record",
    "readings_from_record": "estimation.measurements",
    "FitOptions": "estimation.fit",
    "FitResult": "estimation.fit",
    "Fitter": "estimation.fit",
    "METHODS": "estimation.fit",
    "fitting_model": "estimation.fit",
    "MultipleShooting": "estimation.shooting",
    "Quasilinearization": "estimation.quasilinear",
    "TwinFit": "experiment.twin",
    "twin_fit": "experiment.twin",
    "attitude_error": "experiment.twin",
    "fit_report": "experiment.report",
    "observability_report": "experiment.observability",
    "FittedSatellite": "experiment.predict",
    "Prediction": "experiment.predict",
    "load_fit": "experiment.predict",
    "GGFitError": "support.errors",
    "Predicted": "api",
    "fit": "api",
    "observe": "api",
    "predict": "api",
}

__all__ = [
    "ACTUAL",
    "ASSUMED",
    "CASES",
    "INSTRUMENTS",
    "METHODS",
    "SATELLITES",
    "UNKNOWNS",
    "Case",
    "FitOptions",
    "FitResult",
    "FittedSatellite",
    "Fitter",
    "GGFitError",
    "MultipleShooting",
    "Physics",
    "Predicted",
    "Prediction",
    "Quasilinearization",
    "Satellite",
    "Trajectory",
    "TwinFit",
    "__version__",
    "attitude_error",
    "build_model",
    "fit",
    "fit_report",
    "fitting_model",
    "load_fit",
    "observability_report",
    "observe",
    "parse_prior",
    "parse_unknowns",
    "predict",
    "read_record",
    "readings_from_record",
    "twin_fit",
    "write_record",
]


def __getattr__(name):
    if name == "__version__":  # importlib.metadata loads only when asked (30 ms of every import otherwise)
        from ggfit.experiment.fit_file import ggfit_version

        return ggfit_version()
    if name not in _HOME:
        raise AttributeError(f"module 'ggfit' has no attribute {name!r}")
    return getattr(import_module(f".{_HOME[name]}", __name__), name)


def __dir__():
    return __all__
