"""ggfit: attitude estimation and prediction of the gravity-gradient satellite of NASA TN D-5592.

The public names load on first use (PEP 562), `ggfit.fit`, `ggfit.observe` and `ggfit.predict` (api.py)
too, so `python -m ggfit` installs its signal handlers before CasADi loads.
"""

from importlib import import_module

_HOME = {name: home for home, names in {  # each public name by the module that defines it
    "model.satellite": "ACTUAL ASSUMED SATELLITES Satellite",
    "model.cases": "CASES Case",
    "model.dynamics": "Physics build_model",
    "model.unknowns": "UNKNOWNS parse_unknowns parse_prior",
    "model.instruments": "INSTRUMENTS",
    "simulation.simulate": "Trajectory",
    "io.record": "read_record write_record",
    "estimation.measurements": "readings_from_record",
    "estimation.fit": "FitOptions FitResult Fitter METHODS fitting_model",
    "estimation.shooting": "MultipleShooting",
    "estimation.quasilinear": "Quasilinearization",
    "experiment.twin": "TwinFit twin_fit attitude_error",
    "experiment.report": "fit_report",
    "experiment.observability": "observability_report",
    "experiment.predict": "FittedSatellite Prediction load_fit",
    "support.errors": "GGFitError",
    "api": "Predicted fit observe predict",
}.items() for name in names.split()}

__all__ = [
    "ACTUAL", "ASSUMED", "CASES", "INSTRUMENTS", "METHODS", "SATELLITES", "UNKNOWNS", "Case", "FitOptions", "FitResult",
    "FittedSatellite", "Fitter", "GGFitError", "MultipleShooting", "Physics", "Predicted", "Prediction",
    "Quasilinearization", "Satellite", "Trajectory", "TwinFit", "__version__", "attitude_error", "build_model", "fit",
    "fit_report", "fitting_model", "load_fit", "observability_report", "observe", "parse_prior", "parse_unknowns",
    "predict", "read_record", "readings_from_record", "twin_fit", "write_record",
]


def __getattr__(name):
    if name == "__version__":  # importlib.metadata loads only when asked
        from ggfit.experiment.fit_file import ggfit_version

        return ggfit_version()
    if name not in _HOME:
        raise AttributeError(f"module 'ggfit' has no attribute {name!r}")
    return getattr(import_module(f".{_HOME[name]}", __name__), name)


def __dir__():
    return __all__
