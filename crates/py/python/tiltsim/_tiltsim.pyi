"""Type stubs of the extension module ``tiltsim._tiltsim`` (hand-written; checked with
``python -m mypy.stubtest tiltsim``)."""

import os
from collections.abc import Mapping, Sequence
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
    "run",
    "read_log",
    "RunResult",
    "Log",
    "campaign_spec",
    "campaign_runs",
    "campaign_all",
    "TiltsimError",
    "ConfigError",
    "DataError",
    "RunError",
    "TrimError",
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

_Preset: TypeAlias = Literal["hover", "climb", "level", "turn"]
_TrimStatus: TypeAlias = Literal[
    "converged", "singular_jacobian", "no_progress", "max_iterations", "invalid_problem"
]
_RotorRef: TypeAlias = int | str
_AircraftArg: TypeAlias = Aircraft | str | os.PathLike[str]
_Names: TypeAlias = str | Sequence[str]

class _TrimStateDict(TypedDict):
    pos_ned_m: _Float64Array
    q_nb: _Float64Array
    v_b_mps: _Float64Array
    omega_b_radps: _Float64Array
    rotor_speed_revps: _Float64Array
    tilt_rad: _Float64Array
    surface_rad: _Float64Array

class _TrimCommands(TypedDict):
    rotor_speed_revps: _Float64Array
    tilt_rad: _Float64Array
    surface_rad: _Float64Array

class _TrimCondition(TypedDict):
    airspeed_mps: float
    climb_mps: float
    vertical_accel_mps2: float
    turn_rate_degps: float
    altitude_m: float

def trim(
    aircraft: _AircraftArg,
    preset: _Preset = "hover",
    *,
    speed_mps: float = 0.0,
    climb_mps: float = 0.0,
    vertical_accel_mps2: float = 0.0,
    tilt_deg: float | Literal["free"] | None = None,
    turn_rate_degps: float | None = None,
    bank_deg: float | None = None,
    altitude_m: float = 0.0,
    failed_rotors: _RotorRef | Sequence[_RotorRef] | None = None,
    failed_speed_revps: float = 0.0,
    max_pitch_deg: float = 15.0,
    speed_groups: Sequence[Sequence[_RotorRef]] | None = None,
    held_speed_revps: float = 0.0,
    tolerance: float = 1e-10,
    max_iterations: int = 60,
    minimize_peak_speed: bool = True,
) -> TrimResult: ...
@final
class TrimResult:
    @property
    def aircraft(self) -> Aircraft: ...
    @property
    def preset(self) -> _Preset: ...
    @property
    def status(self) -> _TrimStatus: ...
    @property
    def converged(self) -> bool: ...
    @property
    def reason(self) -> str: ...
    @property
    def diagnostics(self) -> list[str]: ...
    @property
    def condition(self) -> _TrimCondition: ...
    @property
    def failed_rotors(self) -> list[int]: ...
    @property
    def state(self) -> _Float64Array: ...
    @property
    def state_dict(self) -> _TrimStateDict: ...
    @property
    def commands(self) -> _TrimCommands: ...
    @property
    def rotor_speed_revps(self) -> _Float64Array: ...
    @property
    def tilt_deg(self) -> _Float64Array: ...
    @property
    def surface_deg(self) -> _Float64Array: ...
    @property
    def thrust_n(self) -> _Float64Array: ...
    @property
    def euler_deg(self) -> _Float64Array: ...
    @property
    def alpha_deg(self) -> float: ...
    @property
    def beta_deg(self) -> float: ...
    @property
    def airspeed_mps(self) -> float: ...
    @property
    def mass_kg(self) -> float: ...
    @property
    def weight_n(self) -> float: ...
    @property
    def airframe_load_factor(self) -> float: ...
    @property
    def propeller_load_factor(self) -> float: ...
    @property
    def unknown_names(self) -> list[str]: ...
    @property
    def units(self) -> list[str]: ...
    @property
    def unknowns(self) -> _Float64Array: ...
    @property
    def bounds(self) -> _Float64Array: ...
    @property
    def active_bounds(self) -> list[str]: ...
    @property
    def active_bound_details(self) -> list[str]: ...
    @property
    def residual_names(self) -> list[str]: ...
    @property
    def residual(self) -> _Float64Array: ...
    @property
    def residual_norm(self) -> float: ...
    @property
    def iterations(self) -> int: ...
    @property
    def evaluations(self) -> int: ...
    def summary(self) -> str: ...

