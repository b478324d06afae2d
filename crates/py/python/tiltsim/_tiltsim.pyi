"""Type stubs of the extension module ``tiltsim._tiltsim`` (hand-written; checked with
``python -m mypy.stubtest tiltsim``)."""

import os
from collections.abc import Mapping
from typing import Any, Literal, TypedDict, final, overload

import numpy as np
import numpy.typing as npt
from typing_extensions import TypeAlias

__all__ = [
    "__version__",
    "atmosphere",
    "run_checkcase",
    "checkcase_files",
    "CheckcaseResult",
    "Aircraft",
    "STATE_NAMES",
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

STATE_NAMES: list[str]

class _AircraftReport(TypedDict):
    mass_kg: float
    weight_n: float
    cg_hover_b_m: _Float64Array
    inertia_hover_b_kgm2: _Float64Array
    cg_cruise_b_m: _Float64Array
    inertia_cruise_b_kgm2: _Float64Array
    hover_status: str
    hover_thrust_n: _Float64Array
    hover_speed_revps: _Float64Array
    hover_speed_reachable: list[bool]
    hover_power_w: _Float64Array
    max_static_thrust_n: _Float64Array
    thrust_to_weight: float
    cl_max: float
    alpha_cl_max_rad: float
    stall_speed_mps: float
    max_level_speed_mps: float | None
    level_speed_status: Literal[
        "found",
        "beyond_propeller_limit",
        "above_search_limit",
        "below_stall",
        "not_applicable",
    ]

class _HoverPoint(TypedDict):
    rotor_speed_revps: _Float64Array
    tilt_rad: _Float64Array

class _Derivative(TypedDict):
    state_dot: _Float64Array
    v_dot_b_mps2: _Float64Array
    omega_dot_b_radps2: _Float64Array
    force_aero_b_n: _Float64Array
    moment_aero_b_nm: _Float64Array
    force_rotor_b_n: _Float64Array
    moment_rotor_b_nm: _Float64Array
    force_gear_b_n: _Float64Array
    moment_gear_b_nm: _Float64Array
    force_external_b_n: _Float64Array
    moment_external_b_nm: _Float64Array
    gravity_b_n: _Float64Array
    thrust_n: _Float64Array
    tilt_rate_radps: _Float64Array
    alpha_rad: float
    beta_rad: float
    airspeed_mps: float
    dynamic_pressure_pa: float
    load_factor_b: _Float64Array
    airframe_load_factor: float
    propeller_load_factor: float
    mass_kg: float
    cg_b_m: _Float64Array
    inertia_b_kgm2: _Float64Array

@final
class Aircraft:
    def __new__(cls, path: str | os.PathLike[str]) -> Aircraft: ...
    @property
    def name(self) -> str: ...
    @property
    def path(self) -> str: ...
    @property
    def rotor_names(self) -> list[str]: ...
    @property
    def surface_names(self) -> list[str]: ...
    @property
    def rotor_count(self) -> int: ...
    @property
    def surface_count(self) -> int: ...
    @property
    def mass_kg(self) -> float: ...
    @property
    def hover_tilts_deg(self) -> _Float64Array: ...
    @property
    def cruise_tilts_deg(self) -> _Float64Array: ...
    def report(self) -> _AircraftReport: ...
    def hover_point(self) -> _HoverPoint: ...
    def derivative(
        self,
        state: Mapping[str, npt.ArrayLike],
        commands: Mapping[str, npt.ArrayLike] | None = None,
        wind_ned_mps: npt.ArrayLike | None = None,
        earth: Literal["flat", "wgs84"] = "flat",
        altitude_m: float = 0.0,
        ground_altitude_m: float | None = None,
    ) -> _Derivative: ...

class TiltsimError(Exception): ...
class ConfigError(TiltsimError): ...
class DataError(TiltsimError): ...
class RunError(TiltsimError): ...
class FileError(TiltsimError): ...
