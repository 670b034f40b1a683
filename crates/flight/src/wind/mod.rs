//! Wind: velocity of the air (world components, m/s) as a function of time and position.
//!
//! Config section `wind`. The models add up, in the order of their fields in [`WindParams`]:
//! `w(t, r) = constant + shear(z) + profile(z) + gust(t, z) + turbulence(t, z)`,
//! each one optional (all absent = still air). One file per model:
//!
//! - [`constant`]: `velocity_mps` (`[east, north, up]`) or, as forecasts give it, `from_deg`
//!   (where the wind blows from, clockwise from north) and `speed_mps`;
//! - [`shear`]: power law `V(z) = V_ref (z / z_ref)^p`, log law
//!   `V(z) = V_ref ln(z / z0) / ln(z_ref / z0)` (zero below `z0`), horizontal, along
//!   `reference_velocity_mps`;
//! - [`profile`]: a tabulated profile (`altitude_m, east, north`), linear in altitude, held
//!   beyond the ends, from `profile_table` or from the wind levels of a `sounding`;
//! - [`gust`]: a discrete gust (MIL-F-8785C 1-cosine) `V = V_m/2 (1 - cos(pi s / d_m))`, `s`
//!   the time since its start or the altitude lost into its layer;
//! - [`turbulence`]: Dryden turbulence (MIL-F-8785C low-altitude form), frozen at the expected
//!   descent speed.
//!
//! Each model implements [`WindModel`]; [`WindField`] sums them. The optional sections
//! (`wind.shear`, `wind.gust`, `wind.turbulence`) implement [`WindSection`] (their checks and
//! the model they build) and are registered in the field list of [`WindParams`], which
//! declares the config struct, its defaults, the sections' validation and the order of the
//! sum in one place.
//!
//! # Adding a wind model
//! One new file and one registration line. Say a thermal: an updraft `w_z = W` inside a
//! vertical column of radius `R` about `[east, north]`, as the section `[wind.thermal]`.
//!
//! 1. `crates/flight/src/wind/thermal.rs` (the file name is the section's key):
//!
//! ```ignore
//! //! Section `wind.thermal`: an updraft `w_z = W` within the radius `R` of a vertical
//! //! column through `centre_m` (`[east, north]`), zero outside.
//!
//! use super::{WindModel, WindSection};
//! use paradyn_core::error::check;
//! use paradyn_core::{InputError, Vec3};
//! use serde::{Deserialize, Serialize};
//! use std::sync::Arc;
//!
//! /// `wind.thermal`.
//! #[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
//! #[serde(deny_unknown_fields)]
//! pub struct ThermalParams {
//!     /// Updraft speed W, m/s.
//!     pub speed_mps: f64,
//!     /// Column axis `[east, north]`, m.
//!     pub centre_m: [f64; 2],
//!     /// Column radius R, m.
//!     pub radius_m: f64,
//! }
//!
//! impl WindSection for ThermalParams {
//!     fn validate(&self) -> Result<(), InputError> {
//!         check::finite("speed_mps", self.speed_mps)?;
//!         check::finite_all("centre_m", &self.centre_m)?;
//!         check::positive("radius_m", self.radius_m)
//!     }
//!
//!     fn build(&self, _duration_s: f64) -> Arc<dyn WindModel> {
//!         Arc::new(self.clone())
//!     }
//! }
//!
//! impl WindModel for ThermalParams {
//!     fn velocity(&self, _t: f64, r: &Vec3) -> Vec3 {
//!         let d = (r.x - self.centre_m[0]).hypot(r.y - self.centre_m[1]);
//!         let w = if d <= self.radius_m { self.speed_mps } else { 0.0 };
//!         Vec3::new(0.0, 0.0, w)
//!     }
//! }
//! ```
//!
//! 2. its line (with a doc comment) in the field list of `wind_params!` below, at the place
//!    where the sum should add it (the last place keeps every existing sum bit-identical):
//!
//! ```ignore
//!     /// Optional thermal updraft.
//!     thermal: Option<thermal::ThermalParams> = None => model,
//! ```
//!
//! That declares `mod thermal`, adds the optional field `thermal` to [`WindParams`] (so the
//! config reads `[wind.thermal]`, its errors are keyed `wind.thermal.<key>`) and adds the model
//! to every [`WindField`] built from a config that has the section. Nothing outside this
//! directory changes: callers build the field with [`WindField::new`] and query
//! [`WindField::velocity`].

