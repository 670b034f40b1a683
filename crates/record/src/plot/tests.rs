use super::*;

const PNG_SIGNATURE: [u8; 8] = [0x89, b'P', b'N', b'G', b'\r', b'\n', 0x1a, b'\n'];

/// Width and height from the IHDR chunk, after checking the signature.
fn png_size(bytes: &[u8]) -> (u32, u32) {
    assert_eq!(bytes[..8], PNG_SIGNATURE, "not a PNG");
    assert_eq!(&bytes[12..16], b"IHDR");
    (
        u32::from_be_bytes(bytes[16..20].try_into().unwrap()),
        u32::from_be_bytes(bytes[20..24].try_into().unwrap()),
    )
}

/// Non-white pixels in an RGB buffer of width `w`, inside rows `rows`.
fn ink(buf: &[u8], w: u32, rows: std::ops::Range<u32>) -> usize {
    let stride = 3 * w as usize;
    rows.map(|r| {
        buf[r as usize * stride..(r as usize + 1) * stride]
            .chunks_exact(3)
            .filter(|p| p.iter().any(|&c| c < 200))
            .count()
    })
    .sum()
}

#[test]
fn embedded_font_renders_text() {
    assert!(ensure_font(), "embedded DejaVu Sans did not register");
    let (w, h) = (200u32, 60u32);
    let mut buf = vec![0u8; (3 * w * h) as usize];
    {
        let root = BitMapBackend::with_buffer(&mut buf, (w, h)).into_drawing_area();
        root.fill(&WHITE).unwrap();
        root.draw_text("Hg 123", &(FONT, 30).into_font().color(&BLACK), (10, 10))
            .unwrap();
        root.present().unwrap();
    }
    let dark = ink(&buf, w, 0..h);
    // "Hg 123" at 30 px covers a few hundred pixels; zero means no glyphs were drawn.
    assert!(dark > 150, "only {dark} dark pixels: text did not render");
}

fn render_line_plot(title: &str) -> Vec<u8> {
    let (w, h) = DEFAULT_SIZE;
    let pts: Vec<(f64, f64)> = (0..50)
        .map(|i| (i as f64, (i as f64 * 0.2).sin()))
        .collect();
    let series = [Series {
        name: "sin",
        points: &pts,
    }];
    let mut buf = vec![0u8; (3 * w * h) as usize];
    {
        let root = BitMapBackend::with_buffer(&mut buf, (w, h)).into_drawing_area();
        draw_line_plot(
            &root,
            &LinePlot {
                title,
                x_label: "time [s]",
                y_label: "z [m]",
                series: &series,
                ..LinePlot::default()
            },
        )
        .unwrap();
        root.present().unwrap();
    }
    buf
}

#[test]
fn title_text_lands_in_the_caption_band() {
    let with = render_line_plot("Vertical velocity of the payload");
    let without = render_line_plot("");
    let w = DEFAULT_SIZE.0;
    let band = 0..44;
    assert_eq!(ink(&without, w, band.clone()), 0, "caption band not blank");
    assert!(ink(&with, w, band) > 500, "title did not render");
}

#[test]
fn line_plot_writes_a_png_of_the_default_size() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("z.png");
    let a: Vec<(f64, f64)> = (0..200)
        .map(|i| (i as f64 * 0.05, 1000.0 - 5.0 * i as f64))
        .collect();
    let b: Vec<(f64, f64)> = (0..200)
        .map(|i| (i as f64 * 0.05, 900.0 - 4.0 * i as f64))
        .collect();
    line_plot(
        &path,
        "Altitude",
        "t [s]",
        "z [m]",
        &[
            Series {
                name: "9DOF",
                points: &a,
            },
            Series {
                name: "5DOF",
                points: &b,
            },
        ],
    )
    .unwrap();
    let bytes = std::fs::read(&path).unwrap();
    assert_eq!(png_size(&bytes), DEFAULT_SIZE);
    assert!(
        bytes.len() > 5_000,
        "PNG suspiciously small: {}",
        bytes.len()
    );
}

