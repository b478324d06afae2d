"""tiltsim: flight dynamics of tilt-rotor VTOL aircraft, from Python.

A thin layer over the Rust library that the ``tiltsim`` command runs; every number comes
from that code. SI units unless a name says otherwise.

- :func:`atmosphere` -- U.S. Standard Atmosphere 1976 on a float or an array-like.
- :func:`run_checkcase` -- fly one NESC check-case file and compare it with the reference
  tools; returns a :class:`CheckcaseResult`. :func:`checkcase_files` lists the shipped ones.
- :class:`Aircraft` -- an aircraft file loaded: labels, derived properties
  (:meth:`Aircraft.report`), hover point and the model's state derivative at a state
  (:meth:`Aircraft.derivative`, entries of ``state_dot`` named by :data:`STATE_NAMES`).
- :func:`trim` -- the trim presets of ``tiltsim trim`` (hover, climb, level, turn; failed
  rotors); returns a :class:`TrimResult` with numpy arrays, or raises :class:`TrimError`
  carrying the best point found.
- :func:`linearize` -- A, B, C, D about a trim or any state (``tiltsim linearize``), as a
  :class:`LinearModel` with names, units, :meth:`LinearModel.modes` (:class:`Mode`) and
  :meth:`LinearModel.to_statespace` (python-control).
- :func:`envelope` -- the level-flight envelope over airspeed x tilt (``tiltsim
  envelope``) as numpy arrays.
- :func:`care`, :func:`dare`, :func:`lqr`, :func:`dlqr`, :func:`kalman`,
  :func:`dkalman` -- the continuous and discrete algebraic Riccati equations (stabilizing
  solutions, as ``scipy.linalg.solve_continuous_are`` / ``solve_discrete_are``) and the
  LQR and Kalman gains built on them, on numpy arrays (the solvers ``tiltsim design``
  uses).
- :func:`run` -- fly a scenario file (or dict) with the software-in-the-loop runner of
  ``tiltsim run``; returns a :class:`RunResult`: every signal as a numpy array, the
  criteria, events and divergence, :meth:`RunResult.summary`,
  :meth:`RunResult.to_pandas`, and optionally an MCAP log (``log=``) that
  :func:`read_log` reads back as a :class:`Log` (numpy arrays per channel and field).
- :func:`campaign` -- a Monte Carlo robustness campaign of a scenario (sampled aircraft
  parameters, sensor and turbulence seeds, rotor failures) fanned out over a Dask cluster
  (a ``LocalCluster`` by default, any cluster by ``address`` or ``client``), or flown in
  this process with ``serial=True``; returns a numpy structured array of outcomes, the
  same table whichever way it was flown.
- Errors: every exception raised by tiltsim is a :class:`TiltsimError`:
  :class:`ConfigError` (bad case, vehicle or scenario file), :class:`DataError` (bad
  data file), :class:`FileError` (unreadable file or log), :class:`RunError` (run not
  completed) and its subclass :class:`TrimError` (trim not converged). The message is
  the same text the command-line tool prints (``file: key: reason``). Invalid function
  arguments raise ``ValueError`` or ``TypeError`` naming the parameter.

Example (from the repository root)::

    import tiltsim

    r = tiltsim.trim("assets/aircraft/evtol_8prop.toml", "hover")
    print(r)                                   # the report of ``tiltsim trim``
    lm = tiltsim.linearize(r.aircraft, r, states="u,w,q,theta")
    lm.A, lm.B, [m for m in lm.modes() if m.unstable]
"""

from ._tiltsim import (
    STATE_NAMES,
    Aircraft,
    CheckcaseResult,
    ConfigError,
    DataError,
    FileError,
    LinearModel,
    Log,
    Mode,
    RunError,
    RunResult,
    TiltsimError,
    TrimError,
    TrimResult,
    __version__,
    atmosphere,
    care,
    checkcase_files,
    dare,
    dkalman,
    dlqr,
    envelope,
    kalman,
    linearize,
    lqr,
    read_log,
    run,
    run_checkcase,
    trim,
)
from ._campaign import campaign

__all__ = [
    "Aircraft",
    "STATE_NAMES",
    "CheckcaseResult",
    "ConfigError",
    "DataError",
    "FileError",
    "RunError",
    "TiltsimError",
    "__version__",
    "atmosphere",
    "checkcase_files",
    "run_checkcase",
    "trim",
    "linearize",
    "envelope",
    "care",
    "dare",
    "lqr",
    "dlqr",
    "kalman",
    "dkalman",
    "TrimResult",
    "LinearModel",
    "Mode",
    "TrimError",
    "run",
    "read_log",
    "RunResult",
    "Log",
    "campaign",
]
