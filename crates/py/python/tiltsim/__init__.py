"""tiltsim: flight dynamics of tilt-rotor VTOL aircraft, from Python.

A thin layer over the Rust library that the ``tiltsim`` command runs; every number comes
from that code. SI units unless a name says otherwise.

- :func:`atmosphere` -- U.S. Standard Atmosphere 1976 on a float or an array-like.
- :func:`run_checkcase` -- fly one NESC check-case file and compare it with the reference
  tools; returns a :class:`CheckcaseResult`. :func:`checkcase_files` lists the shipped ones.
- :class:`Aircraft` -- an aircraft file loaded: labels, derived properties
  (:meth:`Aircraft.report`), hover point and the model's state derivative at a state
  (:meth:`Aircraft.derivative`, entries of ``state_dot`` named by :data:`STATE_NAMES`).
- Errors: every exception raised by tiltsim is a :class:`TiltsimError`:
  :class:`ConfigError` (bad case or vehicle file), :class:`DataError` (bad data file),
  :class:`FileError` (unreadable file), :class:`RunError` (run not completed). The message
  is the same text the command-line tool prints (``file: key: reason``).
"""

from ._tiltsim import (
    STATE_NAMES,
    Aircraft,
    CheckcaseResult,
    ConfigError,
    DataError,
    FileError,
    RunError,
    TiltsimError,
    __version__,
    atmosphere,
    checkcase_files,
    run_checkcase,
)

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
]