#[test]
fn constant_nan_and_empty_series_still_plot() {
    let dir = tempfile::tempdir().unwrap();
    let constant: Vec<(f64, f64)> = (0..10).map(|i| (i as f64, 3.0)).collect();
    let mut gappy: Vec<(f64, f64)> = (0..10).map(|i| (i as f64, i as f64)).collect();
    gappy[4].1 = f64::NAN;
    gappy[7].0 = f64::INFINITY;
    for (name, pts) in [
        ("constant", &constant[..]),
        ("gappy", &gappy[..]),
        ("empty", &[][..]),
    ] {
        let path = dir.path().join(format!("{name}.png"));
        line_plot(&path, name, "x", "y", &[Series { name, points: pts }])
            .unwrap_or_else(|e| panic!("{name}: {e}"));
        assert_eq!(png_size(&std::fs::read(&path).unwrap()), DEFAULT_SIZE);
    }
}

#[test]
fn auto_range_cases() {
    assert_eq!(auto_range([]), (0.0, 1.0));
    assert_eq!(auto_range([f64::NAN, f64::INFINITY]), (0.0, 1.0));
    assert_eq!(auto_range([0.0, 0.0]), (-1.0, 1.0));
    let (lo, hi) = auto_range([10.0, 10.0]);
    assert!(lo < 10.0 && hi > 10.0);
    let (lo, hi) = auto_range([0.0, f64::NAN, 10.0]);
    assert_eq!((lo, hi), (-0.5, 10.5));
}

/// Regression (euler_parachute.png of the default drop): round-off about zero gave an axis
/// 1e-15 wide whose ticks all read "0.0" / "-0.0"; round-off about a value is that value.
#[test]
fn round_off_gets_a_readable_axis() {
    assert_eq!(auto_range([1e-15, -2e-15, 0.0]), (-1.0, 1.0));
    let (lo, hi) = auto_range([9.35, 9.35 + 1e-13, 9.35 - 1e-13]);
    assert!(
        (lo - 0.95 * 9.35).abs() < 1e-9 && (hi - 1.05 * 9.35).abs() < 1e-9,
        "{lo} {hi}"
    );
    // A small but real variation keeps its own range.
    let (lo, hi) = auto_range([0.0, 1e-6]);
    assert!(lo < 0.0 && hi > 1e-6 && hi - lo < 2e-6, "{lo} {hi}");
}

#[test]
fn scatter_plot_with_ellipse_polyline_and_target() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("dispersion.png");
    // Deterministic pseudo-random landing points.
    let mut s = 12345u64;
    let mut next = || {
        s = s
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (s >> 11) as f64 / (1u64 << 53) as f64 - 0.5
    };
    let landings: Vec<(f64, f64)> = (0..300).map(|_| (40.0 * next(), 15.0 * next())).collect();
    let track: Vec<(f64, f64)> = (0..50).map(|i| (-200.0 + 4.0 * i as f64, 0.0)).collect();
    scatter_plot(
        &path,
        &ScatterPlot {
            title: "Landing dispersion",
            x_label: "east [m]",
            y_label: "north [m]",
            points: &[Series {
                name: "landings",
                points: &landings,
            }],
            ellipses: &[Ellipse {
                label: "2σ",
                center: (0.0, 0.0),
                semi_axes: (25.0, 10.0),
                angle_rad: 0.3,
            }],
            polylines: &[Series {
                name: "nominal track",
                points: &track,
            }],
            target: Some((5.0, -2.0)),
            ..ScatterPlot::default()
        },
    )
    .unwrap();
    assert_eq!(png_size(&std::fs::read(&path).unwrap()), DEFAULT_SIZE);
}

#[test]
fn ellipse_outline_is_closed_and_rotated() {
    let e = Ellipse {
        label: "",
        center: (1.0, 2.0),
        semi_axes: (3.0, 1.0),
        angle_rad: std::f64::consts::FRAC_PI_2,
    };
    let o = e.outline(4);
    assert_eq!(o.len(), 5);
    // First semi-axis rotated onto +y.
    assert!((o[0].0 - 1.0).abs() < 1e-12 && (o[0].1 - 5.0).abs() < 1e-12);
    assert!((o[4].0 - o[0].0).abs() < 1e-12 && (o[4].1 - o[0].1).abs() < 1e-12);
}