def linearize(
    aircraft: _AircraftArg,
    point: TrimResult | Mapping[str, npt.ArrayLike] | npt.ArrayLike,
    commands: Mapping[str, npt.ArrayLike] | None = None,
    *,
    states: _Names | None = None,
    inputs: _Names | None = None,
    outputs: _Names | None = None,
    wind_ned_mps: npt.ArrayLike | None = None,
    earth: Literal["flat", "wgs84"] | None = None,
    altitude_m: float | None = None,
    ground_altitude_m: float | None = None,
) -> LinearModel: ...
@final
class LinearModel:
    @property
    def A(self) -> _Float64Array: ...
    @property
    def B(self) -> _Float64Array: ...
    @property
    def C(self) -> _Float64Array: ...
    @property
    def D(self) -> _Float64Array: ...
    @property
    def state_names(self) -> list[str]: ...
    @property
    def input_names(self) -> list[str]: ...
    @property
    def output_names(self) -> list[str]: ...
    @property
    def state_units(self) -> list[str]: ...
    @property
    def input_units(self) -> list[str]: ...
    @property
    def output_units(self) -> list[str]: ...
    @property
    def x0(self) -> _Float64Array: ...
    @property
    def u0(self) -> _Float64Array: ...
    @property
    def jacobian_error(self) -> float: ...
    def modes(self) -> list[Mode]: ...
    def eigenvalues(self) -> npt.NDArray[np.complex128]: ...
    def summary(self) -> str: ...
    def to_statespace(self) -> Any: ...

@final
class Mode:
    @property
    def eigenvalue(self) -> complex: ...
    @property
    def real(self) -> float: ...
    @property
    def imag(self) -> float: ...
    @property
    def oscillatory(self) -> bool: ...
    @property
    def natural_frequency_radps(self) -> float: ...
    @property
    def damping_ratio(self) -> float: ...
    @property
    def time_constant_s(self) -> float: ...
    @property
    def dominant_states(self) -> list[tuple[str, float]]: ...
    @property
    def unstable(self) -> bool: ...

class _Envelope(TypedDict):
    speeds_mps: _Float64Array
    tilts_deg: _Float64Array
    trimmed: npt.NDArray[np.bool_]
    status: list[list[_TrimStatus]]
    residual: _Float64Array
    iterations: npt.NDArray[np.int64]
    pitch_deg: _Float64Array
    pitch_surface_deg: _Float64Array
    peak_speed_fraction: _Float64Array
    airframe_load_factor: _Float64Array
    propeller_load_factor: _Float64Array
    rotor_speed_revps: _Float64Array
    tilt_min_deg: _Float64Array
    tilt_max_deg: _Float64Array
    trimmed_count: npt.NDArray[np.int64]
    eta_airframe_max: _Float64Array
    phase: list[Literal["hover", "transition", "cruise"]]
    weight_n: float
    cl_max: float
    stall_speed_mps: float
    hover_limit_mps: float
    cruise_from_mps: float

def envelope(
    aircraft: _AircraftArg,
    speeds_mps: npt.ArrayLike | None = None,
    tilts_deg: npt.ArrayLike | None = None,
    *,
    altitude_m: float = 0.0,
    max_pitch_deg: float = 15.0,
) -> _Envelope: ...

def care(
    a: npt.ArrayLike, b: npt.ArrayLike, q: npt.ArrayLike, r: npt.ArrayLike
) -> _Float64Array: ...
def dare(
    a: npt.ArrayLike, b: npt.ArrayLike, q: npt.ArrayLike, r: npt.ArrayLike
) -> _Float64Array: ...
def lqr(
    a: npt.ArrayLike, b: npt.ArrayLike, q: npt.ArrayLike, r: npt.ArrayLike
) -> tuple[_Float64Array, _Float64Array]: ...
def dlqr(
    a: npt.ArrayLike, b: npt.ArrayLike, q: npt.ArrayLike, r: npt.ArrayLike
) -> tuple[_Float64Array, _Float64Array]: ...
def kalman(
    a: npt.ArrayLike, c: npt.ArrayLike, w: npt.ArrayLike, v: npt.ArrayLike
) -> tuple[_Float64Array, _Float64Array]: ...
def dkalman(
    a: npt.ArrayLike, c: npt.ArrayLike, w: npt.ArrayLike, v: npt.ArrayLike
) -> tuple[_Float64Array, _Float64Array]: ...

