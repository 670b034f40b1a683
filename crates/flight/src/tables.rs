//! Aerodynamic coefficient tables against the total angle of attack, parsed from CSV text the
//! caller has read (this crate does no I/O; `source` names the text in error messages).
//!
//! Canopy tables have the header `alpha_deg,cd,cl,cm_cp` (drag, lift, and the couple about
//! the canopy's centre of pressure) or the legacy `alpha_deg,cd,cm` (C_m about the joint O,
//! converted by the load model, see [`CanopyMoment`]); payload tables `alpha_deg,cx,cy,cm`.
//! Blank lines and lines starting with `#` are ignored. Angles must be strictly increasing
//! and within [-180, 180] deg; every value finite. Values are linearly interpolated. When no
//! negative angle is given, the table must start at 0 deg and is extended by symmetry: C_D and
//! C_x are even in alpha, C_L, C_m and C_y odd (their value at 0 must then be 0).
//!
//! Large angles: the flight model meets every total angle of attack in [0, 180] deg (a
//! tumbling or inverted canopy), so a table that stops short of 180 deg is extended to it by
//! one documented law: each even column is held at its last value, each odd column falls
//! linearly to 0 at 180 deg, where the direction of an odd coefficient's vector is undefined
//! ([`CoefficientTable::extended_from_deg`] says from where, so the caller can warn). A table
//! with negative angles is extended the same way at both ends. Every error is an
//! [`InputError`] whose key is `source:line` (1-based).
//!
//! Sign convention (both bodies): a positive C_m turns the body so as to increase alpha.

use paradyn_core::InputError;

/// Whether a column is even or odd in the angle of attack (used for the symmetric extension).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Parity {
    Even,
    Odd,
}

/// A table of coefficient columns against alpha (radians), linear interpolation.
#[derive(Debug, Clone, PartialEq)]
pub struct CoefficientTable {
    alpha_rad: Vec<f64>,
    columns: Vec<Vec<f64>>,
    extended_from_deg: Option<f64>,
}

impl CoefficientTable {
    /// Interval index `i` with `alpha[i] <= a < alpha[i+1]` (clamped) and the weight of `i+1`.
    #[inline]
    fn locate(&self, a: f64) -> (usize, f64) {
        let x = &self.alpha_rad;
        let n = x.len();
        // NaN goes to the first row too.
        if n == 1 || a <= x[0] || a.is_nan() {
            return (0, 0.0);
        }
        if a >= x[n - 1] {
            return (n - 2, 1.0);
        }
        let j = x.partition_point(|&v| v <= a); // first index with x[j] > a, 1 <= j <= n-1
        let i = j - 1;
        (i, (a - x[i]) / (x[i + 1] - x[i]))
    }

    /// Column `c` at angle `a` (rad).
    #[inline]
    pub fn value(&self, c: usize, a: f64) -> f64 {
        let col = &self.columns[c];
        if col.len() == 1 {
            return col[0];
        }
        let (i, w) = self.locate(a);
        col[i] + w * (col[i + 1] - col[i])
    }

    /// `column(a) / sin(a)` for an odd column and `a` in [0, pi]: the factor that turns a
    /// coefficient into a vector along `v_hat x axis` (whose length is sin a). Near a = 0 it is
    /// the slope at 0, which keeps the loads smooth through alpha = 0.
    #[inline]
    pub fn odd_over_sin(&self, c: usize, a: f64) -> f64 {
        if a < 1e-6 {
            self.slope(c, 0.0)
        } else {
            self.value(c, a) / a.sin().max(1e-6)
        }
    }

    /// d(column)/d(alpha) of the interval that contains `a` (1/rad).
    pub fn slope(&self, c: usize, a: f64) -> f64 {
        let col = &self.columns[c];
        if col.len() == 1 {
            return 0.0;
        }
        let x = &self.alpha_rad;
        let (i, _) = self.locate(a);
        (col[i + 1] - col[i]) / (x[i + 1] - x[i])
    }

    /// Angles of the (extended) table, rad.
    pub fn alpha_rad(&self) -> &[f64] {
        &self.alpha_rad
    }

    /// One column of the (extended) table.
    pub fn column(&self, c: usize) -> &[f64] {
        &self.columns[c]
    }

    /// The largest |alpha| (deg) the source text gave, when the table was extended from there
    /// to 180 deg by the large-angle law of the module docs; `None` when the text reached 180.
    pub fn extended_from_deg(&self) -> Option<f64> {
        self.extended_from_deg
    }

