//! The aircraft model as bytes (`fdm_core::model_block`), what the flight computer's model
//! firmware reads: both vehicles and both Earth models read back equal to what was
//! written, with the same derivatives to the bit; corrupted blocks are refused with the
//! reason (magic, version, truncation, a count out of range, a refused part, values left
//! over); the evaluation points of `tiltsim firmware-inputs` read back and the host's
//! derivatives written there are the model's.
use fdm_core::model_block::{self, ModelBlockError, HEADER_BYTES, POINT_BYTES};
use fdm_core::tiltrotor::{Faults, STATE_LEN};
use fdm_core::Vector3;
use sim_cli::firmware_inputs::model_inputs;
use sim_cli::scenario_file::Scenario;
use std::path::{Path, PathBuf};

fn scenarios() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../assets/scenarios")
}

fn block_of(s: &Scenario) -> Vec<u8> {
    let m = &s.aircraft.model;
    let mut b = vec![0; model_block::block_bytes(m, &s.env)];
    assert_eq!(model_block::write(m, &s.env, &mut b), Ok(b.len()));
    b
}

/// The value at `index` of a block.
fn set_value(b: &mut [u8], index: usize, v: f64) {
    let at = HEADER_BYTES + 8 * index;
    b[at..at + 8].copy_from_slice(&v.to_le_bytes());
}

#[test]
fn both_vehicles_read_back_equal_with_the_same_derivatives() {
    // Both vehicles on a flat Earth, and the UAM vehicle's hover on WGS-84.
    for name in [
        "evtol_transition.toml",
        "uam_transition.toml",
        "uam_hover.toml",
    ] {
        let path = scenarios().join(name);
        let mut text = std::fs::read_to_string(&path).unwrap();
        if name == "uam_hover.toml" {
            text.push_str("\n[earth]\nmodel = \"wgs84\"\nlatitude_deg = 48.0\n");
        }
        let s = Scenario::parse(&path, &text).unwrap();
        assert_eq!(
            matches!(s.env.earth, fdm_core::earth::EarthModel::Wgs84(_)),
            name == "uam_hover.toml"
        );
        let b = block_of(&s);
        let (m, e) = model_block::read(&b).unwrap();
        assert_eq!(m, s.aircraft.model, "{name}");
        assert_eq!(e, s.env, "{name}");
        let (_, points, rates) = model_inputs(&s, 20).unwrap();
        assert_eq!(points.len(), 20 * POINT_BYTES);
        for (k, (p, r)) in points
            .chunks_exact(POINT_BYTES)
            .zip(rates.chunks_exact(8 * STATE_LEN))
            .enumerate()
        {
            let (x, cmd, wind) = model_block::read_point(p).unwrap();
            let ours = m.rate(&e, &x, &cmd, &Faults::default(), &wind);
            let theirs = s
                .aircraft
                .model
                .rate(&s.env, &x, &cmd, &Faults::default(), &wind);
            for (i, (a, c)) in ours.iter().zip(theirs.iter()).enumerate() {
                assert_eq!(a.to_bits(), c.to_bits(), "{name} point {k} state {i}");
                let host = f64::from_le_bytes(r[8 * i..8 * i + 8].try_into().unwrap());
                assert_eq!(host.to_bits(), c.to_bits(), "{name} point {k} state {i}");
            }
            if k > 0 {
                assert!(wind.norm() > 0.0, "point {k} draws a wind");
            }
        }
    }
}

#[test]
fn points_round_trip_and_the_first_is_the_initial_state() {
    let s = Scenario::load(&scenarios().join("evtol_transition.toml")).unwrap();
    let (x0, cmd0) = sim_cli::sil_run::initial_point(&s).unwrap();
    let (_, points, _) = model_inputs(&s, 3).unwrap();
    let (x, cmd, wind) = model_block::read_point(&points[..POINT_BYTES]).unwrap();
    assert_eq!(x, x0.to_vector());
    assert_eq!(cmd.rotor_speed_revps, cmd0.rotor_speed_revps);
    assert_eq!(cmd.tilt_rad, cmd0.tilt_rad);
    assert_eq!(cmd.surface_rad, cmd0.surface_rad);
    assert_eq!(wind, Vector3::zeros());
    let (x1, _, _) = model_block::read_point(&points[POINT_BYTES..]).unwrap();
    assert_ne!(x1, x);
    assert!(model_block::read_point(&points[..POINT_BYTES - 1]).is_none());
}

#[test]
fn corrupted_blocks_are_refused_with_the_reason() {
    let s = Scenario::load(&scenarios().join("evtol_transition.toml")).unwrap();
    let good = block_of(&s);
    let n = (good.len() - HEADER_BYTES) / 8;

    let mut b = good.clone();
    b[0] = b'X';
    assert!(matches!(
        model_block::read(&b),
        Err(ModelBlockError::Magic(_))
    ));

    let mut b = good.clone();
    b[4] = 9;
    assert_eq!(model_block::read(&b), Err(ModelBlockError::Version(9)));

    assert!(matches!(
        model_block::read(&good[..good.len() - 8]),
        Err(ModelBlockError::Truncated { .. })
    ));
    assert!(matches!(
        model_block::read(&good[..5]),
        Err(ModelBlockError::Truncated { .. })
    ));

    // One value more than the model has.
    let mut b = good.clone();
    b.extend_from_slice(&0.0f64.to_le_bytes());
    b[8..12].copy_from_slice(&u32::try_from(n + 1).unwrap().to_le_bytes());
    assert_eq!(
        model_block::read(&b),
        Err(ModelBlockError::Length {
            declared: n + 1,
            read: n
        })
    );

    // The airframe's mass negative: refused by the mass properties' validation.
    let mut b = good.clone();
    set_value(&mut b, 0, -1.0);
    let err = model_block::read(&b).unwrap_err();
    assert!(
        matches!(
            err,
            ModelBlockError::Invalid {
                field: "airframe",
                ..
            }
        ),
        "{err}"
    );

    // The surface count (the value after the airframe's 13, the aero's 22 + 3 and the
    // surfaces' 8 × 7) out of range.
    let count_at = 13 + 22 + 3 + 8 * 7;
    let mut b = good.clone();
    let v = f64::from_le_bytes(
        b[HEADER_BYTES + 8 * count_at..HEADER_BYTES + 8 * count_at + 8]
            .try_into()
            .unwrap(),
    );
    assert_eq!(v, 4.0, "the eVTOL's four surfaces are at value {count_at}");
    set_value(&mut b, count_at, 9.5);
    assert_eq!(
        model_block::read(&b),
        Err(ModelBlockError::Invalid {
            field: "aero.surfaces.count",
            value: 9.5
        })
    );

    let mut small = vec![0; good.len() - 1];
    let m = &s.aircraft.model;
    assert_eq!(
        model_block::write(m, &s.env, &mut small),
        Err(ModelBlockError::BufferTooSmall { needed: good.len() })
    );
}
