//! Input handling: coefficient tables (good, symmetric extension, malformed with the right
//! `source:line`), params validation naming the dotted key, serde strictness.

use paradyn_flight::params::IntegratorMethod;
use paradyn_flight::tables::{
    CanopyMoment, DEFAULT_PAYLOAD_CSV, FSI_CANOPY_CSV, SYNTHETIC_CANOPY_CSV,
};
use paradyn_flight::{CanopyTable, FlightParams, ParachuteBody, PayloadParams, PayloadTable};

#[test]
fn synthetic_tables_have_the_papers_shape() {
    let c = CanopyTable::synthetic();
    let cd0 = c.eval(0.0).cd;
    assert!((cd0 - 0.62).abs() < 1e-12);
    let mut peak = (0.0, 0.0);
    for k in 0..=90 {
        let a = (k as f64).to_radians();
        let e = c.eval(a);
        assert!(
            e.cd >= cd0 - 1e-12 || k > 40,
            "C_D(0) is the minimum near 0"
        );
        if e.cd > peak.1 {
            peak = (k as f64, e.cd);
        }
        let m = c.eval(-a);
        assert!((m.cd - e.cd).abs() < 1e-14, "even");
        assert!((m.cm + e.cm).abs() < 1e-14, "odd");
        // A drag body: no lift, no couple about the centre of pressure.
        assert_eq!((e.cl, e.cm), (0.0, 0.0));
    }
    assert_eq!(c.moment(), CanopyMoment::CentreOfPressure);
    assert!((25.0..=30.0).contains(&peak.0), "critical angle {peak:?}");
    assert!(
        c.table().extended_from_deg().is_none(),
        "the default reaches 180 deg"
    );
    let p = PayloadTable::synthetic();
    assert!(p == PayloadTable::builtin("payload").unwrap());
    let e = p.eval(10f64.to_radians());
    assert!((e.cx - 0.54).abs() < 1e-12 && (e.cy - 0.30).abs() < 1e-12);
    assert!((e.cm + 0.20).abs() < 1e-12);
    assert!(SYNTHETIC_CANOPY_CSV.contains("alpha_deg,cd,cl,cm_cp"));
    assert!(DEFAULT_PAYLOAD_CSV.contains("alpha_deg,cx,cy,cm"));
}

/// The default payload table is the finned payload's from the FSI wind tunnel, measured to 180
/// deg (nose first to tail first: not extended), restoring towards nose first and pushing
/// against the cross flow at every angle, tail first pushed back against its travel; the
/// synthetic one stays available by name.
#[test]
fn the_default_payload_table_is_the_fsi_one() {
    let p = PayloadTable::paper_default();
    assert!(p == PayloadTable::fsi());
    assert!(PayloadTable::builtin("payload-fsi").unwrap() == p);
    assert!(PayloadTable::builtin("payload").unwrap() == PayloadTable::synthetic());
    assert!(PayloadTable::builtin("payload-dgb").is_none());
    assert_eq!(p.table().extended_from_deg(), None);
    assert_eq!((p.eval(0.0).cy, p.eval(0.0).cm), (0.0, 0.0));
    let pi = std::f64::consts::PI;
    assert_eq!((p.eval(pi).cy, p.eval(pi).cm), (0.0, 0.0));
    assert!(p.eval(0.0).cx > 0.0 && p.eval(pi).cx < 0.0);
    for k in 1..180 {
        let a = (k as f64).to_radians();
        let (e, m) = (p.eval(a), p.eval(-a));
        assert!(e.cy > 0.0 && e.cm < 0.0, "{k} deg: {e:?}");
        // Mirror-symmetric to round-off (the interpolation at -alpha).
        let near = |x: f64, y: f64| (x - y).abs() <= 1e-14 * y.abs().max(1.0);
        assert!(
            near(m.cx, e.cx) && near(m.cy, -e.cy) && near(m.cm, -e.cm),
            "{k} deg"
        );
    }
}