    /// A table that is constant in alpha (verification cases).
    fn constant(values: &[f64]) -> Self {
        Self {
            alpha_rad: vec![0.0],
            columns: values.iter().map(|&v| vec![v]).collect(),
            extended_from_deg: None,
        }
    }

    /// The same table with column `c` multiplied by `k`.
    fn scaled(&self, c: usize, k: f64) -> Self {
        let mut t = self.clone();
        t.columns[c].iter_mut().for_each(|v| *v *= k);
        t
    }
}

fn err(source: &str, line: usize, reason: impl Into<String>) -> InputError {
    InputError::new(format!("{source}:{line}"), reason)
}

/// Largest magnitude a table's coefficient may have (a canopy's or a payload's coefficients
/// are of order 1; 1e300 overflowed the loads).
pub const MAX_COEFFICIENT: f64 = 100.0;

/// The text without a leading UTF-8 byte-order mark (spreadsheets write one; the TOML reader
/// strips it too).
pub fn strip_bom(text: &str) -> &str {
    text.strip_prefix('\u{feff}').unwrap_or(text)
}

/// The data lines of a CSV text (tables, wind profiles, soundings): 1-based line numbers
/// with the trimmed lines, blank lines and `#` comments skipped, a byte-order mark dropped.
pub fn data_lines(text: &str) -> impl Iterator<Item = (usize, &str)> {
    strip_bom(text)
        .lines()
        .enumerate()
        .map(|(i, l)| (i + 1, l.trim()))
        .filter(|(_, l)| !l.is_empty() && !l.starts_with('#'))
}

/// Shared CSV parser: header check, numbers, monotonic angles, symmetric extension.
fn parse_table(
    text: &str,
    source: &str,
    header: &[&str],
    parity: &[Parity],
) -> Result<CoefficientTable, InputError> {
    let ncol = header.len();
    let mut lines = data_lines(text);
    let Some((hline, h)) = lines.next() else {
        return Err(err(source, 1, "empty table: expected a header line"));
    };
    let got: Vec<&str> = h.split(',').map(str::trim).collect();
    if got != header {
        return Err(err(
            source,
            hline,
            format!("header must be `{}`, got `{h}`", header.join(",")),
        ));
    }
    let mut alpha_deg: Vec<f64> = Vec::new();
    let mut cols: Vec<Vec<f64>> = vec![Vec::new(); ncol - 1];
    let mut first_line = hline + 1;
    let mut last_line = hline;
    for (ln, l) in lines {
        if alpha_deg.is_empty() {
            first_line = ln;
        }
        last_line = ln;
        let fields: Vec<&str> = l.split(',').map(str::trim).collect();
        if fields.len() != ncol {
            return Err(err(
                source,
                ln,
                format!("expected {ncol} columns, got {}", fields.len()),
            ));
        }
        for (k, f) in fields.iter().enumerate() {
            let v: f64 = f.parse().map_err(|_| {
                err(
                    source,
                    ln,
                    format!("column `{}`: `{f}` is not a number", header[k]),
                )
            })?;
            if !v.is_finite() {
                return Err(err(
                    source,
                    ln,
                    format!("column `{}` must be finite, got {v}", header[k]),
                ));
            }
            if k > 0 && v.abs() > MAX_COEFFICIENT {
                return Err(err(
                    source,
                    ln,
                    format!(
                        "column `{}`: {} is not an aerodynamic coefficient (|value| <= \
                         {MAX_COEFFICIENT})",
                        header[k],
                        paradyn_core::error::check::num(v)
                    ),
                ));
            }
            if k > 0 && header[k] == "cd" && v < 0.0 {
                return Err(err(
                    source,
                    ln,
                    format!("column `cd`: the drag coefficient must be >= 0, got {v}"),
                ));
            }
            if k == 0 {
                if !(-180.0..=180.0).contains(&v) {
                    return Err(err(
                        source,
                        ln,
                        format!("alpha_deg must be within [-180, 180], got {v}"),
                    ));
                }
                if let Some(&prev) = alpha_deg.last() {
                    if v <= prev {
                        return Err(err(
                            source,
                            ln,
                            format!("alpha_deg must increase strictly: {v} after {prev}"),
                        ));
                    }
                }
                alpha_deg.push(v);
            } else {
                cols[k - 1].push(v);
            }
        }
    }
    if alpha_deg.is_empty() {
        return Err(err(source, last_line + 1, "table has no data rows"));
    }
    if alpha_deg.len() < 2 {
        return Err(err(
            source,
            first_line,
            "a table needs at least two rows (one angle gives no variation with alpha)",
        ));
    }
    if alpha_deg[0] >= 0.0 {
        // Only alpha >= 0 given: extend by symmetry.
        if alpha_deg[0] != 0.0 {
            return Err(err(
                source,
                first_line,
                format!(
                    "a table without negative angles must start at alpha_deg = 0 to be extended \
                     by symmetry, got {}",
                    alpha_deg[0]
                ),
            ));
        }
        for (c, p) in parity.iter().enumerate() {
            if *p == Parity::Odd && cols[c][0] != 0.0 {
                return Err(err(
                    source,
                    first_line,
                    format!(
                        "`{}` is odd in alpha and must be 0 at alpha_deg = 0, got {}",
                        header[c + 1],
                        cols[c][0]
                    ),
                ));
            }
        }
        let n = alpha_deg.len();
        let mut a = Vec::with_capacity(2 * n - 1);
        a.extend(alpha_deg[1..].iter().rev().map(|v| -v));
        a.extend_from_slice(&alpha_deg);
        for (c, p) in parity.iter().enumerate() {
            let s = if *p == Parity::Odd { -1.0 } else { 1.0 };
            let mut e = Vec::with_capacity(2 * n - 1);
            e.extend(cols[c][1..].iter().rev().map(|v| s * v));
            e.extend_from_slice(&cols[c]);
            cols[c] = e;
        }
        alpha_deg = a;
    }
    let extended_from_deg = extend_to_180(&mut alpha_deg, &mut cols, parity);
    Ok(CoefficientTable {
        alpha_rad: alpha_deg.iter().map(|d| d.to_radians()).collect(),
        columns: cols,
        extended_from_deg,
    })
}

