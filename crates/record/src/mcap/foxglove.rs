//! Foxglove well-known message types, as JSON Schema text and serde structs.
//!
//! Foxglove recognises these by the schema *name* (`foxglove.FrameTransform`, ...) and reads
//! the JSON fields by the names below, so the field names and nesting follow Foxglove's
//! published schemas exactly. Only the parts paradyn writes are spelled out; the
//! `SceneEntity` primitive lists we do not use are still written (as empty arrays) because
//! Foxglove's 3D panel expects every list to be present in a JSON message.

use serde::{Deserialize, Serialize};

/// A schema that a channel can be registered with: its MCAP schema name and JSON Schema text.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct SchemaDef {
    /// MCAP schema name, e.g. `foxglove.Log`.
    pub name: &'static str,
    /// JSON Schema document (encoding `jsonschema`).
    pub json_schema: &'static str,
}

/// Foxglove timestamp: seconds and nanoseconds since the start of the run (paradyn's time
/// origin), `nsec < 1e9`.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, PartialOrd, Ord, Serialize, Deserialize)]
pub struct Time {
    pub sec: u32,
    pub nsec: u32,
}

impl Time {
    /// From nanoseconds. Saturates at `u32::MAX` seconds (about 136 years).
    pub fn from_ns(ns: u64) -> Self {
        let sec = (ns / 1_000_000_000).min(u64::from(u32::MAX)) as u32;
        Time {
            sec,
            nsec: (ns % 1_000_000_000) as u32,
        }
    }

    /// From seconds (rounded to the nearest nanosecond; negative or NaN gives zero).
    pub fn from_secs(t: f64) -> Self {
        Self::from_ns(super::ns_from_secs(t))
    }

    /// Nanoseconds since the origin.
    pub fn as_ns(self) -> u64 {
        u64::from(self.sec) * 1_000_000_000 + u64::from(self.nsec)
    }
}

/// `foxglove.Vector3`.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Vector3 {
    pub x: f64,
    pub y: f64,
    pub z: f64,
}

/// `foxglove.Quaternion` (x, y, z vector part, w scalar part).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Quaternion {
    pub x: f64,
    pub y: f64,
    pub z: f64,
    pub w: f64,
}

impl Default for Quaternion {
    /// The identity rotation.
    fn default() -> Self {
        Quaternion {
            x: 0.0,
            y: 0.0,
            z: 0.0,
            w: 1.0,
        }
    }
}

/// `foxglove.Color`, components in [0, 1].
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Color {
    pub r: f64,
    pub g: f64,
    pub b: f64,
    pub a: f64,
}

impl Default for Color {
    /// Opaque light grey.
    fn default() -> Self {
        Color {
            r: 0.8,
            g: 0.8,
            b: 0.8,
            a: 1.0,
        }
    }
}

/// `foxglove.Pose`.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Pose {
    pub position: Vector3,
    pub orientation: Quaternion,
}

/// `foxglove.FrameTransform` (topic `/tf`): pose of `child_frame_id` in `parent_frame_id`.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct FrameTransform {
    pub timestamp: Time,
    pub parent_frame_id: String,
    pub child_frame_id: String,
    pub translation: Vector3,
    pub rotation: Quaternion,
}

/// `foxglove.LogLevel`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash)]
#[repr(u8)]
pub enum LogLevel {
    Unknown = 0,
    Debug = 1,
    Info = 2,
    Warning = 3,
    Error = 4,
    Fatal = 5,
}

impl Serialize for LogLevel {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        s.serialize_u8(*self as u8)
    }
}

impl<'de> Deserialize<'de> for LogLevel {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        Ok(match u8::deserialize(d)? {
            1 => LogLevel::Debug,
            2 => LogLevel::Info,
            3 => LogLevel::Warning,
            4 => LogLevel::Error,
            5 => LogLevel::Fatal,
            _ => LogLevel::Unknown,
        })
    }
}

/// `foxglove.Log` (topic `/log`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Log {
    pub timestamp: Time,
    pub level: LogLevel,
    pub message: String,
    /// Process or component name (e.g. `sim`).
    pub name: String,
    pub file: String,
    pub line: u32,
}

impl Log {
    /// A log message with `name`, without file/line.
    pub fn new(timestamp: Time, level: LogLevel, name: &str, message: impl Into<String>) -> Self {
        Log {
            timestamp,
            level,
            message: message.into(),
            name: name.to_string(),
            file: String::new(),
            line: 0,
        }
    }
}

