"""tiltsim.run_checkcase and the exception tree: NESC check-case 01 flown from Python and
compared with the reference tools' CSV, and bad inputs that must raise tiltsim errors
naming the file and the key."""

from __future__ import annotations

import re
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import numpy as np
import pytest

import tiltsim

COMPARISON_KEYS = {
    "column",
    "tools",
    "max_error",
    "max_error_time_s",
    "tool_spread",
    "tolerance",
    "pass",
}


@pytest.fixture(scope="module")
def case01(root) -> Path:
    return root / "assets" / "checkcases" / "atmos_01.toml"


@pytest.fixture(scope="module")
def result01(case01):
    return tiltsim.run_checkcase(str(case01))


def reference_column(path: Path, name: str) -> np.ndarray:
    header = path.read_text().splitlines()[0].split(",")
    data = np.loadtxt(path, delimiter=",", skiprows=1, usecols=header.index(name))
    return np.atleast_1d(data)


def test_atmos_01_columns(result01):
    r = result01
    assert isinstance(r, tiltsim.CheckcaseResult)
    assert r.name == "atmos_01"
    assert "dragless sphere" in r.description
    assert list(r.columns)[0] == "time"
    assert "altitudeMsl_ft" in r.columns
    for name, values in r.columns.items():
        assert isinstance(values, np.ndarray), name
        assert values.dtype == np.float64, name
        assert values.shape == (301,), name
    t = r.columns["time"]
    np.testing.assert_allclose(t, np.arange(301) * 0.1, atol=1e-9)
    assert isinstance(r.run_seconds, float) and r.run_seconds > 0.0
    assert "atmos_01" in repr(r)


def test_atmos_01_passes_its_comparison(result01):
    r = result01
    assert r.passed is True
    assert len(r.comparison) > 0
    for c in r.comparison:
        assert set(c) == COMPARISON_KEYS
        assert c["column"] in result01.columns
        assert c["tools"] >= 1
        assert c["pass"] is True, c
        assert c["max_error"] <= c["tolerance"]
    compared = {c["column"] for c in r.comparison}
    assert "altitudeMsl_ft" in compared


def test_atmos_01_final_altitude_matches_the_reference(root, result01):
    ref = reference_column(root / "tests/reference/nesc/atmos_01_sim_01.csv", "altitudeMsl_ft")
    ref_t = reference_column(root / "tests/reference/nesc/atmos_01_sim_01.csv", "time")
    assert ref_t[-1] == pytest.approx(30.0)
    assert result01.columns["time"][-1] == pytest.approx(30.0)
    assert abs(result01.columns["altitudeMsl_ft"][-1] - ref[-1]) < 0.01
    # 30 s of free fall from 30 000 ft: a sanity scale independent of the reference.
    assert 15_000.0 < result01.columns["altitudeMsl_ft"][-1] < 16_500.0


def test_path_objects_are_accepted(case01, result01):
    again = tiltsim.run_checkcase(case01)
    for name, values in result01.columns.items():
        np.testing.assert_array_equal(again.columns[name], values)


def test_result_is_read_only(result01):
    with pytest.raises(AttributeError):
        result01.passed = False  # type: ignore[misc]


def test_runs_in_threads_give_the_same_result(case01, result01):
    with ThreadPoolExecutor(max_workers=2) as pool:
        results = list(pool.map(tiltsim.run_checkcase, [case01, case01]))
    for r in results:
        np.testing.assert_array_equal(
            r.columns["altitudeMsl_ft"], result01.columns["altitudeMsl_ft"]
        )


def test_checkcase_files(case01):
    files = tiltsim.checkcase_files()
    assert all(isinstance(f, str) for f in files)
    assert files == sorted(files)
    assert [Path(f).name for f in files] == [
        "atmos_01.toml",
        "atmos_02.toml",
        "atmos_03.toml",
        "atmos_06.toml",
        "atmos_09.toml",
    ]
    assert Path(files[0]).resolve() == case01.resolve()