/// The large-angle law of the module docs: add rows at -180 and/or 180 deg where the table
/// stops short, even columns held, odd columns zero. Returns the largest |alpha| given when
/// anything was added.
fn extend_to_180(
    alpha_deg: &mut Vec<f64>,
    cols: &mut [Vec<f64>],
    parity: &[Parity],
) -> Option<f64> {
    let reach = alpha_deg[alpha_deg.len() - 1].min(-alpha_deg[0]);
    let end_value = |col: &[f64], i: usize, p: Parity| if p == Parity::Odd { 0.0 } else { col[i] };
    if *alpha_deg.last().expect("non-empty") < 180.0 {
        let i = alpha_deg.len() - 1;
        for (c, p) in parity.iter().enumerate() {
            let v = end_value(&cols[c], i, *p);
            cols[c].push(v);
        }
        alpha_deg.push(180.0);
    }
    if alpha_deg[0] > -180.0 {
        for (c, p) in parity.iter().enumerate() {
            let v = end_value(&cols[c], 0, *p);
            cols[c].insert(0, v);
        }
        alpha_deg.insert(0, -180.0);
    }
    (reach < 180.0).then_some(reach)
}

/// Canopy coefficients at one angle of attack.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct CanopyCoefficients {
    /// Drag coefficient on S0, along `-v_hat` (even in alpha).
    pub cd: f64,
    /// Lift coefficient on S0 (odd), perpendicular to `v_hat` in the plane of `v_hat` and the
    /// canopy axis; positive along `x - (x . v_hat) v_hat`, which swings the canopy back
    /// towards the wind axis. Zero for a legacy table.
    pub cl: f64,
    /// Pitching-moment coefficient on S0 Dc (odd; positive increases alpha), about the point
    /// that [`CanopyTable::moment`] names.
    pub cm: f64,
}

/// About which point a canopy table's C_m is taken.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum CanopyMoment {
    /// The couple about the canopy's centre of pressure (header `alpha_deg,cd,cl,cm_cp`): the
    /// load model adds the lever arm of drag and lift applied there.
    CentreOfPressure,
    /// The moment about the joint O (legacy header `alpha_deg,cd,cm`): the load model applies
    /// the drag at the centre of pressure and the couple `C_m - (arm x drag)` that keeps the
    /// table's moment about O (zero lift).
    Joint,
}

/// Canopy table `alpha_deg,cd,cl,cm_cp` (or the legacy `alpha_deg,cd,cm`).
#[derive(Debug, Clone, PartialEq)]
pub struct CanopyTable {
    table: CoefficientTable,
    moment: CanopyMoment,
}

impl CanopyTable {
    /// Column index of C_D.
    pub const CD: usize = 0;
    /// Column index of C_L.
    pub const CL: usize = 1;
    /// Column index of C_m.
    pub const CM: usize = 2;