/// The default canopy table is the FSI wind tunnel's: C_D(0) in the issue's band for the
/// flexible DGB (0.55-0.68; paper 0.62), the moment about O zero at 0 and restoring at every
/// measured angle, the force nearly axial (a negative lift: the canopy's force leans towards
/// its axis) and nearly through the design shape's centre of pressure up to 45 deg (a
/// couple under a tenth of the drag's moment about O; the folded canopy at 60 deg has half),
/// odd and even as the symmetric extension makes
/// them, measured to 60 deg and extended beyond by the large-angle law.
#[test]
fn the_default_canopy_table_is_the_fsi_one() {
    let c = CanopyTable::paper_default();
    assert!(c == CanopyTable::fsi());
    assert!(c == CanopyTable::builtin("canopy-dgb-fsi").unwrap());
    assert!(CanopyTable::builtin("canopy-dgb").unwrap() == CanopyTable::synthetic());
    assert!(CanopyTable::builtin("canopy").is_none());
    assert!(FSI_CANOPY_CSV.contains("alpha_deg,cd,cl,cm_cp"));
    assert_eq!(c.moment(), CanopyMoment::CentreOfPressure);
    let (loads, ..) = paradyn_flight::default_inputs();
    let cd0 = c.eval(0.0).cd;
    assert!((0.55..=0.68).contains(&cd0), "C_D(0) = {cd0}");
    assert_eq!((c.eval(0.0).cl, c.eval(0.0).cm), (0.0, 0.0));
    assert_eq!(loads.canopy_cm_about_o(0.0), 0.0);
    let lever = ParachuteBody::paper_default().cp_distance_m / 7.5;
    for k in 1..=60 {
        let a = (k as f64).to_radians();
        let (e, m) = (c.eval(a), c.eval(-a));
        let cm_o = loads.canopy_cm_about_o(a);
        assert!(cm_o < 0.0, "restoring at {k} deg: {cm_o}");
        assert!(e.cl < 0.0, "lift at {k} deg: {}", e.cl);
        let drag_moment = lever * e.cd * a.sin();
        if k <= 45 {
            assert!(
                e.cm.abs() < 0.1 * drag_moment,
                "couple at {k} deg: {}",
                e.cm
            );
        }
        // Symmetric to round-off (the interpolation's weights are formed from alpha).
        assert!(
            (m.cd - e.cd).abs() < 1e-15
                && (m.cl + e.cl).abs() < 1e-15
                && (m.cm + e.cm).abs() < 1e-15
                && (loads.canopy_cm_about_o(-a) + cm_o).abs() < 1e-15,
            "symmetric at {k} deg"
        );
    }
    assert_eq!(c.table().extended_from_deg(), Some(60.0));
}

#[test]
fn good_table_interpolates_linearly_and_extends_by_symmetry() {
    let text = "# comment\nalpha_deg,cd,cm\n0,0.6,0\n10,0.7,-0.2\n\n20,0.8,-0.3\n";
    let t = CanopyTable::parse_csv(text, "c.csv").unwrap();
    let e = t.eval(5f64.to_radians());
    assert!((e.cd - 0.65).abs() < 1e-12 && (e.cm + 0.1).abs() < 1e-12);
    let e = t.eval(-15f64.to_radians());
    assert!((e.cd - 0.75).abs() < 1e-12 && (e.cm - 0.25).abs() < 1e-12);
    // Legacy header: C_m about O, no lift.
    assert_eq!(t.moment(), CanopyMoment::Joint);
    assert_eq!(t.eval(0.2).cl, 0.0);
    // Beyond its last row (20 deg) to 180 deg: C_D held, C_m falling linearly to 0.
    assert_eq!(t.table().extended_from_deg(), Some(20.0));
    assert!((t.eval(1.0).cd - 0.8).abs() < 1e-12);
    assert!((t.eval(100f64.to_radians()).cm + 0.15).abs() < 1e-12);
    assert!(t.eval(std::f64::consts::PI).cm.abs() < 1e-15);
    assert_eq!(t.table().alpha_rad().len(), 7);
    // The current header: drag, lift and the couple about the centre of pressure.
    let t = CanopyTable::parse_csv(
        "alpha_deg,cd,cl,cm_cp\n0,0.6,0,0\n90,0.3,0.1,-0.05\n180,0.2,0,0\n",
        "n.csv",
    )
    .unwrap();
    assert_eq!(t.moment(), CanopyMoment::CentreOfPressure);
    assert!(t.table().extended_from_deg().is_none());
    let e = t.eval(-45f64.to_radians());
    assert!((e.cd - 0.45).abs() < 1e-12 && (e.cl + 0.05).abs() < 1e-12);
    assert!((e.cm - 0.025).abs() < 1e-12);
    // A table with negative angles is taken as given.
    let full = "alpha_deg,cx,cy,cm\n-10,0.5,-0.3,0.1\n10,0.5,0.3,-0.1\n";
    let p = PayloadTable::parse_csv(full, "p.csv").unwrap();
    assert!((p.eval(0.0).cy).abs() < 1e-12);
}