/// `foxglove.TriangleListPrimitive`: `points` taken three at a time, or indexed by
/// `indices` (three per triangle) when that is non-empty.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct TriangleListPrimitive {
    pub pose: Pose,
    pub points: Vec<Vector3>,
    /// Solid colour, used when `colors` is empty.
    pub color: Color,
    /// Per-vertex colours (same length as `points`), or empty.
    pub colors: Vec<Color>,
    pub indices: Vec<u32>,
}

/// `foxglove.LineType`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[repr(u8)]
pub enum LineType {
    LineStrip = 0,
    LineLoop = 1,
    /// Pairs of points are separate segments (suspension lines, cables).
    LineList = 2,
}

impl Serialize for LineType {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        s.serialize_u8(*self as u8)
    }
}

impl<'de> Deserialize<'de> for LineType {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        match u8::deserialize(d)? {
            0 => Ok(LineType::LineStrip),
            1 => Ok(LineType::LineLoop),
            2 => Ok(LineType::LineList),
            n => Err(serde::de::Error::custom(format!("bad LineType {n}"))),
        }
    }
}

/// `foxglove.LinePrimitive`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct LinePrimitive {
    #[serde(rename = "type")]
    pub line_type: LineType,
    pub pose: Pose,
    /// Width in metres (or pixels when `scale_invariant`).
    pub thickness: f64,
    pub scale_invariant: bool,
    pub points: Vec<Vector3>,
    pub color: Color,
    pub colors: Vec<Color>,
    pub indices: Vec<u32>,
}

/// `foxglove.KeyValuePair`.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct KeyValuePair {
    pub key: String,
    pub value: String,
}

/// `foxglove.Duration`.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct Duration {
    pub sec: i32,
    pub nsec: u32,
}

/// `foxglove.SceneEntity`, restricted to triangle and line primitives. The other primitive
/// lists are always written empty (see the module note).
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct SceneEntity {
    pub timestamp: Time,
    pub frame_id: String,
    /// An entity replaces any earlier entity on the same topic with the same id.
    pub id: String,
    /// Zero: stays until replaced or deleted.
    pub lifetime: Duration,
    pub frame_locked: bool,
    pub metadata: Vec<KeyValuePair>,
    pub triangles: Vec<TriangleListPrimitive>,
    pub lines: Vec<LinePrimitive>,
    #[serde(default)]
    pub arrows: Vec<serde_json::Value>,
    #[serde(default)]
    pub cubes: Vec<serde_json::Value>,
    #[serde(default)]
    pub spheres: Vec<serde_json::Value>,
    #[serde(default)]
    pub cylinders: Vec<serde_json::Value>,
    #[serde(default)]
    pub texts: Vec<serde_json::Value>,
    #[serde(default)]
    pub models: Vec<serde_json::Value>,
}

/// `foxglove.SceneEntityDeletion`.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct SceneEntityDeletion {
    pub timestamp: Time,
    /// 0: delete the entity with `id`; 1: delete all entities on the topic.
    #[serde(rename = "type")]
    pub deletion_type: u8,
    pub id: String,
}

/// `foxglove.SceneUpdate` (e.g. topic `/canopy`).
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct SceneUpdate {
    pub deletions: Vec<SceneEntityDeletion>,
    pub entities: Vec<SceneEntity>,
}

/// `foxglove.LocationFix` (topic `/gps`): a WGS84 position.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct LocationFix {
    pub timestamp: Time,
    pub frame_id: String,
    /// Latitude, deg.
    pub latitude: f64,
    /// Longitude, deg.
    pub longitude: f64,
    /// Height above the WGS84 ellipsoid, m.
    pub altitude: f64,
    /// Row-major 3x3 covariance (east, north, up), m^2.
    pub position_covariance: [f64; 9],
    /// 0 unknown, 1 approximated, 2 diagonal known, 3 known.
    pub position_covariance_type: u8,
}

/// `foxglove.CubePrimitive` (in [`SceneEntity::cubes`]).
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct CubePrimitive {
    pub pose: Pose,
    pub size: Vector3,
    pub color: Color,
}

macro_rules! time_schema {
    ($desc:literal) => {
        concat!(
            r#"{"type":"object","title":"time","description":""#,
            $desc,
            r#"","properties":{"sec":{"type":"integer","minimum":0},"nsec":{"type":"integer","minimum":0,"maximum":999999999}}}"#
        )
    };
}

macro_rules! vector3_schema {
    () => {
        r#"{"title":"foxglove.Vector3","type":"object","properties":{"x":{"type":"number"},"y":{"type":"number"},"z":{"type":"number"}}}"#
    };
}