    /// Parse a canopy table from CSV text; `source` names it in errors (`source:line`). The
    /// header selects the format: `alpha_deg,cd,cl,cm_cp` or the legacy `alpha_deg,cd,cm`.
    pub fn parse_csv(text: &str, source: &str) -> Result<Self, InputError> {
        let text = strip_bom(text);
        let header = text
            .lines()
            .map(str::trim)
            .find(|l| !l.is_empty() && !l.starts_with('#'))
            .map(|h| h.split(',').map(str::trim).collect::<Vec<_>>());
        let legacy = header.as_deref() == Some(&["alpha_deg", "cd", "cm"][..]);
        if legacy {
            let t = parse_table(
                text,
                source,
                &["alpha_deg", "cd", "cm"],
                &[Parity::Even, Parity::Odd],
            )?;
            let zeros = vec![0.0; t.alpha_rad.len()];
            let CoefficientTable {
                alpha_rad,
                columns,
                extended_from_deg,
            } = t;
            let [cd, cm]: [Vec<f64>; 2] = columns.try_into().expect("two columns");
            return Ok(Self {
                table: CoefficientTable {
                    alpha_rad,
                    columns: vec![cd, zeros, cm],
                    extended_from_deg,
                },
                moment: CanopyMoment::Joint,
            });
        }
        parse_table(
            text,
            source,
            &["alpha_deg", "cd", "cl", "cm_cp"],
            &[Parity::Even, Parity::Odd, Parity::Odd],
        )
        .map(|table| Self {
            table,
            moment: CanopyMoment::CentreOfPressure,
        })
        .map_err(|e| {
            if e.reason.contains("header must be") {
                InputError::new(
                    e.key.clone(),
                    format!(
                        "{} (or the legacy `alpha_deg,cd,cm`, C_m about O)",
                        e.reason
                    ),
                )
            } else {
                e
            }
        })
    }

    /// The default canopy table: the FSI-derived one
    /// ([`CanopyTable::fsi`], `builtin:canopy-dgb-fsi`).
    pub fn paper_default() -> Self {
        Self::fsi()
    }

    /// The default DGB's coefficients from the flexible FSI wind tunnel (`paradyn coeffs` on
    /// the built-in case; `solver-configs/canopy-dgb-fsi.csv`, `builtin:canopy-dgb-fsi`):
    /// measured to 60 deg, extended beyond by the large-angle law of the module docs.
    pub fn fsi() -> Self {
        Self::parse_csv(FSI_CANOPY_CSV, "solver-configs/canopy-dgb-fsi.csv")
            .expect("the built-in FSI canopy table parses")
    }

    /// The synthetic DGB table (`solver-configs/canopy-dgb.csv`, `builtin:canopy-dgb`):
    /// assumed values shaped after the paper's Fig. 11, the default before the FSI table.
    pub fn synthetic() -> Self {
        Self::parse_csv(SYNTHETIC_CANOPY_CSV, "solver-configs/canopy-dgb.csv")
            .expect("the built-in synthetic canopy table parses")
    }

    /// A built-in table by name (`canopy-dgb-fsi` or `canopy-dgb`, the part of a
    /// `builtin:NAME` reference after the prefix); `None` for another name.
    pub fn builtin(name: &str) -> Option<Self> {
        match name {
            "canopy-dgb-fsi" => Some(Self::fsi()),
            "canopy-dgb" => Some(Self::synthetic()),
            _ => None,
        }
    }

    /// Constant C_D, no lift and no couple: a drag body with its force at the centre of
    /// pressure (verification).
    pub fn constant(cd: f64) -> Self {
        Self {
            table: CoefficientTable::constant(&[cd, 0.0, 0.0]),
            moment: CanopyMoment::CentreOfPressure,
        }
    }

    /// The same table with C_D multiplied by `k` (lift and couple unchanged).
    pub fn scaled_drag(&self, k: f64) -> Self {
        Self {
            table: self.table.scaled(Self::CD, k),
            moment: self.moment,
        }
    }

    /// About which point C_m is taken.
    pub fn moment(&self) -> CanopyMoment {
        self.moment
    }

    /// Coefficients at total angle of attack `alpha` (rad).
    #[inline]
    pub fn eval(&self, alpha: f64) -> CanopyCoefficients {
        CanopyCoefficients {
            cd: self.table.value(Self::CD, alpha),
            cl: self.table.value(Self::CL, alpha),
            cm: self.table.value(Self::CM, alpha),
        }
    }

    /// The underlying table.
    pub fn table(&self) -> &CoefficientTable {
        &self.table
    }
}

