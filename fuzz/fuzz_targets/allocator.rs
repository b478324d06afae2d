//! The WLS allocator (5 virtual controls × 24 actuators, the FBW's size) on arbitrary
//! effectiveness, requests, weights, limits, positions, rates, failures and steps — any
//! f64 bit pattern — over a warm-started sequence: the commands are finite and within the
//! reported bounds, a failed actuator with a usable position inside usable limits stays
//! there, and nothing panics. Settings the allocator refuses are replaced by valid
//! defaults, so that every input reaches the solver.
#![no_main]
use fbw::allocation::{ActuatorLimits, WlsAllocator, WlsSettings};
use libfuzzer_sys::arbitrary::{self, Arbitrary};
use libfuzzer_sys::fuzz_target;
use nalgebra::{SMatrix, SVector};

const M: usize = 5;
const N: usize = 24;

#[derive(Debug, Arbitrary)]
struct Step {
    request: [f64; M],
    dt_s: f64,
}

#[derive(Debug, Arbitrary)]
struct Case {
    b: [f64; M * N],
    virtual_weights: [f64; M],
    actuator_weights: [f64; N],
    gamma: f64,
    max_iterations: u16,
    position_min: [f64; N],
    position_max: [f64; N],
    rate: [f64; N],
    position: [f64; N],
    preferred: [f64; N],
    failed: [bool; N],
    steps: Vec<Step>,
}

fuzz_target!(|c: Case| {
    let settings = WlsSettings::<M, N> {
        virtual_weights: SVector::from_column_slice(&c.virtual_weights),
        actuator_weights: SVector::from_column_slice(&c.actuator_weights),
        gamma: c.gamma,
        max_iterations: c.max_iterations,
    };
    // Invalid settings are refused with an error (no panic); the data is then allocated
    // with valid default settings, so that every input reaches the solver.
    let mut allocator = match WlsAllocator::new(settings) {
        Ok(a) => a,
        Err(_) => match WlsAllocator::new(WlsSettings::<M, N>::uniform(1e-3)) {
            Ok(a) => a,
            Err(e) => panic!("the default settings are refused: {e:?}"),
        },
    };
    let b = SMatrix::<f64, M, N>::from_column_slice(&c.b);
    let mut limits = ActuatorLimits::<N> {
        position_min: SVector::from_column_slice(&c.position_min),
        position_max: SVector::from_column_slice(&c.position_max),
        rate_max_per_s: SVector::from_column_slice(&c.rate),
        position: SVector::from_column_slice(&c.position),
        preferred: SVector::from_column_slice(&c.preferred),
        failed: c.failed,
    };
    for s in c.steps.iter().take(16) {
        let v = SVector::<f64, M>::from_column_slice(&s.request);
        let out = allocator.allocate(&b, &v, &limits, s.dt_s);
        for i in 0..N {
            let u = out.command[i];
            assert!(u.is_finite(), "actuator {i}: {u}");
            assert!(
                u >= out.lower[i] && u <= out.upper[i],
                "actuator {i}: {u} outside [{}, {}]",
                out.lower[i],
                out.upper[i]
            );
            let (lo, hi, p) = (
                limits.position_min[i],
                limits.position_max[i],
                limits.position[i],
            );
            if limits.failed[i]
                && lo.is_finite()
                && hi.is_finite()
                && lo <= hi
                && p >= lo
                && p <= hi
            {
                assert_eq!(u, p, "failed actuator {i} moved");
            }
        }
        // `achieved` (B u) is not checked for finiteness: with effectiveness entries near
        // f64::MAX the product of finite values overflows, which the allocator does not
        // promise to avoid (its commands are what it bounds).
        limits.position = out.command;
    }
});