#[test]
fn malformed_tables_name_source_and_line() {
    let cases: &[(&str, &str, &str)] = &[
        ("", "c.csv:1", "empty"),
        ("alpha,cd,cm\n0,0.6,0\n", "c.csv:1", "header"),
        ("alpha_deg,cd,cm\n0,0.6,0\n10,0.7\n", "c.csv:3", "columns"),
        (
            "alpha_deg,cd,cm\n0,0.6,0\n10,abc,0\n",
            "c.csv:3",
            "not a number",
        ),
        ("alpha_deg,cd,cm\n0,0.6,0\n10,NaN,0\n", "c.csv:3", "finite"),
        (
            "alpha_deg,cd,cm\n0,0.6,0\n10,0.7,-0.1\n10,0.8,-0.2\n",
            "c.csv:4",
            "increase",
        ),
        (
            "alpha_deg,cd,cm\n0,0.6,0\n20,0.7,-0.1\n\n15,0.8,-0.2\n",
            "c.csv:5",
            "increase",
        ),
        ("alpha_deg,cd,cm\n# only a comment\n", "c.csv:2", "no data"),
        (
            "alpha_deg,cd,cm\n5,0.6,0\n10,0.7,-0.1\n",
            "c.csv:2",
            "start at",
        ),
        (
            "alpha_deg,cd,cm\n0,0.6,0.1\n10,0.7,-0.1\n",
            "c.csv:2",
            "odd",
        ),
        (
            "alpha_deg,cd,cm\n0,0.6,0\n200,0.7,-0.1\n",
            "c.csv:3",
            "within",
        ),
        (
            "alpha_deg,cd,cm\n0,0.6,0\n10,inf,-0.1\n",
            "c.csv:3",
            "finite",
        ),
    ];
    for (text, key, why) in cases {
        let e = CanopyTable::parse_csv(text, "c.csv").unwrap_err();
        assert_eq!(&e.key, key, "{text:?}: {e}");
        assert!(e.reason.contains(why), "{text:?}: {e}");
    }
    let e = PayloadTable::parse_csv("alpha_deg,cd,cm\n0,0.6,0\n", "p.csv").unwrap_err();
    assert_eq!(e.key, "p.csv:1");
    let e =
        PayloadTable::parse_csv("alpha_deg,cx,cy,cm\n0,0.5,0,0\n5,0.5,0.1\n", "p.csv").unwrap_err();
    assert_eq!(e.key, "p.csv:3");
}