/// Payload coefficients at one angle of attack.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct PayloadCoefficients {
    /// Axial force coefficient on S_b (positive pushes along -x_b, i.e. opposes travel).
    pub cx: f64,
    /// Normal force coefficient on S_b (odd; positive opposes the cross-flow velocity).
    pub cy: f64,
    /// Pitching-moment coefficient about the payload cm on S_b d (odd; positive increases
    /// alpha).
    pub cm: f64,
}

/// Payload table `alpha_deg,cx,cy,cm`.
#[derive(Debug, Clone, PartialEq)]
pub struct PayloadTable {
    table: CoefficientTable,
}

impl PayloadTable {
    /// Column index of C_x.
    pub const CX: usize = 0;
    /// Column index of C_y.
    pub const CY: usize = 1;
    /// Column index of C_m.
    pub const CM: usize = 2;

    /// Parse a payload table from CSV text; `source` names it in errors (`source:line`).
    pub fn parse_csv(text: &str, source: &str) -> Result<Self, InputError> {
        parse_table(
            strip_bom(text),
            source,
            &["alpha_deg", "cx", "cy", "cm"],
            &[Parity::Even, Parity::Odd, Parity::Odd],
        )
        .map(|table| Self { table })
    }

    /// The default payload table: the finned payload's FSI one ([`PayloadTable::fsi`],
    /// `builtin:payload-fsi`).
    pub fn paper_default() -> Self {
        Self::fsi()
    }

    /// The built-in synthetic payload table (`solver-configs/payload.csv`,
    /// `builtin:payload`): assumed values shaped after the paper's Fig. 12, the default
    /// before the FSI table.
    pub fn synthetic() -> Self {
        Self::parse_csv(DEFAULT_PAYLOAD_CSV, "solver-configs/payload.csv")
            .expect("the built-in payload table parses")
    }

    /// The default finned payload's coefficients from the FSI wind tunnel (`paradyn coeffs
    /// --config solver-configs/payload-coeffs.toml` on `meshes/payload.msh`;
    /// `solver-configs/payload-fsi.csv`, `builtin:payload-fsi`), measured from nose first to
    /// tail first (0-180 deg), so nothing is extended.
    pub fn fsi() -> Self {
        Self::parse_csv(FSI_PAYLOAD_CSV, "solver-configs/payload-fsi.csv")
            .expect("the built-in FSI payload table parses")
    }

    /// A built-in table by name (`payload-fsi` or `payload`, the part of a `builtin:NAME`
    /// reference after the prefix); `None` for another name.
    pub fn builtin(name: &str) -> Option<Self> {
        match name {
            "payload-fsi" => Some(Self::fsi()),
            "payload" => Some(Self::synthetic()),
            _ => None,
        }
    }

    /// All coefficients zero (verification: no payload aerodynamics).
    pub fn zero() -> Self {
        Self {
            table: CoefficientTable::constant(&[0.0, 0.0, 0.0]),
        }
    }

    /// Coefficients at total angle of attack `alpha` (rad).
    #[inline]
    pub fn eval(&self, alpha: f64) -> PayloadCoefficients {
        PayloadCoefficients {
            cx: self.table.value(Self::CX, alpha),
            cy: self.table.value(Self::CY, alpha),
            cm: self.table.value(Self::CM, alpha),
        }
    }

    /// The underlying table.
    pub fn table(&self) -> &CoefficientTable {
        &self.table
    }
}

/// Text of `solver-configs/canopy-dgb-fsi.csv` (the default canopy table), compiled in so
/// the crate runs standalone.
pub const FSI_CANOPY_CSV: &str = include_str!("../../../solver-configs/canopy-dgb-fsi.csv");
/// Text of `solver-configs/canopy-dgb.csv` (the synthetic canopy table).
pub const SYNTHETIC_CANOPY_CSV: &str = include_str!("../../../solver-configs/canopy-dgb.csv");
/// Names of the built-in canopy tables ([`CanopyTable::builtin`]), the default first.
pub const CANOPY_BUILTINS: [&str; 2] = ["canopy-dgb-fsi", "canopy-dgb"];
/// Text of `solver-configs/payload.csv` (the synthetic payload table), compiled in so the
/// crate runs standalone.
pub const DEFAULT_PAYLOAD_CSV: &str = include_str!("../../../solver-configs/payload.csv");
/// Text of `solver-configs/payload-fsi.csv` (the default payload table: the finned payload's
/// FSI one).
pub const FSI_PAYLOAD_CSV: &str = include_str!("../../../solver-configs/payload-fsi.csv");
/// Names of the built-in payload tables ([`PayloadTable::builtin`]), the default first.
pub const PAYLOAD_BUILTINS: [&str; 2] = ["payload-fsi", "payload"];