macro_rules! quaternion_schema {
    () => {
        r#"{"title":"foxglove.Quaternion","type":"object","properties":{"x":{"type":"number"},"y":{"type":"number"},"z":{"type":"number"},"w":{"type":"number"}}}"#
    };
}

macro_rules! color_schema {
    () => {
        r#"{"title":"foxglove.Color","type":"object","properties":{"r":{"type":"number"},"g":{"type":"number"},"b":{"type":"number"},"a":{"type":"number"}}}"#
    };
}

macro_rules! pose_schema {
    () => {
        concat!(
            r#"{"title":"foxglove.Pose","type":"object","properties":{"position":"#,
            vector3_schema!(),
            r#","orientation":"#,
            quaternion_schema!(),
            "}}"
        )
    };
}

/// `foxglove.FrameTransform`.
pub const FRAME_TRANSFORM: SchemaDef = SchemaDef {
    name: "foxglove.FrameTransform",
    json_schema: concat!(
        r#"{"title":"foxglove.FrameTransform","description":"A transform between two reference frames in 3D space","type":"object","properties":{"timestamp":"#,
        time_schema!("Timestamp of transform"),
        r#","parent_frame_id":{"type":"string","description":"Name of the parent frame"},"child_frame_id":{"type":"string","description":"Name of the child frame"},"translation":"#,
        vector3_schema!(),
        r#","rotation":"#,
        quaternion_schema!(),
        "}}"
    ),
};

/// `foxglove.LocationFix`.
pub const LOCATION_FIX: SchemaDef = SchemaDef {
    name: "foxglove.LocationFix",
    json_schema: concat!(
        r#"{"title":"foxglove.LocationFix","description":"A navigation satellite fix for any Global Navigation Satellite System","type":"object","properties":{"timestamp":"#,
        time_schema!("Timestamp of the message"),
        r#","frame_id":{"type":"string"},"latitude":{"type":"number","description":"Latitude in degrees"},"longitude":{"type":"number","description":"Longitude in degrees"},"altitude":{"type":"number","description":"Altitude in meters"},"position_covariance":{"type":"array","items":{"type":"number"},"minItems":9,"maxItems":9},"position_covariance_type":{"title":"foxglove.PositionCovarianceType","oneOf":[{"title":"UNKNOWN","const":0},{"title":"APPROXIMATED","const":1},{"title":"DIAGONAL_KNOWN","const":2},{"title":"KNOWN","const":3}]}}}"#
    ),
};

/// `foxglove.Log`.
pub const LOG: SchemaDef = SchemaDef {
    name: "foxglove.Log",
    json_schema: concat!(
        r#"{"title":"foxglove.Log","description":"A log message","type":"object","properties":{"timestamp":"#,
        time_schema!("Timestamp of log message"),
        r#","level":{"title":"foxglove.LogLevel","description":"Log level","oneOf":[{"title":"UNKNOWN","const":0},{"title":"DEBUG","const":1},{"title":"INFO","const":2},{"title":"WARNING","const":3},{"title":"ERROR","const":4},{"title":"FATAL","const":5}]},"message":{"type":"string"},"name":{"type":"string","description":"Process or node name"},"file":{"type":"string"},"line":{"type":"integer","minimum":0}}}"#
    ),
};

