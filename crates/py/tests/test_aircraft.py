"""tiltsim.Aircraft: the shipped vehicles loaded from Python, their derived properties,
and the model's state derivative checked against statics that need no simulator (hover
balance, a body at rest under gravity, mirror symmetry), plus input validation."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

import tiltsim

G0 = 9.80665
VEHICLES = ["evtol_8prop.toml", "uam_6rotor.toml"]


def vehicle_path(root: Path, name: str) -> Path:
    return root / "assets" / "aircraft" / name


@pytest.fixture(scope="module", params=VEHICLES)
def aircraft(request, root) -> tiltsim.Aircraft:
    return tiltsim.Aircraft(vehicle_path(root, request.param))


@pytest.fixture(scope="module")
def evtol(root) -> tiltsim.Aircraft:
    return tiltsim.Aircraft(str(vehicle_path(root, "evtol_8prop.toml")))


def test_labels_and_counts(aircraft):
    assert aircraft.name
    assert aircraft.rotor_count == len(aircraft.rotor_names) > 0
    assert aircraft.surface_count == len(aircraft.surface_names)
    assert len(set(aircraft.rotor_names)) == aircraft.rotor_count
    assert aircraft.mass_kg > 0.0
    tilts = aircraft.hover_tilts_deg
    assert isinstance(tilts, np.ndarray) and tilts.shape == (aircraft.rotor_count,)
    assert "Aircraft(" in repr(aircraft)


def test_report(aircraft):
    r = aircraft.report()
    n = aircraft.rotor_count
    assert r["mass_kg"] == pytest.approx(aircraft.mass_kg, rel=1e-12)
    assert r["weight_n"] == pytest.approx(r["mass_kg"] * G0, rel=1e-12)
    assert r["cg_hover_b_m"].shape == (3,) and r["cg_cruise_b_m"].shape == (3,)
    inertia = r["inertia_hover_b_kgm2"]
    assert inertia.shape == (3, 3)
    np.testing.assert_allclose(inertia, inertia.T, atol=1e-9)
    assert np.all(np.linalg.eigvalsh(inertia) > 0.0)
    for key in ["hover_thrust_n", "hover_speed_revps", "hover_power_w", "max_static_thrust_n"]:
        assert r[key].shape == (n,), key
    assert r["hover_status"] == "Feasible"
    assert r["hover_thrust_n"].sum() == pytest.approx(r["weight_n"], rel=1e-9)
    assert r["thrust_to_weight"] > 1.0
    assert r["stall_speed_mps"] > 0.0
    v = r["max_level_speed_mps"]
    assert v is None or v > r["stall_speed_mps"]
    assert (v is not None) == (r["level_speed_status"] == "found")


def test_evtol_stall_speed(evtol):
    assert evtol.report()["stall_speed_mps"] == pytest.approx(19.0, abs=0.5)


def test_hover_point_is_an_equilibrium(aircraft):
    hp = aircraft.hover_point()
    assert set(hp) == {"rotor_speed_revps", "tilt_rad"}
    np.testing.assert_allclose(np.degrees(hp["tilt_rad"]), aircraft.hover_tilts_deg)
    d = aircraft.derivative(dict(hp))  # commands default to the state: steady actuators
    assert np.max(np.abs(d["v_dot_b_mps2"])) < 1e-6, d["v_dot_b_mps2"]
    assert np.max(np.abs(d["omega_dot_b_radps2"])) < 1e-6, d["omega_dot_b_radps2"]
    # Statics, independently of the equations of motion: thrust carries the weight.
    weight = d["mass_kg"] * G0
    assert d["mass_kg"] == pytest.approx(aircraft.mass_kg, rel=1e-12)
    assert d["thrust_n"].sum() == pytest.approx(weight, rel=1e-6)
    assert d["force_rotor_b_n"].shape == (aircraft.rotor_count, 3)
    np.testing.assert_allclose(
        d["force_rotor_b_n"].sum(axis=0), d["force_external_b_n"], rtol=0, atol=1e-9
    )
    assert -d["force_external_b_n"][2] == pytest.approx(weight, rel=1e-6)
    assert d["load_factor_b"][2] == pytest.approx(-1.0, rel=1e-6)
    assert d["airspeed_mps"] == 0.0
    np.testing.assert_array_equal(d["force_aero_b_n"], 0.0)
    np.testing.assert_array_equal(d["force_gear_b_n"], 0.0)  # ground far below
    # The rotor states are steady too.
    sd = d["state_dot"]
    assert sd.shape == (len(tiltsim.STATE_NAMES),)
    n = aircraft.rotor_count
    for prefix in ["rotor_speed_revps", "tilt_rad"]:
        i0 = tiltsim.STATE_NAMES.index(f"{prefix}_0")
        np.testing.assert_allclose(sd[i0 : i0 + n], 0.0, atol=1e-9)
    i = tiltsim.STATE_NAMES.index("v_b_mps_x")
    np.testing.assert_array_equal(sd[i : i + 3], d["v_dot_b_mps2"])


def test_pitched_body_at_rest_with_rotors_stopped(aircraft):
    theta = math.radians(10.0)
    d = aircraft.derivative({"euler_deg": [0.0, 10.0, 0.0]})
    expected = [-G0 * math.sin(theta), 0.0, G0 * math.cos(theta)]
    np.testing.assert_allclose(d["v_dot_b_mps2"], expected, rtol=0, atol=1e-9)
    np.testing.assert_allclose(d["omega_dot_b_radps2"], 0.0, atol=1e-9)
    np.testing.assert_array_equal(d["force_external_b_n"], 0.0)
    np.testing.assert_array_equal(d["thrust_n"], 0.0)
    # The same attitude as a quaternion (rotation about body y).
    q = [math.cos(theta / 2), 0.0, math.sin(theta / 2), 0.0]
    dq = aircraft.derivative({"q_nb": q})
    np.testing.assert_allclose(dq["v_dot_b_mps2"], expected, rtol=0, atol=1e-9)


def mirror_name(name: str) -> str:
    swap = {"left": "right", "right": "left"}
    return "_".join(swap.get(part, part) for part in name.split("_"))


def test_evtol_mirror_symmetry(evtol):
    names = evtol.rotor_names
    mirror = [names.index(mirror_name(n)) for n in names]
    assert sorted(mirror) == list(range(len(names))) and mirror != list(range(len(names)))
    hp = evtol.hover_point()
    # Distinct speeds and tilts per rotor, so that a wrong pairing would show.
    speeds = hp["rotor_speed_revps"] * (1.0 + 0.03 * np.arange(len(names)))
    tilts = hp["tilt_rad"] - np.radians(5.0) * np.arange(len(names)) / len(names)
    v = np.array([25.0, 4.0, 1.5])
    omega = np.array([0.05, 0.02, -0.03])
    state = {
        "v_b_mps": v,
        "omega_b_radps": omega,
        "rotor_speed_revps": speeds,
        "tilt_rad": tilts,
    }
    m_speeds = np.empty_like(speeds)
    m_tilts = np.empty_like(tilts)
    m_speeds[mirror] = speeds
    m_tilts[mirror] = tilts
    flip = np.array([1.0, -1.0, 1.0])
    mirrored = {
        "v_b_mps": v * flip,
        "omega_b_radps": -omega * flip,  # an axial vector mirrors with the opposite sign
        "rotor_speed_revps": m_speeds,
        "tilt_rad": m_tilts,
    }
    a = evtol.derivative(state)
    b = evtol.derivative(mirrored)
    fa, fb = a["force_external_b_n"], b["force_external_b_n"]
    assert abs(fa[1]) > 1.0
    assert np.sign(fa[1]) == -np.sign(fb[1])
    np.testing.assert_allclose(fb, fa * flip, rtol=1e-9, atol=1e-9)
    assert b["beta_rad"] == pytest.approx(-a["beta_rad"], rel=1e-12)
    np.testing.assert_allclose(b["thrust_n"][mirror], a["thrust_n"], rtol=1e-9)


def test_wrong_length_names_key_and_length(evtol):
    n = evtol.rotor_count
    with pytest.raises(ValueError, match=rf"state\['rotor_speed_revps'\]: expected length {n}"):
        evtol.derivative({"rotor_speed_revps": np.zeros(n - 1)})
    with pytest.raises(ValueError, match=r"state\['v_b_mps'\]: expected length 3"):
        evtol.derivative({"v_b_mps": [1.0, 2.0]})
    with pytest.raises(ValueError, match=r"state\['q_nb'\]: expected length 4"):
        evtol.derivative({"q_nb": [1.0, 0.0, 0.0]})
    with pytest.raises(ValueError, match=rf"commands\['tilt_rad'\]: expected length {n}"):
        evtol.derivative({}, {"tilt_rad": [0.0]})
    with pytest.raises(ValueError, match=r"wind_ned_mps: expected length 3"):
        evtol.derivative({}, wind_ned_mps=[0.0, 0.0])
    with pytest.raises(ValueError, match=r"state\['pos_ned_m'\]: expected a 1-D"):
        evtol.derivative({"pos_ned_m": [[0.0, 0.0, 0.0]]})


def test_nan_and_bad_values_rejected(evtol):
    with pytest.raises(ValueError, match=r"state\['v_b_mps'\]\[1\] is NaN"):
        evtol.derivative({"v_b_mps": [0.0, float("nan"), 0.0]})
    with pytest.raises(ValueError, match=r"commands\['surface_rad'\]\[0\] is inf"):
        evtol.derivative({}, {"surface_rad": [np.inf] + [0.0] * (evtol.surface_count - 1)})
    with pytest.raises(ValueError, match=r"wind_ned_mps\[2\] is NaN"):
        evtol.derivative({}, wind_ned_mps=(0.0, 0.0, math.nan))
    with pytest.raises(ValueError, match="altitude_m is NaN"):
        evtol.derivative({}, altitude_m=math.nan)
    with pytest.raises(ValueError, match="not a unit quaternion"):
        evtol.derivative({"q_nb": [2.0, 0.0, 0.0, 0.0]})


def test_unknown_keys_and_bad_arguments(evtol):
    with pytest.raises(ValueError, match=r"state: unknown key 'velocity'.*v_b_mps"):
        evtol.derivative({"velocity": [0.0, 0.0, 0.0]})
    with pytest.raises(ValueError, match=r"commands: unknown key 'v_b_mps'"):
        evtol.derivative({}, {"v_b_mps": [0.0, 0.0, 0.0]})
    with pytest.raises(ValueError, match="either 'q_nb' or 'euler_deg'"):
        evtol.derivative({"q_nb": [1.0, 0.0, 0.0, 0.0], "euler_deg": [0.0, 0.0, 0.0]})
    with pytest.raises(ValueError, match="earth: unknown model 'round'"):
        evtol.derivative({}, earth="round")
    with pytest.raises(TypeError, match="state must be a mapping"):
        evtol.derivative([0.0, 1.0])


def test_load_errors(tmp_path):
    with pytest.raises(tiltsim.FileError, match="no_such.toml"):
        tiltsim.Aircraft(tmp_path / "no_such.toml")
    bad = tmp_path / "bad.toml"
    bad.write_text('name = "x"\n')
    with pytest.raises(tiltsim.ConfigError, match="bad.toml"):
        tiltsim.Aircraft(bad)


def test_defaults_match_explicit_flat_earth(evtol):
    hp = evtol.hover_point()
    a = evtol.derivative(hp)
    b = evtol.derivative(
        {**hp, "pos_ned_m": [0.0, 0.0, 0.0], "q_nb": [1.0, 0.0, 0.0, 0.0]},
        commands=hp,
        wind_ned_mps=(0.0, 0.0, 0.0),
        earth="flat",
        altitude_m=0.0,
    )
    for key in a:
        np.testing.assert_array_equal(a[key], b[key], err_msg=key)
    # Wind is air moving over the aircraft: a head wind gives airspeed at rest.
    w = evtol.derivative(hp, wind_ned_mps=[-10.0, 0.0, 0.0])
    assert w["airspeed_mps"] == pytest.approx(10.0)
    # Thinner air at altitude: less thrust at the same rotor speeds.
    high = evtol.derivative(hp, altitude_m=3000.0)
    assert high["thrust_n"].sum() < a["thrust_n"].sum()
