"""Type stubs of the ``tiltsim`` package: the API of ``tiltsim._tiltsim``, re-exported."""

from ._tiltsim import STATE_NAMES as STATE_NAMES
from ._tiltsim import Aircraft as Aircraft
from ._tiltsim import CheckcaseResult as CheckcaseResult
from ._tiltsim import ConfigError as ConfigError
from ._tiltsim import DataError as DataError
from ._tiltsim import FileError as FileError
from ._tiltsim import RunError as RunError
from ._tiltsim import TiltsimError as TiltsimError
from ._tiltsim import LinearModel as LinearModel
from ._tiltsim import Mode as Mode
from ._tiltsim import TrimError as TrimError
from ._tiltsim import TrimResult as TrimResult
from ._tiltsim import envelope as envelope
from ._tiltsim import care as care
from ._tiltsim import dare as dare
from ._tiltsim import lqr as lqr
from ._tiltsim import dlqr as dlqr
from ._tiltsim import kalman as kalman
from ._tiltsim import dkalman as dkalman
from ._tiltsim import linearize as linearize
from ._tiltsim import trim as trim
from ._tiltsim import __version__ as __version__
from ._tiltsim import atmosphere as atmosphere
from ._tiltsim import checkcase_files as checkcase_files
from ._tiltsim import run_checkcase as run_checkcase
from ._tiltsim import Log as Log
from ._tiltsim import RunResult as RunResult
from ._tiltsim import read_log as read_log
from ._tiltsim import run as run
from ._campaign import campaign as campaign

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
