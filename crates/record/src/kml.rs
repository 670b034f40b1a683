//! KML 2.2 (OGC 12-007r2) for Google Earth and other globe viewers, from a GeoJSON
//! FeatureCollection (RFC 7946) such as `dispersion`'s `landings.geojson`: one `Placemark` per
//! feature, named by its `kind` property (with `index` or `sigma` when present), every
//! property kept as `ExtendedData`.
//!
//! Geometries: `Point`, `LineString` and `Polygon` (outer ring, then holes). Positions are
//! `[lon, lat]` or `[lon, lat, height]` in degrees and metres, written as KML's
//! `lon,lat[,height]` tuples with the shortest round-trip float text. A geometry with a height
//! is written with `altitudeMode` `absolute`, otherwise it is clamped to the ground.
//! Features of kind `ellipse` are drawn as outlines (no fill), `target` and `mean` with their
//! own icon colours.
//!
//! Written by hand: KML is a small XML vocabulary and the crates that write it pull in an XML
//! writer and a geometry model for what is here a loop over a JSON value.

use serde_json::Value;
use std::fmt::Write as _;
use std::path::Path;

use crate::{Error, Result};

use crate::vtk::xml_escape as escape;

/// A JSON value as plain text (strings without their quotes).
fn text(v: &Value) -> String {
    match v {
        Value::String(s) => s.clone(),
        v => v.to_string(),
    }
}

/// `lon,lat[,h]` of a position, and whether it has a height.
fn tuple(p: &Value) -> Result<(String, bool)> {
    let a = p
        .as_array()
        .filter(|a| a.len() == 2 || a.len() == 3)
        .ok_or_else(|| {
            Error::InvalidInput(format!(
                "KML: a position must be [lon, lat] or [lon, lat, height], not {p}"
            ))
        })?;
    let mut s = String::new();
    for (i, x) in a.iter().enumerate() {
        let x = x
            .as_f64()
            .filter(|x| x.is_finite())
            .ok_or_else(|| Error::InvalidInput(format!("KML: non-numeric coordinate in {p}")))?;
        if i > 0 {
            s.push(',');
        }
        let _ = write!(s, "{x:?}");
    }
    Ok((s, a.len() == 3))
}

/// The `<coordinates>` of a list of positions, and whether any has a height.
fn coordinates(ps: &Value) -> Result<(String, bool)> {
    let a = ps.as_array().ok_or_else(|| {
        Error::InvalidInput(format!("KML: expected a list of positions, not {ps}"))
    })?;
    let mut s = String::new();
    let mut h = false;
    for p in a {
        let (t, has) = tuple(p)?;
        if !s.is_empty() {
            s.push(' ');
        }
        s.push_str(&t);
        h |= has;
    }
    Ok((s, h))
}

fn altitude_mode(h: bool) -> &'static str {
    if h {
        "<altitudeMode>absolute</altitudeMode>"
    } else {
        "<altitudeMode>clampToGround</altitudeMode>"
    }
}

fn geometry(g: &Value) -> Result<String> {
    let kind = g["type"].as_str().unwrap_or("");
    let c = &g["coordinates"];
    Ok(match kind {
        "Point" => {
            let (t, h) = tuple(c)?;
            format!(
                "<Point>{}<coordinates>{t}</coordinates></Point>",
                altitude_mode(h)
            )
        }
        "LineString" => {
            let (t, h) = coordinates(c)?;
            format!(
                "<LineString>{}<coordinates>{t}</coordinates></LineString>",
                altitude_mode(h)
            )
        }
        "Polygon" => {
            let rings = c
                .as_array()
                .filter(|r| !r.is_empty())
                .ok_or_else(|| Error::InvalidInput("KML: a polygon needs a ring".into()))?;
            let mut any_h = false;
            let mut body = String::new();
            for (i, r) in rings.iter().enumerate() {
                let (t, h) = coordinates(r)?;
                any_h |= h;
                let tag = if i == 0 {
                    "outerBoundaryIs"
                } else {
                    "innerBoundaryIs"
                };
                let _ = write!(
                    body,
                    "<{tag}><LinearRing><coordinates>{t}</coordinates></LinearRing></{tag}>"
                );
            }
            format!("<Polygon>{}{body}</Polygon>", altitude_mode(any_h))
        }
        other => {
            return Err(Error::InvalidInput(format!(
                "KML: geometry type {other:?} is not written (Point, LineString, Polygon)"
            )))
        }
    })
}

const STYLES: &str = "<Style id=\"ellipse\"><LineStyle><color>ff0000ff</color><width>2</width></LineStyle><PolyStyle><fill>0</fill></PolyStyle></Style>\
<Style id=\"target\"><IconStyle><color>ff00ff00</color><scale>1.3</scale></IconStyle></Style>\
<Style id=\"mean\"><IconStyle><color>ffff0000</color></IconStyle></Style>\
<Style id=\"landing\"><IconStyle><color>ff00ffff</color><scale>0.6</scale></IconStyle></Style>\
<Style id=\"path\"><LineStyle><color>ffff00ff</color><width>3</width></LineStyle></Style>\n";