def test_version():
    assert isinstance(tiltsim.__version__, str)
    assert re.fullmatch(r"\d+\.\d+\.\d+.*", tiltsim.__version__)


def test_exception_tree():
    assert issubclass(tiltsim.TiltsimError, Exception)
    for cls in (tiltsim.ConfigError, tiltsim.DataError, tiltsim.RunError, tiltsim.FileError):
        assert issubclass(cls, tiltsim.TiltsimError)
        assert cls.__module__ == "tiltsim"
    assert tiltsim.ConfigError is tiltsim._tiltsim.ConfigError


# Bad input. The case files are written into tmp_path with absolute paths to the shipped
# vehicle and reference files.


def write_case(root: Path, directory: Path, *, vehicle: Path | None = None, extra: str = "") -> Path:
    text = (root / "assets/checkcases/atmos_01.toml").read_text()
    vehicle = vehicle or root / "assets/vehicles/nesc_sphere_dragless.toml"
    text = text.replace('"../vehicles/nesc_sphere_dragless.toml"', f'"{vehicle}"')
    text = text.replace('"../../tests/reference/', f'"{root}/tests/reference/')
    assert str(vehicle) in text and f"{root}/tests/reference/nesc/atmos_01_sim_01.csv" in text
    text = text.replace("duration_s = 30.0\n", f"duration_s = 30.0\n{extra}")
    path = directory / "case.toml"
    path.write_text(text)
    return path


def test_the_rewritten_case_runs(root, tmp_path):
    r = tiltsim.run_checkcase(write_case(root, tmp_path))
    assert r.passed


def test_unknown_key_is_a_config_error(root, tmp_path):
    case = write_case(root, tmp_path, extra="durration_s = 31.0\n")
    with pytest.raises(tiltsim.ConfigError) as info:
        tiltsim.run_checkcase(case)
    assert isinstance(info.value, tiltsim.TiltsimError)
    message = str(info.value)
    assert message.startswith(f"{case}: durration_s: "), message
    assert "unknown field" in message


def test_negative_mass_is_a_config_error_naming_the_vehicle_file(root, tmp_path):
    source = root / "assets/vehicles/nesc_sphere_dragless.toml"
    text = source.read_text()
    assert "mass_kg = 14.593902937206362\n" in text
    vehicle = tmp_path / "negative_mass.toml"
    vehicle.write_text(text.replace("mass_kg = 14.593902937206362\n", "mass_kg = -2.0\n"))
    case = write_case(root, tmp_path, vehicle=vehicle)
    with pytest.raises(tiltsim.TiltsimError) as info:
        tiltsim.run_checkcase(case)
    assert type(info.value) is tiltsim.ConfigError
    message = str(info.value)
    assert message.startswith(f"{vehicle}: mass_kg: "), message
    assert "-2" in message


def test_missing_file_is_a_file_error(tmp_path):
    missing = tmp_path / "no_such_case.toml"
    with pytest.raises(tiltsim.FileError) as info:
        tiltsim.run_checkcase(missing)
    assert isinstance(info.value, tiltsim.TiltsimError)
    assert str(info.value).startswith(f"{missing}: ")


def test_bad_reference_is_a_data_error(root, tmp_path):
    bad = tmp_path / "bad_reference.csv"
    bad.write_text("time,altitudeMsl_ft\n0.0,30000\n0.1,high\n")
    case = write_case(root, tmp_path)
    text = case.read_text()
    text = text.replace(f"{root}/tests/reference/nesc/atmos_01_sim_01.csv", str(bad))
    case.write_text(text)
    with pytest.raises(tiltsim.DataError) as info:
        tiltsim.run_checkcase(case)
    assert isinstance(info.value, tiltsim.TiltsimError)
    assert str(info.value).startswith(f"{bad}:3: "), str(info.value)