pub mod constant;
pub mod profile;

pub use constant::Constant;
pub use gust::{one_minus_cosine_shape, GustParams};
pub use profile::{parse_wind_profile_csv, WindProfile};
pub use shear::{ShearLaw, ShearParams};
pub use turbulence::{TurbulenceIntensity, TurbulenceParams};

use paradyn_core::error::check;
use paradyn_core::{InputError, Vec3};
use serde::{Deserialize, Serialize};
use std::sync::Arc;

/// One wind model: the velocity of the air it contributes, a pure function of (t, position).
pub trait WindModel: std::fmt::Debug + Send + Sync {
    /// This model's wind velocity (world, m/s) at time `t` and world position `r` (`r.z`: height
    /// above ground).
    fn velocity(&self, t: f64, r: &Vec3) -> Vec3;

    /// `w += velocity(t, r)`: how [`WindField`] sums the models. A horizontal model overrides
    /// it to add east and north only, so that `w.z` stays exactly what it was (adding `+0`
    /// would turn a `-0` into `+0`).
    #[inline]
    fn add_to(&self, t: f64, r: &Vec3, w: &mut Vec3) {
        *w += self.velocity(t, r);
    }
}

/// An optional config section `wind.<key>` of a model: its checks and the model it builds.
/// Registered with a line in the field list of [`WindParams`] (see the module docs).
pub trait WindSection {
    /// Check the section; keys are relative to it (`wind.<key>.` is prefixed).
    fn validate(&self) -> Result<(), InputError>;

    /// The model for a run of `duration_s` (precomputed series cover `[0, duration_s]`).
    fn build(&self, duration_s: f64) -> Arc<dyn WindModel>;
}