#[test]
fn params_validation_names_the_key() {
    let mut p = PayloadParams {
        mass_kg: -1.0,
        ..Default::default()
    };
    assert_eq!(p.validate().unwrap_err().key, "payload.mass_kg");
    p.mass_kg = 100.0;
    p.diameter_m = 0.0;
    assert_eq!(p.validate().unwrap_err().key, "payload.diameter_m");
    p.diameter_m = 0.3;
    p.inertia_transverse_kg_m2 = f64::NAN;
    assert_eq!(
        p.validate().unwrap_err().key,
        "payload.inertia_transverse_kg_m2"
    );
    p.inertia_transverse_kg_m2 = 0.1;
    assert_eq!(p.validate().unwrap_err().key, "payload.inertia_axial_kg_m2");

    let mut f = FlightParams::default();
    f.initial.altitude_m = f64::NAN;
    assert_eq!(f.validate().unwrap_err().key, "flight.initial.altitude_m");
    f.initial.altitude_m = 1000.0;
    f.initial.velocity_mps[1] = f64::INFINITY;
    assert_eq!(f.validate().unwrap_err().key, "flight.initial.velocity_mps");
    f.initial.velocity_mps[1] = 0.0;
    f.integrator.dt_s = 0.0;
    assert_eq!(f.validate().unwrap_err().key, "flight.integrator.dt_s");
    f.integrator.dt_s = 0.01;
    f.inflation.fill_time_s = -0.83;
    assert_eq!(
        f.validate().unwrap_err().key,
        "flight.inflation.fill_time_s"
    );
    f.inflation.fill_time_s = 0.83;
    f.apparent_mass.a33_kg = Some(-2.0);
    assert_eq!(f.validate().unwrap_err().key, "flight.apparent_mass.a33_kg");
    f.apparent_mass.a33_kg = None;
    f.deployment.line_stretch_speed_mps = 0.0;
    assert_eq!(
        f.validate().unwrap_err().key,
        "flight.deployment.line_stretch_speed_mps"
    );
    f.deployment.line_stretch_speed_mps = 30.0;
    f.sample_dt_s = 0.0;
    assert_eq!(f.validate().unwrap_err().key, "flight.sample_dt_s");
    f.sample_dt_s = 0.1;
    f.canopy_table = " ".into();
    assert_eq!(f.validate().unwrap_err().key, "flight.canopy_table");
    f.canopy_table = "x.csv".into();
    f.validate().unwrap();

    let mut b = ParachuteBody::paper_default();
    b.inertia_o_kg_m2[1] = 1.0;
    assert_eq!(b.validate().unwrap_err().key, "parachute.inertia_o_kg_m2");
}

#[test]
fn config_sections_reject_unknown_keys_and_fill_defaults() {
    let f: FlightParams = serde_json::from_str(
        r#"{"initial": {"altitude_m": 500}, "integrator": {"method": "rk4", "dt_s": 0.005}}"#,
    )
    .unwrap();
    assert_eq!(f.initial.altitude_m, 500.0);
    assert_eq!(f.integrator.method, IntegratorMethod::Rk4);
    assert_eq!(f.inflation.fill_time_s, 0.83);
    let e = serde_json::from_str::<FlightParams>(r#"{"initial": {"altitude": 500}}"#);
    assert!(e.unwrap_err().to_string().contains("unknown field"));
    let e = serde_json::from_str::<PayloadParams>(r#"{"mass": 5}"#);
    assert!(e.is_err());
    let w: paradyn_flight::WindParams =
        serde_json::from_str(r#"{"velocity_mps": [4, 0, 0], "gust": {"amplitude_mps": 6, "start_time_s": 30, "duration_s": 2}}"#)
            .unwrap();
    w.validate().unwrap();
    assert!(serde_json::from_str::<paradyn_flight::WindParams>(r#"{"speed": 1}"#).is_err());
    // Round trip.
    let s = serde_json::to_string(&FlightParams::default()).unwrap();
    assert_eq!(
        serde_json::from_str::<FlightParams>(&s).unwrap(),
        FlightParams::default()
    );
}

/// A table saved by a spreadsheet starts with a UTF-8 byte-order mark: it reads as the same
/// table (issue 13), for the canopy, payload and wind-profile readers.
#[test]
fn a_byte_order_mark_is_ignored() {
    let canopy = "alpha_deg,cd,cm\n0,0.6,0\n30,0.6,-0.2\n90,0.5,-0.3\n";
    let with = format!("\u{feff}{canopy}");
    assert_eq!(
        CanopyTable::parse_csv(&with, "c.csv").unwrap(),
        CanopyTable::parse_csv(canopy, "c.csv").unwrap()
    );
    let payload = "alpha_deg,cx,cy,cm\n0,0.5,0,0\n90,0,1,0\n180,-0.5,0,0\n";
    assert_eq!(
        PayloadTable::parse_csv(&format!("\u{feff}{payload}"), "p.csv").unwrap(),
        PayloadTable::parse_csv(payload, "p.csv").unwrap()
    );
    let wind = "altitude_m,wind_east_mps,wind_north_mps\n0,1,0\n1000,5,2\n";
    let a =
        paradyn_flight::wind::parse_wind_profile_csv(&format!("\u{feff}{wind}"), "w.csv").unwrap();
    let b = paradyn_flight::wind::parse_wind_profile_csv(wind, "w.csv").unwrap();
    assert_eq!(a.at(500.0), b.at(500.0));
    assert_eq!(a.at(500.0), (3.0, 1.0));
}