/// Writes sample plots to `$PARADYN_PLOT_SAMPLES` for looking at by eye (`cargo xtask samples`).
#[test]
#[ignore = "writes files for review by other readers: cargo xtask samples"]
fn sample_plots_for_review() {
    let dir = std::path::PathBuf::from(
        std::env::var_os("PARADYN_PLOT_SAMPLES")
            .expect("set PARADYN_PLOT_SAMPLES to the output folder"),
    );
    std::fs::create_dir_all(&dir).unwrap();
    let a: Vec<(f64, f64)> = (0..400)
        .map(|i| {
            let t = i as f64 * 0.05;
            (
                t,
                -60.0 * (1.0 - (-t / 2.0).exp()) + 3.0 * (3.0 * t).sin() * (-t / 5.0).exp(),
            )
        })
        .collect();
    let mut b: Vec<(f64, f64)> = a.iter().map(|&(t, v)| (t, v * 0.9 - 2.0)).collect();
    b[120].1 = f64::NAN;
    line_plot(
        dir.join("line.png"),
        "Vertical velocity",
        "time [s]",
        "w [m/s]",
        &[
            Series {
                name: "9DOF",
                points: &a,
            },
            Series {
                name: "5DOF (NaN at t=6 s)",
                points: &b,
            },
        ],
    )
    .unwrap();
    let landings: Vec<(f64, f64)> = (0..200)
        .map(|i| {
            let t = i as f64 * 2.399;
            let r = (i as f64 / 200.0).sqrt() * 30.0;
            (r * t.cos() + 10.0, 0.4 * r * t.sin() - 5.0)
        })
        .collect();
    scatter_plot(
        dir.join("scatter.png"),
        &ScatterPlot {
            title: "Landing dispersion",
            x_label: "east [m]",
            y_label: "north [m]",
            points: &[Series {
                name: "landings",
                points: &landings,
            }],
            ellipses: &[Ellipse {
                label: "2σ ellipse",
                center: (10.0, -5.0),
                semi_axes: (28.0, 11.0),
                angle_rad: 0.0,
            }],
            polylines: &[],
            target: Some((0.0, 0.0)),
            ..ScatterPlot::default()
        },
    )
    .unwrap();
}

/// A zero-uncertainty dispersion: every landing at one point, CEP circles of radius 0. The
/// axes still get distinct tick labels (a sensible minimum span), with no "-0".
#[test]
fn a_degenerate_scatter_gets_distinct_ticks() {
    let pts = [(12.5, -3.25); 16];
    let series = [Series {
        name: "landing points",
        points: &pts,
    }];
    let cep = [Ellipse {
        label: "CEP50 0 m",
        center: (12.5, -3.25),
        semi_axes: (0.0, 0.0),
        angle_rad: 0.0,
    }];
    let (x, y) = scatter_plot_ticks(&ScatterPlot {
        points: &series,
        ellipses: &cep,
        target: Some((12.5, -3.25)),
        ..ScatterPlot::default()
    });
    for t in [&x, &y] {
        let distinct: std::collections::BTreeSet<&String> = t.iter().collect();
        assert!(t.len() >= 3 && distinct.len() == t.len(), "{x:?} {y:?}");
    }
}

/// Error bars widen the range to their ends, and the tick reader sees both axes.
#[test]
fn error_bars_count_in_the_range() {
    let pts = [(0.0, 1.0), (10.0, 1.0), (20.0, 1.0)];
    let errs: [&[f64]; 1] = [&[0.5, 0.5, 0.5]];
    let plot = LinePlot {
        series: &[Series {
            name: "cd",
            points: &pts,
        }],
        y_errors: &errs,
        ..LinePlot::default()
    };
    let (_, y) = line_plot_ticks(&plot);
    let v: Vec<f64> = y.iter().map(|s| s.parse().unwrap()).collect();
    let (lo, hi) = (v[0].min(v[v.len() - 1]), v[0].max(v[v.len() - 1]));
    assert!(lo <= 0.5 && hi >= 1.5, "{y:?}");
    let path = std::env::temp_dir().join(format!("paradyn-errbar-{}.png", std::process::id()));
    line_plot_with(&path, &plot).unwrap();
    assert!(std::fs::metadata(&path).unwrap().len() > 1000);
    let _ = std::fs::remove_file(&path);
    assert_eq!(tick_label(-1e-17, 2.0), "0");
    assert_eq!(tick_label(0.5, 1.0), "0.5");
    assert_eq!(tick_label(150.0, 300.0), "150");
    assert_eq!(tick_label(0.25, 1.0), "0.25");
}