/// `foxglove.SceneUpdate`, with triangle-list and line primitives described in full and the
/// other primitive lists as arrays of objects.
pub const SCENE_UPDATE: SchemaDef = SchemaDef {
    name: "foxglove.SceneUpdate",
    json_schema: concat!(
        r#"{"title":"foxglove.SceneUpdate","description":"An update to the entities displayed in a 3D scene","type":"object","properties":{"deletions":{"type":"array","items":{"title":"foxglove.SceneEntityDeletion","type":"object","properties":{"timestamp":"#,
        time_schema!("Timestamp of the deletion"),
        r#","type":{"title":"foxglove.SceneEntityDeletionType","oneOf":[{"title":"MATCHING_ID","const":0},{"title":"ALL","const":1}]},"id":{"type":"string"}}}},"entities":{"type":"array","items":{"title":"foxglove.SceneEntity","type":"object","properties":{"timestamp":"#,
        time_schema!("Timestamp of the entity"),
        r#","frame_id":{"type":"string"},"id":{"type":"string"},"lifetime":{"type":"object","title":"duration","properties":{"sec":{"type":"integer"},"nsec":{"type":"integer","minimum":0,"maximum":999999999}}},"frame_locked":{"type":"boolean"},"metadata":{"type":"array","items":{"title":"foxglove.KeyValuePair","type":"object","properties":{"key":{"type":"string"},"value":{"type":"string"}}}},"triangles":{"type":"array","items":{"title":"foxglove.TriangleListPrimitive","type":"object","properties":{"pose":"#,
        pose_schema!(),
        r#","points":{"type":"array","items":"#,
        vector3_schema!(),
        r#"},"color":"#,
        color_schema!(),
        r#","colors":{"type":"array","items":"#,
        color_schema!(),
        r#"},"indices":{"type":"array","items":{"type":"integer","minimum":0}}}}},"lines":{"type":"array","items":{"title":"foxglove.LinePrimitive","type":"object","properties":{"type":{"title":"foxglove.LineType","oneOf":[{"title":"LINE_STRIP","const":0},{"title":"LINE_LOOP","const":1},{"title":"LINE_LIST","const":2}]},"pose":"#,
        pose_schema!(),
        r#","thickness":{"type":"number"},"scale_invariant":{"type":"boolean"},"points":{"type":"array","items":"#,
        vector3_schema!(),
        r#"},"color":"#,
        color_schema!(),
        r#","colors":{"type":"array","items":"#,
        color_schema!(),
        r#"},"indices":{"type":"array","items":{"type":"integer","minimum":0}}}}},"arrows":{"type":"array","items":{"type":"object"}},"cubes":{"type":"array","items":{"type":"object"}},"spheres":{"type":"array","items":{"type":"object"}},"cylinders":{"type":"array","items":{"type":"object"}},"texts":{"type":"array","items":{"type":"object"}},"models":{"type":"array","items":{"type":"object"}}}}}}}"#
    ),
};

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn schemas_are_valid_json_objects() {
        for def in [FRAME_TRANSFORM, LOG, SCENE_UPDATE, LOCATION_FIX] {
            let v: serde_json::Value = serde_json::from_str(def.json_schema)
                .unwrap_or_else(|e| panic!("{}: {e}", def.name));
            assert_eq!(v["type"], "object", "{}", def.name);
            assert_eq!(v["title"], def.name);
        }
    }

    #[test]
    fn frame_transform_fields_follow_foxglove() {
        let schema: serde_json::Value = serde_json::from_str(FRAME_TRANSFORM.json_schema).unwrap();
        let tf = FrameTransform {
            timestamp: Time::from_secs(1.5),
            parent_frame_id: "world".into(),
            child_frame_id: "payload".into(),
            translation: Vector3 {
                x: 1.0,
                y: 2.0,
                z: 3.0,
            },
            rotation: Quaternion::default(),
        };
        let v = serde_json::to_value(&tf).unwrap();
        // Every field we write is declared in the schema, with the same nesting.
        for key in v.as_object().unwrap().keys() {
            assert!(
                schema["properties"].get(key).is_some(),
                "{key} not in schema"
            );
        }
        assert_eq!(v["timestamp"]["sec"], 1);
        assert_eq!(v["timestamp"]["nsec"], 500_000_000);
        assert_eq!(v["rotation"]["w"], 1.0);
        assert_eq!(v["translation"]["z"], 3.0);
    }

    #[test]
    fn log_level_is_an_integer() {
        let log = Log::new(Time::default(), LogLevel::Warning, "sim", "cfl");
        let v = serde_json::to_value(&log).unwrap();
        assert_eq!(v["level"], 3);
        let back: Log = serde_json::from_value(v).unwrap();
        assert_eq!(back, log);
    }

    #[test]
    fn scene_entity_writes_every_primitive_list() {
        let e = SceneEntity::default();
        let v = serde_json::to_value(&e).unwrap();
        for key in [
            "arrows",
            "cubes",
            "spheres",
            "cylinders",
            "lines",
            "triangles",
            "texts",
            "models",
        ] {
            assert!(v[key].is_array(), "{key}");
        }
        let schema: serde_json::Value = serde_json::from_str(SCENE_UPDATE.json_schema).unwrap();
        let props = &schema["properties"]["entities"]["items"]["properties"];
        for key in v.as_object().unwrap().keys() {
            assert!(props.get(key).is_some(), "{key} not in SceneEntity schema");
        }
    }

    #[test]
    fn time_conversions() {
        assert_eq!(Time::from_ns(3_000_000_007), Time { sec: 3, nsec: 7 });
        assert_eq!(Time::from_secs(-1.0), Time::default());
        assert_eq!(Time::from_secs(f64::NAN), Time::default());
        assert_eq!(Time { sec: 2, nsec: 5 }.as_ns(), 2_000_000_005);
    }
}
