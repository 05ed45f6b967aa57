"""urva-exudyn: tram vibrations from the wheel/rail contact to the ground.

The public API mirrors the ``urva`` command line:

* :func:`load_scenario` - a scenario TOML (the built-in default when no path) with overrides;
* :func:`simulate` - the pass-by in Exudyn -> :class:`~urva_exudyn.passby.PassBy`;
* :func:`propagate` - sleeper forces -> ground motion (pure numpy);
* :func:`run` - the whole job (pass-by, soil, indicators) -> :class:`~urva_exudyn.job.RunResult`;
* :func:`receptance` and :func:`identify_track` - track receptance (eq. 1) and identification;
* :func:`periodic_receptance` and :func:`decay_rate` (:func:`urva_exudyn.track_decay.track_decay_rate`) - the
  infinite periodic track's receptance and the track decay rate of EN 15461;
* :func:`indicators` - standard vibration indicators of a ground channel;
* :func:`sweep` (:func:`urva_exudyn.sweeps.run_sweep`) - parametric studies on a local process pool or a Dask cluster, resumable;
* :func:`diagnose` (:func:`urva_exudyn.diagnosis.diagnose`) - where and why a simulation misses a measurement;
* :func:`read_measurement` - a measurement folder (runs of measurement.toml + signals.csv) or UFF58 file.

Names are imported lazily, so ``import urva_exudyn`` stays cheap.
"""
from importlib import import_module

from .errors import InputError, SolverError, UrvaError

__version__ = "0.1.0"

#: public name -> (module, attribute)
_LAZY = {
    "load_scenario": (".scenario", "load_scenario"),
    "simulate": (".passby", "simulate"),
    "propagate": (".soil", "propagate"),
    "run": (".job", "run"),
    "receptance": (".track_receptance", "receptance"),
    "identify_track": (".identify", "identify_track"),
    "periodic_receptance": (".receptance_periodic", "periodic_receptance"),
    "decay_rate": (".track_decay", "track_decay_rate"),
    "indicators": (".metrics", "indicators"),
    "read_measurement": (".measurement", "read_measurement"),
    "sweep": (".sweeps", "run_sweep"),
    "diagnose": (".diagnosis", "diagnose"),
}

__all__ = ["InputError", "SolverError", "UrvaError", "__version__", *_LAZY]


def __getattr__(name):
    if name in _LAZY:
        module, attribute = _LAZY[name]
        return getattr(import_module(module, __name__), attribute)
    raise AttributeError(f"module 'urva_exudyn' has no attribute {name!r}")


def __dir__():
    # the lazy names too, so that help(urva_exudyn) and tab completion list (and load) them
    return sorted(set(globals()) | set(_LAZY))