/// The KML document of a GeoJSON FeatureCollection, named `name`.
pub fn from_geojson(name: &str, fc: &Value) -> Result<String> {
    let features = fc["features"].as_array().ok_or_else(|| {
        Error::InvalidInput("KML: expected a GeoJSON FeatureCollection with `features`".into())
    })?;
    let mut s = String::from(
        "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n<kml xmlns=\"http://www.opengis.net/kml/2.2\">\n<Document>\n",
    );
    let _ = writeln!(s, "<name>{}</name>", escape(name));
    s.push_str(STYLES);
    for f in features {
        let props = f["properties"].as_object();
        let kind = props
            .and_then(|p| p.get("kind"))
            .map(text)
            .unwrap_or_else(|| "feature".into());
        let label = match props {
            Some(p) if p.contains_key("index") => format!("{kind} {}", text(&p["index"])),
            Some(p) if p.contains_key("sigma") => format!("{} sigma {kind}", text(&p["sigma"])),
            _ => kind.clone(),
        };
        s.push_str("<Placemark>");
        let _ = write!(s, "<name>{}</name>", escape(&label));
        if matches!(
            kind.as_str(),
            "ellipse" | "target" | "mean" | "landing" | "path"
        ) {
            let _ = write!(s, "<styleUrl>#{kind}</styleUrl>");
        }
        if let Some(p) = props {
            s.push_str("<ExtendedData>");
            for (k, v) in p {
                let _ = write!(
                    s,
                    "<Data name=\"{}\"><value>{}</value></Data>",
                    escape(k),
                    escape(&text(v))
                );
            }
            s.push_str("</ExtendedData>");
        }
        s.push_str(&geometry(&f["geometry"])?);
        s.push_str("</Placemark>\n");
    }
    s.push_str("</Document>\n</kml>\n");
    Ok(s)
}

/// Write [`from_geojson`] to `path` atomically (a partial file, then a rename).
pub fn write_geojson_as_kml(path: impl AsRef<Path>, name: &str, fc: &Value) -> Result<()> {
    let path = path.as_ref();
    let text = from_geojson(name, fc).map_err(|e| match e {
        Error::InvalidInput(m) => Error::InvalidInput(format!("{}: {m}", path.display())),
        e => e,
    })?;
    crate::rundir::write_atomic(path, text.as_bytes())
}

#[cfg(test)]
mod tests {
    use super::*;
    use serde_json::json;

    fn sample() -> Value {
        json!({"type": "FeatureCollection", "features": [
            {"type": "Feature", "geometry": {"type": "Point", "coordinates": [7.25, 45.5]},
             "properties": {"kind": "landing", "index": 3, "landing_time_s": 101.5}},
            {"type": "Feature", "geometry": {"type": "Point", "coordinates": [7.0, 45.0]},
             "properties": {"kind": "target", "note": "a < b & \"c\""}},
            {"type": "Feature", "geometry": {"type": "Polygon", "coordinates":
                [[[7.0, 45.0], [7.1, 45.0], [7.1, 45.1], [7.0, 45.0]]]},
             "properties": {"kind": "ellipse", "sigma": 2.0}},
            {"type": "Feature", "geometry": {"type": "LineString", "coordinates":
                [[7.0, 45.0, 1000.0], [7.0, 45.001, 0.0]]},
             "properties": {"kind": "path"}},
        ]})
    }

    #[test]
    fn kml_parses_and_holds_every_feature_in_lon_lat_order() {
        let k = from_geojson("landings <test>", &sample()).unwrap();
        let doc = roxmltree::Document::parse(&k).unwrap();
        let ns = "http://www.opengis.net/kml/2.2";
        assert_eq!(doc.root_element().tag_name().namespace(), Some(ns));
        let marks: Vec<_> = doc
            .descendants()
            .filter(|n| n.has_tag_name((ns, "Placemark")))
            .collect();
        assert_eq!(marks.len(), 4);
        let name = |n: &roxmltree::Node| {
            n.children()
                .find(|c| c.has_tag_name((ns, "name")))
                .and_then(|c| c.text())
                .unwrap()
                .to_string()
        };
        let names: Vec<String> = marks.iter().map(name).collect();
        assert_eq!(names, ["landing 3", "target", "2.0 sigma ellipse", "path"]);
        let coords: Vec<&str> = doc
            .descendants()
            .filter(|n| n.has_tag_name((ns, "coordinates")))
            .filter_map(|n| n.text())
            .collect();
        assert_eq!(coords[0], "7.25,45.5");
        assert_eq!(coords[2], "7.0,45.0 7.1,45.0 7.1,45.1 7.0,45.0");
        assert_eq!(coords[3], "7.0,45.0,1000.0 7.0,45.001,0.0");
        // The escaped property comes back as written; the path is absolute, points clamped.
        let data: Vec<&str> = doc
            .descendants()
            .filter(|n| n.has_tag_name((ns, "value")))
            .filter_map(|n| n.text())
            .collect();
        assert!(data.contains(&"a < b & \"c\""), "{data:?}");
        let modes: Vec<&str> = doc
            .descendants()
            .filter(|n| n.has_tag_name((ns, "altitudeMode")))
            .filter_map(|n| n.text())
            .collect();
        assert_eq!(
            modes,
            [
                "clampToGround",
                "clampToGround",
                "clampToGround",
                "absolute"
            ]
        );
        let title = doc
            .descendants()
            .find(|n| n.has_tag_name((ns, "Document")))
            .map(|d| name(&d))
            .unwrap();
        assert_eq!(title, "landings <test>");
    }

    #[test]
    fn bad_geometry_is_refused_with_a_reason() {
        let bad = json!({"features": [{"geometry": {"type": "Point", "coordinates": [1.0]}}]});
        let e = from_geojson("x", &bad).unwrap_err().to_string();
        assert!(e.contains("position"), "{e}");
        let bad = json!({"features": [{"geometry": {"type": "MultiPoint", "coordinates": []}}]});
        let e = from_geojson("x", &bad).unwrap_err().to_string();
        assert!(e.contains("MultiPoint"), "{e}");
        assert!(from_geojson("x", &json!({})).is_err());
    }
}