/// Declares [`WindParams`] from its field list (the serde shape: the fields in this order,
/// each `name: type = default`) and registers the models: a field marked `=> model` is an
/// optional section whose type implements [`WindSection`], defined in the file `<name>.rs`;
/// `=> profile` marks where the tabulated profile is summed. The sum follows the list.
macro_rules! wind_params {
    ($( $(#[$doc:meta])* $field:ident: $ty:ty = $default:expr $(=> $role:ident)?, )*) => {
        $( $( wind_params!(@mod $role $field); )? )*

        /// Config section `wind`.
        #[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
        #[serde(deny_unknown_fields, default)]
        pub struct WindParams {
            $( $(#[$doc])* pub $field: $ty, )*
        }

        impl Default for WindParams {
            fn default() -> Self {
                Self { $( $field: $default, )* }
            }
        }

        /// Check the registered sections in list order (keys `<name>.`).
        fn validate_sections(p: &WindParams) -> Result<(), InputError> {
            $( $( wind_params!(@validate $role p $field); )? )*
            Ok(())
        }

        /// The models of `p` after the constant wind, in list order: the registered sections
        /// present and, at the `profile` field, the tabulated profile if given.
        fn registered_models(
            p: &WindParams,
            profile: Option<WindProfile>,
            duration_s: f64,
        ) -> Vec<Arc<dyn WindModel>> {
            let mut models: Vec<Arc<dyn WindModel>> = Vec::new();
            $( $( wind_params!(@build $role p $field profile duration_s models); )? )*
            models
        }
    };
    (@mod model $field:ident) => {
        pub mod $field;
    };
    (@mod profile $field:ident) => {};
    (@validate model $p:ident $field:ident) => {
        if let Some(s) = &$p.$field {
            WindSection::validate(s).map_err(|e| e.within(stringify!($field)))?;
        }
    };
    (@validate profile $p:ident $field:ident) => {};
    (@build model $p:ident $field:ident $profile:ident $d:ident $models:ident) => {
        if let Some(s) = &$p.$field {
            $models.push(WindSection::build(s, $d));
        }
    };
    (@build profile $p:ident $field:ident $profile:ident $d:ident $models:ident) => {
        if let Some(pr) = $profile {
            $models.push(Arc::new(pr));
        }
    };
}

wind_params! {
    /// Constant wind `[east, north, up]`, m/s. Default `[0, 0, 0]`.
    velocity_mps: [f64; 3] = [0.0; 3],
    /// Constant wind as a direction: where it blows from, deg clockwise from north (with
    /// `speed_mps`; instead of a horizontal `velocity_mps`).
    from_deg: Option<f64> = None,
    /// Speed of the constant wind given by `from_deg`, m/s.
    speed_mps: Option<f64> = None,
    /// Optional shear profile.
    shear: Option<shear::ShearParams> = None => model,
    /// Optional tabulated profile: path of a CSV `altitude_m,wind_east_mps,wind_north_mps`,
    /// read by the caller and passed to [`WindField::new`] as a [`WindProfile`].
    profile_table: Option<String> = None => profile,
    /// Optional sounding file (University of Wyoming text or CSV, [`crate::sounding`]): its
    /// wind levels become the tabulated profile (heights above mean sea level, made relative
    /// to `flight.ground_elevation_m`) and, with `sounding_atmosphere`, its pressure and
    /// temperature replace US76. Read by the caller; not together with `profile_table`.
    sounding: Option<String> = None,
    /// `auto` (default: `csv` for a `.csv` name, else `wyoming`), `wyoming` or `csv`.
    sounding_format: crate::sounding::SoundingFormat = crate::sounding::SoundingFormat::Auto,
    /// Take density and temperature from the sounding instead of US76. Default true.
    sounding_atmosphere: bool = true,
    /// Optional discrete gust.
    gust: Option<gust::GustParams> = None => model,
    /// Optional Dryden turbulence.
    turbulence: Option<turbulence::TurbulenceParams> = None => model,
}

impl WindParams {
    /// Validate; keys are relative to the section (`wind.` is prefixed).
    pub fn validate(&self) -> Result<(), InputError> {
        self.validate_inner().map_err(|e| e.within("wind"))
    }

    fn validate_inner(&self) -> Result<(), InputError> {
        check::finite_all("velocity_mps", &self.velocity_mps)?;
        let horizontal = self.velocity_mps[0] != 0.0 || self.velocity_mps[1] != 0.0;
        polar_form(
            ("from_deg", self.from_deg),
            ("speed_mps", self.speed_mps),
            ("velocity_mps", horizontal),
        )?;
        if self.sounding.is_some() && self.profile_table.is_some() {
            return Err(InputError::new(
                "sounding",
                "give either `sounding` or `profile_table`, not both",
            ));
        }
        for (key, path) in [
            ("sounding", &self.sounding),
            ("profile_table", &self.profile_table),
        ] {
            if path.as_ref().is_some_and(|p| p.trim().is_empty()) {
                return Err(InputError::new(key, "must not be empty"));
            }
        }
        validate_sections(self)
    }

    /// The mean wind (the constant wind's horizontal part, the shear's reference wind) scaled
    /// by `k` and turned by `deg` ([`scale_rotate`]); gust and turbulence unchanged. The
    /// direction forms are folded into the vectors. With a tabulated profile, apply
    /// [`WindProfile::scaled_rotated`] to it as well.
    pub fn mean_scaled_rotated(&self, k: f64, deg: f64) -> Self {
        let mut w = self.clone();
        let c = self.constant_mps();
        let [e, n] = scale_rotate([c[0], c[1]], k, deg);
        w.velocity_mps = [e, n, c[2]];
        w.from_deg = None;
        w.speed_mps = None;
        if let Some(s) = w.shear.as_mut() {
            s.reference_velocity_mps = scale_rotate(s.reference_mps(), k, deg);
            s.reference_from_deg = None;
            s.reference_speed_mps = None;
        }
        w
    }
}

/// Check a wind given as direction and speed: both or neither, finite, speed >= 0, and not
/// together with the vector form (`vector.1` true when that is non-zero).
fn polar_form(
    dir: (&str, Option<f64>),
    speed: (&str, Option<f64>),
    vector: (&str, bool),
) -> Result<(), InputError> {
    match (dir.1, speed.1) {
        (None, None) => Ok(()),
        (Some(_), None) => Err(InputError::new(
            speed.0,
            format!("missing: `{}` needs a speed", dir.0),
        )),
        (None, Some(_)) => Err(InputError::new(
            dir.0,
            format!("missing: `{}` needs a direction", speed.0),
        )),
        (Some(d), Some(v)) => {
            check::finite(dir.0, d)?;
            check::non_negative(speed.0, v)?;
            if vector.1 {
                return Err(InputError::new(
                    dir.0,
                    format!(
                        "give the wind either as `{}` or as `{}` and `{}`, not both",
                        vector.0, dir.0, speed.0
                    ),
                ));
            }
            Ok(())
        }
    }
}

/// `[east, north]` plus the wind from `from_deg` at `speed`, when both are given.
fn plus_polar(v: [f64; 2], from_deg: Option<f64>, speed: Option<f64>) -> [f64; 2] {
    match (from_deg, speed) {
        (Some(d), Some(s)) => {
            let [e, n] = crate::sounding::from_direction(d, s);
            [v[0] + e, v[1] + n]
        }
        _ => v,
    }
}

/// `[east, north]` scaled by `k` and turned by `deg` in the sense of the wind direction
/// (clockwise seen from above: a wind from 270 deg turned by +10 deg comes from 280 deg).
pub fn scale_rotate(v: [f64; 2], k: f64, deg: f64) -> [f64; 2] {
    let (s, c) = deg.to_radians().sin_cos();
    [k * (v[0] * c + v[1] * s), k * (v[1] * c - v[0] * s)]
}

/// The wind field of one run: an immutable, reproducible function of (t, position), the
/// constant wind plus the models in the order of [`WindParams`]' fields.
#[derive(Debug, Clone)]
pub struct WindField {
    constant: Constant,
    models: Vec<Arc<dyn WindModel>>,
}

impl WindField {
    /// Still air.
    pub fn calm() -> Self {
        Self {
            constant: Constant {
                velocity: Vec3::zeros(),
            },
            models: Vec::new(),
        }
    }

    /// Build from validated params, the tabulated profile (if `params.profile_table` is set the
    /// caller parses it with [`parse_wind_profile_csv`]) and the run duration (the turbulence
    /// series is precomputed over `[0, duration_s]` and held beyond).
    pub fn new(params: &WindParams, profile: Option<WindProfile>, duration_s: f64) -> Self {
        Self {
            constant: Constant::new(params),
            models: registered_models(params, profile, duration_s),
        }
    }

    /// Wind velocity (world, m/s) at time `t` and world position `r` (z = height above
    /// ground): `w = constant + sum_i w_i(t, r)`, summed in order.
    #[inline]
    pub fn velocity(&self, t: f64, r: &Vec3) -> Vec3 {
        let mut w = self.constant.velocity(t, r);
        for m in &self.models {
            m.add_to(t, r, &mut w);
        }
        w
    }

    /// True when the field is zero everywhere (no constant wind and no model).
    pub fn is_calm(&self) -> bool {
        self.constant.velocity == Vec3::zeros() && self.models.is_empty()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn scale_rotate_turns_the_from_direction() {
        use crate::sounding::from_direction;
        let v = from_direction(270.0, 10.0);
        let [e, n] = scale_rotate(v, 1.5, 10.0);
        let w = from_direction(280.0, 15.0);
        assert!(
            (e - w[0]).abs() < 1e-12 && (n - w[1]).abs() < 1e-12,
            "{e} {n} {w:?}"
        );
        let p = WindParams {
            from_deg: Some(90.0),
            speed_mps: Some(4.0),
            velocity_mps: [0.0, 0.0, 0.5],
            ..Default::default()
        };
        p.validate().unwrap();
        let q = p.mean_scaled_rotated(0.5, -90.0); // from the north at 2 m/s
        assert!(q.velocity_mps[0].abs() < 1e-12 && (q.velocity_mps[1] + 2.0).abs() < 1e-12);
        assert_eq!(q.velocity_mps[2], 0.5);
        let bad = WindParams {
            from_deg: Some(90.0),
            speed_mps: Some(4.0),
            velocity_mps: [1.0, 0.0, 0.0],
            ..Default::default()
        };
        assert_eq!(bad.validate().unwrap_err().key, "wind.from_deg");
        let half = WindParams {
            from_deg: Some(90.0),
            ..Default::default()
        };
        assert_eq!(half.validate().unwrap_err().key, "wind.speed_mps");
    }

    fn sheared_gusty() -> WindParams {
        WindParams {
            velocity_mps: [1.0, 0.0, -0.0],
            shear: Some(ShearParams {
                reference_from_deg: None,
                reference_speed_mps: None,
                law: ShearLaw::Power,
                reference_height_m: 10.0,
                reference_velocity_mps: [0.0, 2.0],
                exponent: 1.0 / 7.0,
                roughness_length_m: 0.03,
            }),
            gust: Some(GustParams {
                amplitude_mps: 4.0,
                direction: [0.0, 2.0, 0.0],
                from_deg: None,
                start_time_s: Some(10.0),
                duration_s: Some(2.0),
                hold_s: None,
                start_altitude_m: None,
                length_m: None,
                hold_m: None,
            }),
            profile_table: Some("w.csv".into()),
            ..Default::default()
        }
    }

    /// At the reference height the power law is exactly 1 and the gust is at full amplitude
    /// after its ramp, so the sum is exact.
    #[test]
    fn components_add_up() {
        let p = WindParams {
            profile_table: None,
            ..sheared_gusty()
        };
        p.validate().unwrap();
        let f = WindField::new(&p, None, 100.0);
        let w = f.velocity(20.0, &Vec3::new(0.0, 0.0, 10.0));
        assert_eq!(w, Vec3::new(1.0, 6.0, 0.0));
        assert!(!f.is_calm() && WindField::calm().is_calm());
        assert!(WindField::new(&WindParams::default(), None, 1.0).is_calm());
    }

    /// The field is the constant wind plus each model's velocity, in the order of the fields
    /// (shear, profile, gust), and horizontal models leave the up component untouched (a -0
    /// stays -0).
    #[test]
    fn field_is_the_ordered_sum_of_its_models() {
        let p = sheared_gusty();
        p.validate().unwrap();
        let profile = parse_wind_profile_csv(
            "altitude_m,wind_east_mps,wind_north_mps\n0,0.1,0.7\n300,3.3,-2.9\n",
            "w.csv",
        )
        .unwrap();
        let f = WindField::new(&p, Some(profile.clone()), 100.0);
        let shear = p.shear.as_ref().unwrap().build(100.0);
        let gust = p.gust.as_ref().unwrap().build(100.0);
        for (t, z) in [(0.0, 37.0), (11.0, 123.4), (30.0, 250.0), (5.0, -1.0)] {
            let r = Vec3::new(3.0, -4.0, z);
            let mut e = Vec3::new(1.0, 0.0, -0.0);
            let s = shear.velocity(t, &r);
            e.x += s.x;
            e.y += s.y;
            let (pe, pn) = profile.at(z);
            e.x += pe;
            e.y += pn;
            e += gust.velocity(t, &r);
            let w = f.velocity(t, &r);
            assert_eq!(
                [w.x.to_bits(), w.y.to_bits(), w.z.to_bits()],
                [e.x.to_bits(), e.y.to_bits(), e.z.to_bits()],
                "t {t} z {z}: {w} vs {e}"
            );
        }
        let calm_up = WindField::new(
            &WindParams {
                velocity_mps: [0.0, 0.0, -0.0],
                gust: None,
                ..sheared_gusty()
            },
            Some(profile),
            100.0,
        )
        .velocity(0.0, &Vec3::new(0.0, 0.0, 50.0));
        assert!(
            calm_up.z == 0.0 && calm_up.z.is_sign_negative(),
            "{calm_up}"
        );
    }

    #[test]
    fn empty_paths_are_rejected_with_their_keys() {
        for (sounding, table, key) in [
            (Some(" "), None, "wind.sounding"),
            (None, Some(""), "wind.profile_table"),
            (Some("s.csv"), Some("w.csv"), "wind.sounding"),
        ] {
            let p = WindParams {
                sounding: sounding.map(Into::into),
                profile_table: table.map(Into::into),
                ..Default::default()
            };
            assert_eq!(p.validate().unwrap_err().key, key);
        }
    }
}