_PathArg: TypeAlias = str | os.PathLike[str]
_Verdict: TypeAlias = Literal["PASS", "FAIL", "DIVERGED"]

class _Criterion(TypedDict):
    name: str
    signal: str
    passed: bool
    margin: float
    worst_value: float
    worst_time_s: float
    bounds: str

class _Event(TypedDict):
    time_s: float
    kind: Literal["info", "warning", "failure", "criterion"]
    text: str

class _Divergence(TypedDict):
    time_s: float
    state: str
    value: float
    reason: str
    message: str

class _RunLogInfo(TypedDict):
    path: str
    messages: dict[str, int]
    total_messages: int
    chunks: int
    bytes: int

class _RunFiles(TypedDict, total=False):
    csv: str
    json: str
    svg: str
    png: str

def run(
    scenario: _PathArg | Mapping[str, Any],
    *,
    seed: int | None = None,
    log: _PathArg | None = None,
    out: _PathArg | None = None,
) -> RunResult: ...
@final
class RunResult:
    @property
    def name(self) -> str: ...
    @property
    def scenario_path(self) -> str: ...
    @property
    def scenario_text(self) -> str: ...
    @property
    def seed(self) -> int: ...
    @property
    def names(self) -> list[str]: ...
    @property
    def time(self) -> _Float64Array: ...
    @property
    def signals(self) -> dict[str, _Float64Array]: ...
    @property
    def passed(self) -> bool: ...
    @property
    def verdict(self) -> _Verdict: ...
    @property
    def criteria(self) -> list[_Criterion]: ...
    @property
    def events(self) -> list[_Event]: ...
    @property
    def divergence(self) -> _Divergence | None: ...
    @property
    def summary_json(self) -> dict[str, Any]: ...
    @property
    def simulated_s(self) -> float: ...
    @property
    def wall_s(self) -> float: ...
    @property
    def real_time_factor(self) -> float: ...
    @property
    def steps(self) -> int: ...
    @property
    def evaluations(self) -> int: ...
    @property
    def log(self) -> _RunLogInfo | None: ...
    @property
    def log_path(self) -> str | None: ...
    @property
    def files(self) -> _RunFiles | None: ...
    def __getitem__(self, name: str, /) -> _Float64Array: ...
    def __contains__(self, name: str, /) -> bool: ...
    def __len__(self) -> int: ...
    def to_numpy(self) -> _Float64Array: ...
    def to_pandas(self) -> Any: ...
    def summary(self) -> str: ...

class _ReadStatus(TypedDict):
    complete: bool
    truncated: str | None
    bytes: int
    complete_bytes: int
    data_end: bool
    summary_present: bool
    chunks: int
    messages: int
    expected_messages: dict[str, int] | None

class _ChannelInfo(TypedDict):
    topic: str
    schema_name: str
    schema_encoding: str
    message_encoding: str
    messages: int
    undecoded: int
    fields: list[str]
    text_fields: list[str]

def read_log(path: _PathArg) -> Log: ...
@final
class Log:
    @property
    def path(self) -> str: ...
    @property
    def topics(self) -> list[str]: ...
    @property
    def metadata(self) -> dict[str, dict[str, str]]: ...
    @property
    def status(self) -> _ReadStatus: ...
    def channel(self, topic: str) -> dict[str, _Float64Array]: ...
    def text(self, topic: str) -> dict[str, list[str]]: ...
    def channel_info(self, topic: str) -> _ChannelInfo: ...
    def trajectory(self, topic: str = "/state") -> dict[str, _Float64Array]: ...
    def __contains__(self, topic: str, /) -> bool: ...

class TiltsimError(Exception): ...
class ConfigError(TiltsimError): ...
class DataError(TiltsimError): ...
class RunError(TiltsimError): ...

class TrimError(RunError):
    status: _TrimStatus
    reason: str
    diagnostics: list[str]
    best: TrimResult

class FileError(TiltsimError): ...

def campaign_spec(
    scenario: _PathArg, settings_json: str
) -> tuple[str, list[tuple[str, str]]]: ...
def campaign_runs(spec: str, runs: Sequence[int]) -> list[tuple[Any, ...]]: ...
def campaign_all(spec: str) -> list[tuple[Any, ...]]: ...
