"""ggfit: attitude estimation and prediction of the gravity-gradient satellite of NASA TN D-5592.

The public face: what a notebook, a study or the command line imports. Most names load on first
use (PEP 562). `ggfit.fit`, `ggfit.observe` and `ggfit.predict` are the notebook pipeline (api.py),
imported at once: a submodule's first import would otherwise bind its name over the function's.
The modules of those names are reached as `from ggfit.predict import predict`.
"""

from importlib import import_module

_HOME = {
    "ACTUAL": "satellite", "ASSUMED": "satellite", "SATELLITES": "satellite", "Satellite": "satellite",
    "CASES": "cases", "Case": "cases",
    "Physics": "dynamics", "build_model": "dynamics",
    "UNKNOWNS": "unknowns", "parse_unknowns": "unknowns", "parse_prior": "unknowns",
    "INSTRUMENTS": "instruments",
    "Trajectory": "simulate", "read_record": "record", "write_record": "record",
    "readings_from_record": "measurements",
    "FitOptions": "fit", "FitResult": "fit", "Fitter": "fit", "METHODS": "fit", "fitting_model": "fit",
    "MultipleShooting": "shooting", "ShootingOptions": "shooting", "Quasilinearization": "quasilinear",
    "TwinFit": "twin", "twin_fit": "twin", "attitude_error": "twin",
    "fit_report": "report", "observability_report": "observability",
    "FittedSatellite": "predict", "Prediction": "predict", "load_fit": "predict",
    "GGFitError": "errors",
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
    "Fit",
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
    "ShootingOptions",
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
        from .fit_file import ggfit_version

        return ggfit_version()
    if name not in _HOME:
        raise AttributeError(f"module 'ggfit' has no attribute {name!r}")
    return getattr(import_module(f".{_HOME[name]}", __name__), name)


def __dir__():
    return __all__


from .api import Fit, Predicted, fit, observe, predict
