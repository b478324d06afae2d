"""Type stubs of the extension module ``tiltsim._tiltsim`` (hand-written; checked with
``python -m mypy.stubtest tiltsim``)."""

import os
from typing import Any, TypedDict, final, overload

import numpy as np
import numpy.typing as npt
from typing_extensions import TypeAlias

__all__ = [
    "__version__",
    "atmosphere",
    "run_checkcase",
    "checkcase_files",
    "CheckcaseResult",
    "TiltsimError",
    "ConfigError",
    "DataError",
    "RunError",
    "FileError",
]

__version__: str

_Float64Array: TypeAlias = npt.NDArray[np.float64]

class _AirState(TypedDict):
    temperature_k: float
    pressure_pa: float
    density_kgpm3: float
    speed_of_sound_mps: float
    dynamic_viscosity_pas: float

class _AirStateArrays(TypedDict):
    temperature_k: _Float64Array
    pressure_pa: _Float64Array
    density_kgpm3: _Float64Array
    speed_of_sound_mps: _Float64Array
    dynamic_viscosity_pas: _Float64Array

# The functional form, because "pass" is a keyword.
_ColumnComparison = TypedDict(
    "_ColumnComparison",
    {
        "column": str,
        "tools": int,
        "max_error": float,
        "max_error_time_s": float,
        "tool_spread": float,
        "tolerance": float,
        "pass": bool,
    },
)

@overload
def atmosphere(
    altitude_m: float | np.floating[Any] | np.integer[Any],
    temperature_offset_k: float = 0.0,
) -> _AirState: ...
@overload
def atmosphere(
    altitude_m: npt.ArrayLike, temperature_offset_k: float = 0.0
) -> _AirStateArrays: ...
def run_checkcase(path: str | os.PathLike[str]) -> CheckcaseResult: ...
def checkcase_files() -> list[str]: ...
@final
class CheckcaseResult:
    @property
    def name(self) -> str: ...
    @property
    def description(self) -> str: ...
    @property
    def columns(self) -> dict[str, _Float64Array]: ...
    @property
    def comparison(self) -> list[_ColumnComparison]: ...
    @property
    def passed(self) -> bool: ...
    @property
    def run_seconds(self) -> float: ...

class TiltsimError(Exception): ...
class ConfigError(TiltsimError): ...
class DataError(TiltsimError): ...
class RunError(TiltsimError): ...
class FileError(TiltsimError): ...
