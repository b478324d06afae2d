//! The wire format of the FBW's stored data ([`crate::parameter_block`],
//! [`crate::flight_record`]): a flat sequence of IEEE-754 f64 values, little-endian, one
//! per scalar field, in declaration order, whatever [`Real`] is.
//!
//! Reals are stored as they are; counts, iteration caps, flags and enum tags as whole
//! numbers, refused on reading when they are not one of their field's values; vectors
//! and arrays element by element (matrices column by column) at full capacity.
//!
//! Each struct's walk is out of line: inlined into one frame, the walk of the FBW's
//! parameters took 20 KiB of a flight computer's stack.
use crate::math::Real;
use nalgebra::SMatrix;

/// A pass over the payload's values, writing, reading or counting them.
pub(crate) trait Walker {
    /// The wire value of a field whose current value is `v`: the writer stores `v`, the
    /// reader returns the next stored value.
    fn wire(&mut self, v: f64) -> f64;
    /// The value just passed was not one of its field's values.
    fn invalid(&mut self, value: f64);
}

/// A type whose fields the walkers visit.
pub(crate) trait Walk {
    fn walk<W: Walker>(&mut self, w: &mut W);
}

impl Walk for Real {
    // The wire is f64 whatever `Real` is (a no-op conversion in the f64 build).
    #[allow(clippy::useless_conversion, clippy::unnecessary_cast)]
    fn walk<W: Walker>(&mut self, w: &mut W) {
        *self = w.wire(f64::from(*self)) as Real;
    }
}

/// A whole number in `0 ..= max`.
pub(crate) fn whole<W: Walker>(w: &mut W, current: u32, max: u32) -> u32 {
    let v = w.wire(f64::from(current));
    if v >= 0.0 && v <= f64::from(max) && v == (v as u32) as f64 {
        v as u32
    } else {
        w.invalid(v);
        0
    }
}

impl Walk for usize {
    fn walk<W: Walker>(&mut self, w: &mut W) {
        let current = u32::try_from(*self).unwrap_or(u32::MAX);
        *self = whole(w, current.min(u32::from(u16::MAX)), u32::from(u16::MAX)) as usize;
    }
}

impl Walk for u16 {
    fn walk<W: Walker>(&mut self, w: &mut W) {
        *self = whole(w, u32::from(*self), u32::from(u16::MAX)) as u16;
    }
}

impl Walk for bool {
    fn walk<W: Walker>(&mut self, w: &mut W) {
        *self = whole(w, u32::from(*self), 1) == 1;
    }
}

impl<T: Walk, const N: usize> Walk for [T; N] {
    fn walk<W: Walker>(&mut self, w: &mut W) {
        for x in self.iter_mut() {
            x.walk(w);
        }
    }
}

impl<const R: usize, const C: usize> Walk for SMatrix<Real, R, C> {
    fn walk<W: Walker>(&mut self, w: &mut W) {
        for x in self.iter_mut() {
            x.walk(w);
        }
    }
}

/// `Walk` for a struct, visiting the listed fields in order; the destructuring makes a
/// field left out of the list a compile error.
macro_rules! walk_fields {
    ($($ty:ty { $($field:ident),* $(,)? })*) => {$(
        impl Walk for $ty {
            // Out of line: a struct's walk in its own frame (module header).
            #[inline(never)]
            fn walk<W: Walker>(&mut self, w: &mut W) {
                let Self { $($field),* } = self;
                $( $field.walk(w); )*
            }
        }
    )*};
}

/// Counts the values.
pub(crate) struct Counter(pub(crate) usize);

impl Walker for Counter {
    fn wire(&mut self, v: f64) -> f64 {
        self.0 += 1;
        v
    }
    fn invalid(&mut self, _: f64) {}
}

/// Writes the values into `out` from byte `at` on (values past its end are dropped).
pub(crate) struct Writer<'a> {
    pub(crate) out: &'a mut [u8],
    pub(crate) at: usize,
}

impl Walker for Writer<'_> {
    fn wire(&mut self, v: f64) -> f64 {
        if let Some(slot) = self.out.get_mut(self.at..self.at + 8) {
            slot.copy_from_slice(&v.to_le_bytes());
        }
        self.at += 8;
        v
    }
    fn invalid(&mut self, _: f64) {}
}

/// Reads the values from `payload` (NaN past its end); remembers the first invalid one.
pub(crate) struct Reader<'a> {
    pub(crate) payload: &'a [u8],
    pub(crate) at: usize,
    pub(crate) invalid: Option<(usize, f64)>,
}

impl Walker for Reader<'_> {
    fn wire(&mut self, _: f64) -> f64 {
        let v = match self.payload.get(self.at..self.at + 8) {
            Some(b) => {
                let mut le = [0u8; 8];
                le.copy_from_slice(b);
                f64::from_le_bytes(le)
            }
            None => f64::NAN,
        };
        self.at += 8;
        v
    }
    fn invalid(&mut self, value: f64) {
        if self.invalid.is_none() {
            self.invalid = Some((self.at / 8 - 1, value));
        }
    }
}

pub(crate) use walk_fields;
