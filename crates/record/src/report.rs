//! `report.html`: a one-page report of a run for the planning desk, opened in any browser
//! with no server and no network (the plots are the run's PNG files beside it, linked
//! relatively; no external script, style or font).
//!
//! It is written as XHTML-compatible HTML5 (every element closed, attributes quoted, text
//! escaped), so an XML parser reads it as well as a browser. Sections: the key figures
//! (`summary.json`'s scalar entries, keys as written, which carry their units), the plots, and
//! the inputs (the resolved `config.toml`). A small inline script counts the plots the
//! browser decoded and writes `data-plots-loaded`, `data-plots-failed` and `data-errors`
//! (script and resource errors, counted from the top of the page) on `<body>`: the
//! headless-browser test reads them.

use std::fmt::Write as _;
use std::path::Path;

use crate::Result;

fn esc(s: &str) -> String {
    crate::vtk::xml_escape(s)
}

/// A summary value as table text: numbers with up to 6 significant digits, arrays joined.
fn cell(v: &serde_json::Value) -> String {
    match v {
        serde_json::Value::Null => "-".into(),
        serde_json::Value::Number(n) => match n.as_f64() {
            Some(x) if n.is_f64() => {
                if x != 0.0 && (x.abs() >= 1e6 || x.abs() < 1e-3) {
                    format!("{x:.4e}")
                } else {
                    let s = format!("{x:.6}");
                    let s = s.trim_end_matches('0').trim_end_matches('.');
                    s.to_string()
                }
            }
            _ => n.to_string(),
        },
        serde_json::Value::Array(a) => {
            let parts: Vec<String> = a.iter().map(cell).collect();
            format!("[{}]", parts.join(", "))
        }
        serde_json::Value::String(s) => s.clone(),
        other => other.to_string(),
    }
}

/// The report of a run of `command` titled `title`: `summary` (its object entries; nested
/// objects are shown as JSON), the PNG files `plots` (names relative to the report) and the
/// resolved configuration `config_toml`.
pub fn html(
    title: &str,
    command: &str,
    summary: &serde_json::Value,
    plots: &[String],
    config_toml: &str,
) -> String {
    let mut s = String::new();
    let _ = write!(
        s,
        "<!DOCTYPE html>\n<html xmlns=\"http://www.w3.org/1999/xhtml\" lang=\"en\">\n<head>\n\
         <meta charset=\"utf-8\" />\n<title>{}</title>\n\
         <script>\n//<![CDATA[\nwindow.paradynErrors = 0;\n\
         window.addEventListener('error', function () {{ window.paradynErrors++; }}, true);\n\
         //]]>\n</script>\n<style>\n\
         body {{ font-family: sans-serif; margin: 2em; color: #222; }}\n\
         table {{ border-collapse: collapse; }}\n\
         td, th {{ border: 1px solid #bbb; padding: 0.2em 0.6em; text-align: left; }}\n\
         td.v {{ font-family: monospace; }}\n\
         figure {{ display: inline-block; margin: 0.5em; }}\n\
         img {{ max-width: 640px; border: 1px solid #ddd; }}\n\
         pre {{ background: #f4f4f4; padding: 1em; font-size: 0.85em; }}\n\
         </style>\n</head>\n",
        esc(title)
    );
    let _ = write!(
        s,
        "<body data-command=\"{}\" data-plots=\"{}\">\n<h1>{}</h1>\n",
        esc(command),
        plots.len(),
        esc(title)
    );
    s.push_str(
        "<h2>Key figures</h2>\n<table id=\"summary\">\n<tr><th>key</th><th>value</th></tr>\n",
    );
    if let Some(obj) = summary.as_object() {
        for (k, v) in obj {
            let _ = writeln!(
                s,
                "<tr><td>{}</td><td class=\"v\">{}</td></tr>",
                esc(k),
                esc(&cell(v))
            );
        }
    }
    s.push_str("</table>\n<h2>Plots</h2>\n<div id=\"plots\">\n");
    for p in plots {
        let _ = writeln!(
            s,
            "<figure><img class=\"plot\" src=\"{0}\" alt=\"{0}\" /><figcaption>{0}</figcaption></figure>",
            esc(p)
        );
    }
    if plots.is_empty() {
        s.push_str(
            "<p>No plots (<code>output.plots = false</code>, or none for this command).</p>\n",
        );
    }
    let _ = write!(
        s,
        "</div>\n<h2>Inputs (config.toml)</h2>\n<pre id=\"config\">{}</pre>\n",
        esc(config_toml)
    );
    // Counts the plots once each has loaded or failed.
    s.push_str(
        "<script>\n//<![CDATA[\n(function () {\n\
         var imgs = document.querySelectorAll('img.plot'), ok = 0, bad = 0;\n\
         function done() { document.body.setAttribute('data-plots-loaded', String(ok));\n\
           document.body.setAttribute('data-plots-failed', String(bad));\n\
           document.body.setAttribute('data-errors', String(window.paradynErrors)); }\n\
         imgs.forEach(function (im) {\n\
           function check() { if (im.complete) { if (im.naturalWidth > 0) { ok++; } else { bad++; } done(); } }\n\
           if (im.complete) { check(); } else { im.addEventListener('load', check); im.addEventListener('error', check); }\n\
         });\n done();\n})();\n//]]>\n</script>\n</body>\n</html>\n",
    );
    s
}

