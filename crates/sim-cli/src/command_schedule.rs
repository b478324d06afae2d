//! Command schedules: a value as a function of time, from a table of `(t_k, y_k)` points.
//!
//! - [`Interpolation::Linear`]: `y(t) = y_k + (t − t_k)/(t_{k+1} − t_k) · (y_{k+1} − y_k)`
//!   on `[t_k, t_{k+1}]`; two points at the same time make a jump (the later point holds
//!   from that time on).
//! - [`Interpolation::Step`]: `y(t) = y_k` for `t_k ≤ t < t_{k+1}` (zero-order hold).
//!
//! Before the first point the first value holds, after the last point the last value.
//! Times must be finite and non-decreasing, values finite ([`Schedule::new`] says which
//! point is at fault).

/// How a schedule fills the time between its points.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum Interpolation {
    /// Piecewise-linear.
    #[default]
    Linear,
    /// Held until the next point.
    Step,
}

/// A table of `(time [s], value)` points.
#[derive(Clone, Debug, PartialEq)]
pub struct Schedule {
    points: Vec<(f64, f64)>,
    interpolation: Interpolation,
}

/// What is wrong with a schedule's points (the index is 0-based).
#[derive(Clone, Debug, PartialEq)]
pub enum ScheduleError {
    /// No points.
    Empty,
    /// A time or value is not finite.
    NotFinite(usize),
    /// A time is earlier than the one before it.
    OutOfOrder(usize),
}

impl std::fmt::Display for ScheduleError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Self::Empty => write!(f, "needs at least one [time_s, value] point"),
            Self::NotFinite(i) => write!(f, "point {i}: time and value must be finite"),
            Self::OutOfOrder(i) => write!(
                f,
                "point {i}: times must not decrease (this point is earlier than point {})",
                i - 1
            ),
        }
    }
}

impl Schedule {
    /// A schedule through `points`, checked.
    pub fn new(
        points: Vec<(f64, f64)>,
        interpolation: Interpolation,
    ) -> Result<Self, ScheduleError> {
        if points.is_empty() {
            return Err(ScheduleError::Empty);
        }
        for (i, &(t, y)) in points.iter().enumerate() {
            if !t.is_finite() || !y.is_finite() {
                return Err(ScheduleError::NotFinite(i));
            }
            if i > 0 && t < points[i - 1].0 {
                return Err(ScheduleError::OutOfOrder(i));
            }
        }
        Ok(Self {
            points,
            interpolation,
        })
    }

    /// A constant.
    pub fn constant(value: f64) -> Self {
        Self {
            points: vec![(0.0, value)],
            interpolation: Interpolation::Step,
        }
    }

    /// The points.
    pub fn points(&self) -> &[(f64, f64)] {
        &self.points
    }

    /// The value at `t_s` (module header).
    pub fn value(&self, t_s: f64) -> f64 {
        let p = &self.points;
        // Index of the last point at or before t (a jump takes the later point).
        let k = p.partition_point(|&(t, _)| t <= t_s);
        if k == 0 {
            return p[0].1;
        }
        let (t0, y0) = p[k - 1];
        match (self.interpolation, p.get(k)) {
            (Interpolation::Linear, Some(&(t1, y1))) if t1 > t0 => {
                y0 + (t_s - t0) / (t1 - t0) * (y1 - y0)
            }
            _ => y0,
        }
    }

    /// Largest `|value|` of any point (the schedule never leaves `[-max, max]`).
    pub fn max_abs(&self) -> f64 {
        self.points.iter().map(|p| p.1.abs()).fold(0.0, f64::max)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn linear_interpolates_and_holds_the_ends() {
        let s = Schedule::new(vec![(1.0, 0.0), (3.0, 10.0)], Interpolation::Linear).unwrap();
        assert_eq!(s.value(0.0), 0.0);
        assert_eq!(s.value(1.0), 0.0);
        assert!((s.value(2.5) - 7.5).abs() < 1e-12);
        assert_eq!(s.value(3.0), 10.0);
        assert_eq!(s.value(99.0), 10.0);
    }

    #[test]
    fn equal_times_make_a_jump() {
        let s = Schedule::new(
            vec![(0.0, 0.0), (2.0, 0.0), (2.0, 5.0), (4.0, 5.0)],
            Interpolation::Linear,
        )
        .unwrap();
        assert_eq!(s.value(1.999), 0.0);
        assert_eq!(s.value(2.0), 5.0);
        assert_eq!(s.value(3.0), 5.0);
    }

    #[test]
    fn step_holds_until_the_next_point() {
        let s = Schedule::new(vec![(0.0, 1.0), (2.0, 3.0)], Interpolation::Step).unwrap();
        assert_eq!(s.value(1.999), 1.0);
        assert_eq!(s.value(2.0), 3.0);
    }

    #[test]
    fn bad_points_are_named() {
        assert_eq!(
            Schedule::new(vec![], Interpolation::Linear),
            Err(ScheduleError::Empty)
        );
        assert_eq!(
            Schedule::new(
                vec![(0.0, 0.0), (2.0, 1.0), (1.0, 0.0)],
                Interpolation::Linear
            ),
            Err(ScheduleError::OutOfOrder(2))
        );
        assert_eq!(
            Schedule::new(vec![(0.0, f64::NAN)], Interpolation::Step),
            Err(ScheduleError::NotFinite(0))
        );
    }
}
