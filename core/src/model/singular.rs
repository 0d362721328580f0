//! Named singular-condition values.

/// Up to three named scalar conditions that vanish at a kinematic singularity
/// (for the PUMA 560: boundary, interior and wrist). Fixed size, `Copy`, so it can be
/// returned from the real-time loop.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SingularConditions {
    pub names: &'static [&'static str],
    pub values: [f64; 3],
}

impl SingularConditions {
    pub const NONE: SingularConditions = SingularConditions {
        names: &[],
        values: [f64::NAN; 3],
    };

    /// Number of conditions defined.
    pub fn len(&self) -> usize {
        self.names.len()
    }

    pub fn is_empty(&self) -> bool {
        self.names.is_empty()
    }

    /// `(name, value)` pairs.
    pub fn iter(&self) -> impl Iterator<Item = (&'static str, f64)> + '_ {
        self.names.iter().copied().zip(self.values.iter().copied())
    }
}
