"""tiltsim.atmosphere against the independent US 1976 table tests/reference/us1976.csv
(computed with the `fluids` package), for scalar, 1-D, 2-D, 0-d, list and integer input,
and with a temperature offset."""

from __future__ import annotations

import math
from typing import Literal

import numpy as np
import pytest

import tiltsim

Key = Literal[
    "temperature_k",
    "pressure_pa",
    "density_kgpm3",
    "speed_of_sound_mps",
    "dynamic_viscosity_pas",
]
KEYS: tuple[Key, ...] = (
    "temperature_k",
    "pressure_pa",
    "density_kgpm3",
    "speed_of_sound_mps",
    "dynamic_viscosity_pas",
)
REL = 1e-6


@pytest.fixture(scope="module")
def table(root):
    """(altitudes [m], {key: reference values}) from the reference CSV."""
    path = root / "tests" / "reference" / "us1976.csv"
    header = path.read_text().splitlines()[0].split(",")
    assert header == [
        "altitude_geometric_m",
        "temperature_K",
        "pressure_Pa",
        "density_kg_m3",
        "speed_of_sound_m_s",
        "dynamic_viscosity_Pa_s",
    ]
    data = np.loadtxt(path, delimiter=",", skiprows=1)
    assert data.shape == (180, 6)
    return data[:, 0], {k: data[:, i + 1] for i, k in enumerate(KEYS)}


def test_scalar_matches_the_table(table):
    heights, ref = table
    for i, h in enumerate(heights):
        state = tiltsim.atmosphere(float(h))
        assert set(state) == set(KEYS)
        for k in KEYS:
            assert type(state[k]) is float, k
            assert state[k] == pytest.approx(ref[k][i], rel=REL), f"{k} at {h} m"


def test_array_matches_the_table_and_keeps_the_shape(table):
    heights, ref = table
    state = tiltsim.atmosphere(heights)
    for k in KEYS:
        assert isinstance(state[k], np.ndarray)
        assert state[k].dtype == np.float64
        assert state[k].shape == heights.shape
        np.testing.assert_allclose(state[k], ref[k], rtol=REL, atol=0, err_msg=k)


def test_two_dimensional_array(table):
    heights, ref = table
    grid = heights.reshape(12, 15)
    state = tiltsim.atmosphere(grid)
    for k in KEYS:
        assert state[k].shape == (12, 15)
        np.testing.assert_allclose(state[k], ref[k].reshape(12, 15), rtol=REL, atol=0)
    # A non-contiguous view gives the values of its own elements.
    view = grid.T[::2]
    t = tiltsim.atmosphere(view)["temperature_k"]
    assert t.shape == view.shape
    np.testing.assert_allclose(t, ref["temperature_k"].reshape(12, 15).T[::2], rtol=REL)


def test_array_and_scalar_agree_exactly():
    heights = np.linspace(-5000.0, 86000.0, 37)
    arrays = tiltsim.atmosphere(heights, 7.5)
    for i, h in enumerate(heights):
        scalar = tiltsim.atmosphere(float(h), 7.5)
        for k in KEYS:
            assert arrays[k][i] == scalar[k]


def test_zero_dimensional_array_stays_an_array():
    state = tiltsim.atmosphere(np.array(1000.0))
    for k in KEYS:
        assert isinstance(state[k], np.ndarray) and state[k].shape == ()
    assert float(state["pressure_pa"]) == tiltsim.atmosphere(1000.0)["pressure_pa"]


def test_lists_and_integers():
    ints = np.array([0, 500, 11000, 20000], dtype=np.int64)
    from_ints = tiltsim.atmosphere(ints)
    from_floats = tiltsim.atmosphere(ints.astype(np.float64))
    from_list = tiltsim.atmosphere([0, 500.0, 11000, 20000])
    for k in KEYS:
        assert from_ints[k].dtype == np.float64
        np.testing.assert_array_equal(from_ints[k], from_floats[k])
        np.testing.assert_array_equal(from_list[k], from_floats[k])
    np.testing.assert_array_equal(
        tiltsim.atmosphere(np.array([[1, 2], [3, 4]], dtype=np.int32))["density_kgpm3"],
        tiltsim.atmosphere(np.array([[1.0, 2.0], [3.0, 4.0]]))["density_kgpm3"],
    )
    # Python and numpy integer scalars are scalars.
    assert tiltsim.atmosphere(500) == tiltsim.atmosphere(500.0)
    assert tiltsim.atmosphere(np.int64(500)) == tiltsim.atmosphere(500.0)
    assert tiltsim.atmosphere(np.float32(500)) == tiltsim.atmosphere(500.0)


def test_sea_level():
    s = tiltsim.atmosphere(0.0)
    assert s["temperature_k"] == 288.15
    assert s["pressure_pa"] == 101325.0
    assert s["density_kgpm3"] == pytest.approx(1.225, rel=1e-5)


@pytest.mark.parametrize("offset", [15.0, -20.0])
def test_temperature_offset(table, offset):
    """The offset adds to the temperature and leaves the pressure alone; density, speed of
    sound and viscosity follow the ideal gas and Sutherland's law at the new temperature."""
    heights, ref = table
    std = tiltsim.atmosphere(heights)
    hot = tiltsim.atmosphere(heights, temperature_offset_k=offset)
    t = ref["temperature_k"]
    t_hot = t + offset
    np.testing.assert_allclose(hot["temperature_k"], t_hot, rtol=REL)
    np.testing.assert_array_equal(hot["pressure_pa"], std["pressure_pa"])
    np.testing.assert_allclose(hot["density_kgpm3"], ref["density_kgpm3"] * t / t_hot, rtol=REL)
    np.testing.assert_allclose(
        hot["speed_of_sound_mps"], ref["speed_of_sound_mps"] * np.sqrt(t_hot / t), rtol=REL
    )

    def sutherland(temp):
        return temp**1.5 / (temp + 110.4)

    np.testing.assert_allclose(
        hot["dynamic_viscosity_pas"],
        ref["dynamic_viscosity_pas"] * sutherland(t_hot) / sutherland(t),
        rtol=REL,
    )
    # Scalar form, positional and keyword.
    assert tiltsim.atmosphere(3000.0, offset) == tiltsim.atmosphere(
        3000.0, temperature_offset_k=offset
    )
    assert tiltsim.atmosphere(3000.0, offset)["temperature_k"] == pytest.approx(
        tiltsim.atmosphere(3000.0)["temperature_k"] + offset, abs=1e-12
    )


def test_default_offset_is_zero():
    assert tiltsim.atmosphere(5000.0) == tiltsim.atmosphere(5000.0, 0.0)


def test_out_of_range_is_clamped_and_nan_is_sea_level():
    assert tiltsim.atmosphere(1e6) == tiltsim.atmosphere(86000.0)
    assert tiltsim.atmosphere(-1e6) == tiltsim.atmosphere(-5000.0)
    assert tiltsim.atmosphere(math.nan) == tiltsim.atmosphere(0.0)
    arr = tiltsim.atmosphere(np.array([np.nan, 1e9]))
    assert arr["pressure_pa"][0] == 101325.0
    assert arr["pressure_pa"][1] == tiltsim.atmosphere(86000.0)["pressure_pa"]


def test_not_a_number_is_rejected():
    with pytest.raises((TypeError, ValueError)):
        tiltsim.atmosphere("high")  # type: ignore[call-overload]
    with pytest.raises(TypeError):
        tiltsim.atmosphere(1000.0, "warm")  # type: ignore[call-overload]
