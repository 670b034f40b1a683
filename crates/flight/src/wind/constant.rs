//! The constant wind, `w = velocity_mps + from_direction(from_deg, speed_mps)` (`[east, north,
//! up]`, m/s): the start of the field's sum, so it is built from the fixed fields of
//! [`WindParams`] rather than registered as a section.

use super::{plus_polar, WindModel, WindParams};
use paradyn_core::Vec3;

/// The constant wind of a run.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Constant {
    /// `[east, north, up]`, m/s.
    pub velocity: Vec3,
}

impl Constant {
    /// The constant wind of `params` ([`WindParams::constant_mps`]).
    pub fn new(params: &WindParams) -> Self {
        Self {
            velocity: Vec3::from(params.constant_mps()),
        }
    }
}

impl WindModel for Constant {
    #[inline]
    fn velocity(&self, _t: f64, _r: &Vec3) -> Vec3 {
        self.velocity
    }
}

impl WindParams {
    /// The constant wind `[east, north, up]`, m/s: `velocity_mps` plus the one given by
    /// `from_deg` and `speed_mps`.
    pub fn constant_mps(&self) -> [f64; 3] {
        let v = self.velocity_mps;
        let [e, n] = plus_polar([v[0], v[1]], self.from_deg, self.speed_mps);
        [e, n, v[2]]
    }
}