/// Write [`html`] for the run in `dir` as `dir/report.html` (atomically), with every PNG
/// file of `dir` as a plot (sorted by name).
pub fn write(
    dir: &Path,
    title: &str,
    command: &str,
    summary: &serde_json::Value,
    config_toml: &str,
) -> Result<()> {
    let mut plots: Vec<String> = std::fs::read_dir(dir)
        .map_err(crate::Error::io(dir))?
        .filter_map(|e| e.ok())
        .map(|e| e.file_name().to_string_lossy().into_owned())
        .filter(|n| n.ends_with(".png"))
        .collect();
    plots.sort();
    let text = html(title, command, summary, &plots, config_toml);
    crate::rundir::write_atomic(&dir.join("report.html"), text.as_bytes())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_report_is_well_formed_and_escapes_its_text() {
        let summary = serde_json::json!({
            "landing_time_s": 100.81690626680212,
            "landing_position_m": [1.5e-12, 2.0],
            "note": "a < b & c",
            "steps": 1010,
            "absent": null,
        });
        let text = html(
            "drop <1>",
            "drop",
            &summary,
            &["altitude.png".into()],
            "a = \"<x>\"\n",
        );
        let opt = roxmltree::ParsingOptions {
            allow_dtd: true,
            ..Default::default()
        };
        let doc = roxmltree::Document::parse_with_options(&text, opt).unwrap();
        let rows: Vec<Vec<String>> = doc
            .descendants()
            .filter(|n| n.has_tag_name("tr"))
            .skip(1)
            .map(|r| {
                r.children()
                    .filter(|c| c.is_element())
                    .map(|c| c.text().unwrap_or("").to_string())
                    .collect()
            })
            .collect();
        let get = |k: &str| rows.iter().find(|r| r[0] == k).unwrap()[1].clone();
        assert_eq!(get("landing_time_s"), "100.816906");
        assert_eq!(get("landing_position_m"), "[1.5000e-12, 2]");
        assert_eq!(get("note"), "a < b & c");
        assert_eq!(get("steps"), "1010");
        assert_eq!(get("absent"), "-");
        let img = doc.descendants().find(|n| n.has_tag_name("img")).unwrap();
        assert_eq!(img.attribute("src"), Some("altitude.png"));
        let pre = doc.descendants().find(|n| n.has_tag_name("pre")).unwrap();
        assert_eq!(pre.text(), Some("a = \"<x>\"\n"));
        let title = doc.descendants().find(|n| n.has_tag_name("title")).unwrap();
        assert_eq!(title.text(), Some("drop <1>"));
    }
}
