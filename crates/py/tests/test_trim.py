"""tiltsim.trim, tiltsim.linearize and tiltsim.envelope, checked against facts that do
not come from the trim or linearization code: statics (thrust carries the weight, the
rotor-failure case of METHODS §2), the model's own state derivative differenced here in
numpy, eigenvalues computed here with numpy, and the aircraft report; plus input
validation and the failure path (TrimError carrying the best point)."""

from __future__ import annotations

import doctest
import math
import sys
from pathlib import Path

import numpy as np
import pytest

import tiltsim

G0 = 9.80665


def vehicle(root: Path, name: str) -> Path:
    return root / "assets" / "aircraft" / name


@pytest.fixture(scope="module")
def evtol(root) -> tiltsim.Aircraft:
    return tiltsim.Aircraft(vehicle(root, "evtol_8prop.toml"))


@pytest.fixture(scope="module")
def uam(root) -> tiltsim.Aircraft:
    return tiltsim.Aircraft(vehicle(root, "uam_6rotor.toml"))


@pytest.fixture(scope="module")
def evtol_hover(evtol) -> tiltsim.TrimResult:
    return tiltsim.trim(evtol, "hover")


def rotation_nb(q: np.ndarray) -> np.ndarray:
    """Direction cosine matrix body → NED of a scalar-first unit quaternion."""
    w, x, y, z = q
    return np.array(
        [
            [1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
            [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
            [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)],
        ]
    )


# --- trim -------------------------------------------------------------------------------


def test_evtol_hover_thrust_carries_the_weight(evtol, evtol_hover):
    r = evtol_hover
    assert r.status == "converged" and r.converged
    assert r.residual_norm < 1e-8
    assert r.reason == "" and r.diagnostics == []
    # The model evaluated independently of the solver at the trimmed point.
    d = evtol.derivative(r.state_dict, r.commands)
    weight = d["mass_kg"] * G0
    assert d["mass_kg"] == pytest.approx(evtol.report()["mass_kg"], rel=1e-12)
    assert np.max(np.abs(d["v_dot_b_mps2"])) < 1e-8 * G0
    assert np.max(np.abs(d["omega_dot_b_radps2"])) < 1e-8
    # Vertical force balance: rotor forces in NED against the weight (no airspeed: no aero).
    up = -(rotation_nb(r.state_dict["q_nb"]) @ d["force_rotor_b_n"].sum(axis=0))[2]
    assert up == pytest.approx(weight, rel=1e-8)
    assert d["thrust_n"].sum() == pytest.approx(weight, rel=1e-6)
    assert d["thrust_n"].sum() == pytest.approx(evtol.report()["hover_thrust_n"].sum(), rel=1e-6)
    # The result's own outputs agree with the derivative's.
    np.testing.assert_allclose(r.thrust_n, d["thrust_n"], rtol=1e-12)
    assert r.weight_n == pytest.approx(weight, rel=1e-12)


def test_trim_result_fields(evtol, evtol_hover, root):
    r = evtol_hover
    n = evtol.rotor_count
    assert r.preset == "hover" and r.aircraft.name == evtol.name
    assert r.state.shape == (len(tiltsim.STATE_NAMES),) == (37,)
    names = tiltsim.STATE_NAMES
    np.testing.assert_array_equal(
        r.state[names.index("rotor_speed_revps_0") :][:n], r.rotor_speed_revps
    )
    np.testing.assert_array_equal(r.commands["rotor_speed_revps"], r.rotor_speed_revps)
    assert r.commands["tilt_rad"].shape == (n,)
    assert r.commands["surface_rad"].shape == (evtol.surface_count,)
    np.testing.assert_allclose(r.tilt_deg, evtol.hover_tilts_deg)
    k = len(r.unknown_names)
    assert k == len(r.units) == r.unknowns.shape[0] and r.bounds.shape == (k, 2)
    assert set(r.units) <= {"deg", "rpm"}
    assert r.unknown_names[:2] == ["pitch", "roll"]
    assert np.all(r.bounds[:, 0] <= r.unknowns) and np.all(r.unknowns <= r.bounds[:, 1])
    # Rotor speed unknowns are in rpm: each equals a rotor's speed × 60.
    for name, value, unit in zip(r.unknown_names, r.unknowns, r.units):
        if unit == "rpm":
            assert np.min(np.abs(r.rotor_speed_revps * 60.0 - value)) < 1e-9 * value, name
    assert r.residual_names == ["u_dot", "v_dot", "w_dot", "p_dot", "q_dot", "r_dot"]
    assert r.residual.shape == (6,)
    assert r.residual_norm == pytest.approx(float(np.linalg.norm(r.residual)), rel=1e-9)
    # The hover distribution the solver starts from may already balance the aircraft.
    assert isinstance(r.iterations, int) and r.evaluations >= 1 + r.iterations
    assert r.active_bounds == [] and r.active_bound_details == []
    assert r.condition["airspeed_mps"] == 0.0 and r.failed_rotors == []
    assert np.all(np.isfinite(r.euler_deg)) and abs(r.euler_deg[1]) < 30.0
    assert "TrimResult(" in repr(r) and "converged" in repr(r)
    text = str(r)
    assert text == r.summary()
    assert "Status: converged" in text and "total thrust" in text
    # A path works as well as an Aircraft, with the same result.
    again = tiltsim.trim(str(vehicle(root, "evtol_8prop.toml")))
    np.testing.assert_array_equal(again.unknowns, r.unknowns)


def test_uam_rotor_1_failed_in_vertical_take_off(uam):
    # METHODS §2 [S §5.1]: rotor 1 fails; the trim stops rotor 6 (its diagonal partner)
    # too and the other four run about 23 % faster with about 50 % more thrust each.
    healthy = tiltsim.trim(uam, "hover")
    failed = tiltsim.trim(uam, "hover", failed_rotors=[1])
    assert healthy.converged and failed.converged
    assert healthy.residual_norm < 1e-8 and failed.residual_norm < 1e-8
    assert failed.failed_rotors == [1]
    assert "pitch" in failed.unknown_names and len(failed.unknown_names) == 2 + 5
    # The healthy reference from the report's hover distribution (hover.rs), not the trim.
    n_hover = uam.report()["hover_speed_revps"]
    np.testing.assert_allclose(healthy.rotor_speed_revps, n_hover, rtol=1e-6)
    s = failed.rotor_speed_revps
    assert s[0] == 0.0
    assert s[5] < 0.01 * n_hover[5]
    ratio = s[1:5] / n_hover[1:5]
    assert np.all((ratio >= 1.22) & (ratio <= 1.24)), ratio
    # Thrusts from the model at each point, evaluated here.
    t_h = uam.derivative(healthy.state_dict, healthy.commands)["thrust_n"]
    t_f = uam.derivative(failed.state_dict, failed.commands)["thrust_n"]
    weight = uam.mass_kg * G0
    assert t_h.sum() == pytest.approx(weight, rel=1e-6)
    assert t_f.sum() == pytest.approx(t_h.sum(), rel=1e-6)
    assert np.all(np.abs(t_f[1:5] / t_h[1:5] - 1.5) < 0.05), t_f / t_h
    # Statics of four equal constant-coefficient rotors: T ∝ n², so n₄/n₆ = √(6/4).
    np.testing.assert_allclose(ratio, math.sqrt(1.5), rtol=1e-4)
    # The rotor may be named instead of numbered.
    by_name = tiltsim.trim(uam, "hover", failed_rotors=uam.rotor_names[0])
    np.testing.assert_allclose(by_name.rotor_speed_revps, s, rtol=1e-12)


def test_vertical_climb_with_acceleration(evtol):
    a = 1.5
    r = tiltsim.trim(evtol, "climb", vertical_accel_mps2=a, climb_mps=2.0)
    assert r.converged and r.residual_norm < 1e-8
    assert r.condition["vertical_accel_mps2"] == a and r.condition["airspeed_mps"] == 2.0
    d = evtol.derivative(r.state_dict, r.commands)
    up = -(rotation_nb(r.state_dict["q_nb"]) @ (d["force_rotor_b_n"].sum(axis=0) + d["force_aero_b_n"]))[2]
    assert up == pytest.approx(d["mass_kg"] * (G0 + a), rel=1e-7)
    # NED acceleration from the derivative: Newton's law along the vertical.
    v_dot_ned = rotation_nb(r.state_dict["q_nb"]) @ d["v_dot_b_mps2"]
    assert -v_dot_ned[2] == pytest.approx(a, abs=1e-7)


def test_level_flight_on_the_wing(evtol):
    r = tiltsim.trim(evtol, "level", speed_mps=24.0, tilt_deg=0.0)
    assert r.converged and r.residual_norm < 1e-8
    assert r.airspeed_mps == pytest.approx(24.0, rel=1e-12)
    # Level flight, no sideslip: the flight path is horizontal, so pitch = α.
    assert r.euler_deg[1] == pytest.approx(r.alpha_deg, abs=1e-9)
    assert abs(r.beta_deg) < 1e-9
    # The weight is carried by the airframe and the propellers together.
    assert r.airframe_load_factor + r.propeller_load_factor == pytest.approx(1.0, abs=1e-7)
    assert r.airframe_load_factor > 0.8
    np.testing.assert_allclose(r.tilt_deg, 0.0, atol=1e-12)
    free = tiltsim.trim(evtol, "level", speed_mps=24.0, tilt_deg="free")
    assert free.converged and any(n.startswith("tilt ") for n in free.unknown_names)


def test_infeasible_level_speed_raises_trim_error_with_the_best_point(evtol):
    # 35 m/s at tilt 0 is beyond the propellers (their thrust is gone at about 28 m/s).
    with pytest.raises(tiltsim.TrimError) as info:
        tiltsim.trim(evtol, "level", speed_mps=35.0, tilt_deg=0.0)
    e = info.value
    assert isinstance(e, tiltsim.RunError) and isinstance(e, tiltsim.TiltsimError)
    assert e.status in {"no_progress", "max_iterations", "singular_jacobian"}
    assert e.reason and e.reason in str(e)
    assert "bound hit" in e.reason
    assert isinstance(e.diagnostics, list)
    best = e.best
    assert isinstance(best, tiltsim.TrimResult)
    assert not best.converged and best.status == e.status and best.reason == e.reason
    for arr in [best.state, best.unknowns, best.residual, best.thrust_n, best.rotor_speed_revps]:
        assert np.all(np.isfinite(arr))
    assert math.isfinite(best.residual_norm) and best.residual_norm > 1e-3
    assert best.active_bounds, "a bound stops the solver"
    assert set(best.active_bounds) <= set(best.unknown_names)
    assert "FAILED" in best.summary() and "best point" in best.summary()


def test_climb_beyond_the_thrust_margin_fails(evtol):
    tw = evtol.report()["thrust_to_weight"]
    with pytest.raises(tiltsim.TrimError) as info:
        tiltsim.trim(evtol, "climb", vertical_accel_mps2=(tw - 1.0) * G0 + 2.0)
    assert np.all(np.isfinite(info.value.best.state))


@pytest.mark.parametrize(
    "kwargs, exc, match",
    [
        ({"preset": "cruise"}, ValueError, "^preset: unknown preset"),
        ({"preset": "level", "speed_mps": -1.0}, ValueError, "^speed_mps: must not be negative"),
        ({"preset": "level", "speed_mps": float("nan")}, ValueError, "^speed_mps is NaN"),
        ({"altitude_m": float("inf")}, ValueError, "^altitude_m is inf"),
        ({"altitude_m": 50_000.0}, ValueError, "^altitude_m: must be within"),
        ({"failed_rotors": [9]}, ValueError, "^failed_rotors: rotor 9 does not exist"),
        ({"failed_rotors": [0]}, ValueError, "^failed_rotors: rotor 0 does not exist"),
        ({"failed_rotors": [1, 1]}, ValueError, "^failed_rotors: rotor 1 .* twice"),
        ({"failed_rotors": ["nope"]}, ValueError, "^failed_rotors: no rotor named"),
        ({"failed_rotors": [1.5]}, TypeError, "^failed_rotors: expected rotor numbers"),
        ({"failed_rotors": list(range(1, 9))}, ValueError, "^failed_rotors: every rotor failed"),
        ({"tilt_deg": "sideways"}, ValueError, "^tilt_deg: expected degrees"),
        ({"tilt_deg": float("nan")}, ValueError, "^tilt_deg is NaN"),
        ({"preset": "level", "speed_mps": 20.0, "tilt_deg": 120.0}, ValueError, "^tilt_deg: 120.00° is outside"),
        ({"speed_mps": 5.0}, ValueError, "^preset: hover is at zero airspeed.*preset='climb'"),
        ({"preset": "level", "speed_mps": 5.0, "climb_mps": 6.0}, ValueError, "^climb_mps: climb rate"),
        ({"preset": "turn", "speed_mps": 20.0}, ValueError, "^turn_rate_degps: a turn needs turn_rate_degps or bank_deg"),
        ({"preset": "turn", "speed_mps": 20.0, "bank_deg": 70.0}, ValueError, "^bank_deg: must be within"),
        ({"max_pitch_deg": 0.0}, ValueError, "^max_pitch_deg: must be within"),
        ({"tolerance": 0.0}, ValueError, "^tolerance: must be positive"),
        ({"max_iterations": 0}, ValueError, "^max_iterations: must be within"),
        ({"failed_speed_revps": -1.0}, ValueError, "^failed_speed_revps: must not be negative"),
        ({"speed_groups": [[1, 2], [2, 3]]}, ValueError, "^speed_groups: group 1"),
        ({"speed_groups": [[]]}, ValueError, r"^speed_groups\[0\]: a group needs"),
    ],
)
def test_invalid_trim_arguments(evtol, kwargs, exc, match):
    with pytest.raises(exc, match=match):
        tiltsim.trim(evtol, **kwargs)


def test_invalid_aircraft_argument(root, tmp_path):
    with pytest.raises(TypeError, match="^aircraft: expected a tiltsim.Aircraft or a path"):
        tiltsim.trim(42)  # type: ignore[arg-type]
    with pytest.raises(tiltsim.FileError):
        tiltsim.trim(tmp_path / "missing.toml")
    bad = tmp_path / "bad.toml"
    bad.write_text("name = 3\n")
    with pytest.raises(tiltsim.ConfigError):
        tiltsim.trim(bad)


# --- linearize --------------------------------------------------------------------------


def rigid_rates(aircraft, r, dx=None, cmd_speed0=0.0):
    """(u̇, v̇, ẇ, ṗ, q̇, ṙ, ṅ₀) from Aircraft.derivative at the trim of `r` with the
    linear coordinates u, w, q, θ, rotor_speed[0] displaced by `dx` and the first rotor's
    speed command by `cmd_speed0`."""
    du, dw, dq, dtheta, dn0 = dx if dx is not None else (0.0,) * 5
    roll, pitch, yaw = r.euler_deg
    s = dict(r.state_dict)
    del s["q_nb"]
    s["euler_deg"] = [roll, pitch + math.degrees(dtheta), yaw]
    s["v_b_mps"] = s["v_b_mps"] + np.array([du, 0.0, dw])
    s["omega_b_radps"] = s["omega_b_radps"] + np.array([0.0, dq, 0.0])
    s["rotor_speed_revps"] = s["rotor_speed_revps"].copy()
    s["rotor_speed_revps"][0] += dn0
    c = {k: v.copy() for k, v in r.commands.items()}
    c["rotor_speed_revps"][0] += cmd_speed0
    d = aircraft.derivative(s, c)
    n0 = d["state_dot"][tiltsim.STATE_NAMES.index("rotor_speed_revps_0")]
    return np.concatenate([d["v_dot_b_mps2"], d["omega_dot_b_radps2"], [n0]])


@pytest.fixture(scope="module")
def evtol_level(evtol) -> tiltsim.TrimResult:
    return tiltsim.trim(evtol, "level", speed_mps=24.0, tilt_deg=0.0)


def test_linearize_matches_central_differences_of_the_derivative(evtol, evtol_level):
    # Level flight on the wing: a smooth point (hover at zero airspeed is not: the
    # propeller and aero models have |V| there).
    r = evtol_level
    states = ["u", "w", "q", "theta", "rotor_speed[0]"]
    lm = tiltsim.linearize(evtol, r, states=states, inputs=["rotor_speed_cmd[0]"])
    assert lm.state_names == states
    assert lm.state_units == ["m/s", "m/s", "rad/s", "rad", "rev/s"]
    assert lm.input_names == ["rotor_speed_cmd[0]"] and lm.input_units == ["rev/s"]
    assert lm.A.shape == (5, 5) and lm.B.shape == (5, 1)
    assert lm.C.shape == (0, 5) and lm.D.shape == (0, 1)
    # Rows of A for u̇, ẇ, q̇ and ṅ₀ against numpy central differences of the derivative.
    rows = {"u": 0, "w": 2, "q": 4, "rotor_speed[0]": 6}
    steps = [1e-4, 1e-4, 1e-4, 1e-4, 1e-2]
    fd = np.zeros((7, 5))
    for j, h in enumerate(steps):
        e = np.zeros(5)
        e[j] = h
        fd[:, j] = (rigid_rates(evtol, r, e) - rigid_rates(evtol, r, -e)) / (2 * h)
    checked = 0
    for name, k in rows.items():
        i = states.index(name)
        for j in range(5):
            ref = fd[k, j]
            if abs(ref) < 1e-3:
                assert abs(lm.A[i, j] - ref) < 1e-7, (name, states[j])
                continue
            assert lm.A[i, j] == pytest.approx(ref, rel=1e-5), (name, states[j])
            checked += 1
    assert checked >= 10
    # B: the speed command acts through the motor lag (ṅ₀ row).
    h = 1e-2
    fd_b = (rigid_rates(evtol, r, cmd_speed0=h) - rigid_rates(evtol, r, cmd_speed0=-h)) / (2 * h)
    assert lm.B[4, 0] == pytest.approx(fd_b[6], rel=1e-5)
    assert lm.B[4, 0] > 0.0 and lm.A[4, 4] < 0.0
    # The operating point: trimmed pitch and rotor speed.
    assert lm.x0[3] == pytest.approx(math.radians(r.euler_deg[1]), abs=1e-12)
    assert lm.x0[4] == pytest.approx(r.rotor_speed_revps[0], rel=1e-12)
    assert lm.u0[0] == pytest.approx(r.commands["rotor_speed_revps"][0], rel=1e-12)
    assert lm.jacobian_error < 1e-5


def test_hover_jacobian_known_entries(evtol, evtol_hover):
    r = evtol_hover
    lm = tiltsim.linearize(evtol, r, states="u,v,w,theta,phi")
    theta = math.radians(r.euler_deg[1])
    phi = math.radians(r.euler_deg[0])
    # The body-fixed thrust does not turn with the attitude, gravity does:
    # u̇ = −g sin θ, v̇ = g sin φ cos θ.
    assert lm.A[0, 3] == pytest.approx(-G0 * math.cos(theta), rel=1e-6)
    assert lm.A[1, 4] == pytest.approx(G0 * math.cos(phi) * math.cos(theta), rel=1e-6)
    assert abs(lm.A[2, 3]) < 1e-3 * G0 and abs(lm.A[2, 4]) < 1e-3 * G0


def test_hover_has_an_unstable_oscillatory_pair(evtol, evtol_hover):
    lm = tiltsim.linearize(evtol, evtol_hover)
    assert lm.state_names == [
        "u", "v", "w", "p", "q", "r", "phi", "theta", "psi", "north", "east", "down"
    ]
    n = evtol.rotor_count
    assert len(lm.input_names) == 2 * n + evtol.surface_count
    # Eigenvalues of A computed here with numpy.
    ev = np.linalg.eigvals(lm.A)
    unstable_pairs = ev[(ev.real > 1e-3) & (np.abs(ev.imag) > 1e-3)]
    assert len(unstable_pairs) >= 2, ev
    assert np.allclose(np.sort_complex(unstable_pairs), np.sort_complex(unstable_pairs.conj()))
    # The Rust modes agree with numpy.
    ours = lm.eigenvalues()
    assert ours.dtype == np.complex128 and ours.shape == (12,)
    for z in ev:
        assert np.min(np.abs(ours - z)) < 1e-6 * max(1.0, abs(z)), z
    modes = lm.modes()
    bad = [m for m in modes if m.unstable and m.oscillatory]
    assert bad, modes
    m = bad[0]
    assert m.real > 0 and m.imag > 0 and m.damping_ratio < 0
    assert m.natural_frequency_radps == pytest.approx(abs(m.eigenvalue), rel=1e-12)
    assert m.eigenvalue == complex(m.real, m.imag)
    assert m.dominant_states and m.dominant_states[0][1] == pytest.approx(1.0)
    assert {name for name, _ in m.dominant_states} <= set(lm.state_names)
    assert "unstable" in repr(m)
    real_modes = [m for m in modes if not m.oscillatory and m.real < 0]
    for rm in real_modes:
        assert rm.time_constant_s == pytest.approx(-1.0 / rm.real)
    assert "Modes (eigenvalues of A)" in lm.summary() and "(unstable)" in str(lm)
    assert "LinearModel(states=12" in repr(lm)


def test_linearize_about_a_state_mapping_and_a_packed_state(evtol, evtol_hover):
    r = evtol_hover
    by_trim = tiltsim.linearize(evtol, r, states="u,w,q,theta", outputs="pitch,airspeed")
    by_map = tiltsim.linearize(evtol, r.state_dict, r.commands, states="u,w,q,theta",
                               outputs=["pitch", "airspeed"])
    by_vec = tiltsim.linearize(evtol, r.state, r.commands, states=["u", "w", "q", "theta"],
                               outputs=["pitch", "airspeed"])
    for other in (by_map, by_vec):
        np.testing.assert_allclose(other.A, by_trim.A, rtol=1e-9, atol=1e-12)
        np.testing.assert_allclose(other.B, by_trim.B, rtol=1e-9, atol=1e-12)
    assert by_trim.output_names == ["pitch", "airspeed"]
    assert by_trim.output_units == ["rad", "m/s"]
    # C: pitch output is the θ state.
    np.testing.assert_allclose(by_trim.C[0], [0, 0, 0, 1], atol=1e-8)
    assert np.all(by_trim.D == 0.0) or np.max(np.abs(by_trim.D)) < 1e-8


def test_linearize_arguments_are_validated(evtol, uam, evtol_hover, root):
    r = evtol_hover
    cases = [
        ({"states": "u,zz"}, ValueError, "^states: unknown name 'zz'"),
        ({"states": "u,u"}, ValueError, "^states: 'u' is listed twice"),
        ({"states": "surface[9]"}, ValueError, r"^states: unknown name 'surface\[9\]'"),
        ({"inputs": ["rotor_speed_cmd[8]"]}, ValueError, "^inputs: unknown name"),
        ({"outputs": "altitude,nope"}, ValueError, "^outputs: unknown name 'nope'"),
        ({"states": 3}, TypeError, "^states: expected a comma-separated str"),
        ({"altitude_m": 100.0}, ValueError, "^altitude_m: a TrimResult fixes the environment"),
        ({"earth": "wgs84"}, ValueError, "^earth: a TrimResult fixes"),
    ]
    for kwargs, exc, match in cases:
        with pytest.raises(exc, match=match):
            tiltsim.linearize(evtol, r, **kwargs)
    # A 6-rotor vehicle has no rotor_speed[6].
    u = tiltsim.trim(uam, "hover")
    with pytest.raises(ValueError, match=r"^states: unknown name 'rotor_speed\[6\]'"):
        tiltsim.linearize(uam, u, states="rotor_speed[6]")
    with pytest.raises(ValueError, match="^point: a trim of"):
        tiltsim.linearize(uam, r)
    # The same file loaded again is the same aircraft.
    tiltsim.linearize(vehicle(root, "evtol_8prop.toml"), r, states="u")
    with pytest.raises(ValueError, match="^point: expected length 37"):
        tiltsim.linearize(evtol, np.zeros(5))
    with pytest.raises(ValueError, match="^point: q_eb"):
        tiltsim.linearize(evtol, np.zeros(37))
    with pytest.raises(ValueError, match=r"^point\[2\] is NaN"):
        tiltsim.linearize(evtol, np.where(np.arange(37) == 2, np.nan, r.state))
    with pytest.raises(TypeError, match="^point: expected a TrimResult"):
        tiltsim.linearize(evtol, "hover")
    with pytest.raises(ValueError, match="^state: unknown key 'bogus'"):
        tiltsim.linearize(evtol, {"bogus": [1.0]})


def test_to_statespace(evtol, evtol_hover):
    control = pytest.importorskip("control")
    lm = tiltsim.linearize(evtol, evtol_hover, states="u,w,q,theta", outputs="pitch")
    ss = lm.to_statespace()
    assert isinstance(ss, control.StateSpace)
    np.testing.assert_array_equal(ss.A, lm.A)
    np.testing.assert_array_equal(ss.B, lm.B)
    np.testing.assert_array_equal(ss.C, lm.C)
    np.testing.assert_array_equal(ss.D, lm.D)
    assert ss.state_labels == lm.state_names
    assert ss.input_labels == lm.input_names
    assert ss.output_labels == ["pitch"]
    np.testing.assert_allclose(np.sort_complex(ss.poles()), np.sort_complex(lm.eigenvalues()), atol=1e-9)
    # Without outputs the outputs are the states.
    full = tiltsim.linearize(evtol, evtol_hover, states="u,w").to_statespace()
    np.testing.assert_array_equal(full.C, np.eye(2))
    assert full.output_labels == ["u", "w"]


def test_to_statespace_without_python_control(evtol, evtol_hover, monkeypatch):
    monkeypatch.setitem(sys.modules, "control", None)  # makes `import control` fail
    lm = tiltsim.linearize(evtol, evtol_hover, states="u")
    with pytest.raises(ImportError, match="needs python-control"):
        lm.to_statespace()


# --- envelope ---------------------------------------------------------------------------


def test_envelope_on_a_small_grid(evtol):
    speeds = [0.0, 10.0, 18.0, 21.0, 24.0]
    e = tiltsim.envelope(evtol, speeds, [0.0, 90.0])
    report = evtol.report()
    assert e["trimmed"].shape == (2, 5) and e["trimmed"].dtype == np.bool_
    assert e["rotor_speed_revps"].shape == (2, 5, evtol.rotor_count)
    np.testing.assert_array_equal(e["speeds_mps"], speeds)
    np.testing.assert_array_equal(e["tilts_deg"], [0.0, 90.0])
    assert e["stall_speed_mps"] == pytest.approx(report["stall_speed_mps"], rel=1e-6)
    # On the wing (tilt 0) level flight needs the stall speed.
    below = np.array(speeds) < report["stall_speed_mps"]
    assert not e["trimmed"][0, below].any()
    assert e["trimmed"][0, ~below].all()
    assert e["trimmed"][1, 0], "hover at tilt 90"
    ok = e["trimmed"]
    assert np.all(e["residual"][ok] < 1e-8)
    assert e["status"][1][0] == "converged"
    assert np.isnan(e["tilt_max_deg"]).sum() == (e["trimmed_count"] == 0).sum()
    assert e["phase"][0] == "hover" and e["phase"][-1] == "cruise"
    assert e["weight_n"] == pytest.approx(report["weight_n"], rel=1e-9)


def test_envelope_arguments_are_validated(evtol):
    with pytest.raises(ValueError, match=r"^speeds_mps\[1\]: airspeeds must not be negative"):
        tiltsim.envelope(evtol, [0.0, -1.0], [0.0])
    with pytest.raises(ValueError, match=r"^tilts_deg\[0\] is NaN"):
        tiltsim.envelope(evtol, [0.0], [float("nan")])
    with pytest.raises(ValueError, match="^speeds_mps: needs 1"):
        tiltsim.envelope(evtol, [], [0.0])
    with pytest.raises(ValueError, match="^tilts_deg: 120.00° is outside"):
        tiltsim.envelope(evtol, [0.0], [120.0])
    with pytest.raises(ValueError, match="^max_pitch_deg: must be within"):
        tiltsim.envelope(evtol, [0.0], [0.0], max_pitch_deg=90.0)


# --- docs -------------------------------------------------------------------------------


@pytest.mark.parametrize("func", [tiltsim.trim, tiltsim.linearize, tiltsim.envelope])
def test_docstring_examples_run(func, root, monkeypatch):
    monkeypatch.chdir(root)
    doc = func.__doc__ or ""
    assert ">>>" in doc
    test = doctest.DocTestParser().get_doctest(doc, {}, func.__name__, None, 0)
    runner = doctest.DocTestRunner(optionflags=doctest.NORMALIZE_WHITESPACE)
    out: list[str] = []
    runner.run(test, out=out.append)
    assert runner.failures == 0, "".join(out)
