//! The 3D scene of a flight record for Foxglove's 3D and Map panels.
//!
//! - `/tf` (`foxglove.FrameTransform`): three frames under `world` (ENU, origin at the world
//!   origin): `joint` at the confluence point O (world axes), `parachute` at the parachute's
//!   centre of mass with its attitude, `payload` at the payload's centre of mass with its
//!   attitude. Body x is the axis (from the canopy towards the payload, 0 deg Euler = hanging
//!   vertically), as in docs/flight-dynamics.md.
//! - `/scene` (`foxglove.SceneUpdate`): `canopy` (the inflated design shape as a triangle
//!   list, in the `parachute` frame), `rigging` (lines, tapes and rings as a line list, in the
//!   `parachute` frame) and `payload` (a box of the payload's length and diameter, in the
//!   `payload` frame): frame-locked, so they move with their frames, and re-sent every
//!   [`STATIC_EVERY_S`] of simulated time so a seek finds them; `trajectory` (the path of O so
//!   far as a line strip in `world`, every [`TRAJECTORY_EVERY_S`]). In a coupled drop the
//!   coupled phase also writes `canopy_fem` (the deforming FEM mesh in `world`; `fsi_out`).
//! - `/gps` (`foxglove.LocationFix`), with `output.geodetic_origin` set: the payload's
//!   WGS84 position (height above the ellipsoid) at every recorded sample.

use std::sync::Mutex;

use paradyn_core::{frames, UnitQuat, Vec3};
use paradyn_planning::GeodeticOrigin;
use paradyn_record::mcap::foxglove::{
    self, Color, CubePrimitive, FrameTransform, LinePrimitive, LineType, LocationFix, Pose,
    SceneEntity, SceneEntityDeletion, SceneUpdate, TriangleListPrimitive, Vector3,
};
use paradyn_record::mcap::{ChannelId, McapRecorder};

use crate::params::Config;
use crate::setup::FlightInputs;

/// Entity id of the coupled phase's FEM mesh.
pub const FEM_ID: &str = "canopy_fem";

/// The `/scene` update of a coupled run's canopy snapshot: the FEM mesh at world positions
/// `pts` (membrane triangles, lines and tapes as a line list) as entity [`FEM_ID`] in
/// `world`, replacing the design shape (`canopy` and `rigging`, deleted) until the next
/// re-send of it.
pub fn fem_scene(
    stamp: foxglove::Time,
    pts: &[[f64; 3]],
    mesh: &paradyn_canopy::mesh::Mesh,
) -> SceneUpdate {
    let points: Vec<Vector3> = pts.iter().map(|&p| mm(p)).collect();
    let mut e = SceneEntity {
        timestamp: stamp,
        frame_id: "world".into(),
        id: FEM_ID.into(),
        ..Default::default()
    };
    e.triangles.push(TriangleListPrimitive {
        points: points.clone(),
        indices: mesh.triangles.iter().flatten().copied().collect(),
        color: CANOPY_COLOR,
        ..Default::default()
    });
    e.lines.push(LinePrimitive {
        line_type: LineType::LineList,
        pose: Pose::default(),
        thickness: 1.0,
        scale_invariant: true,
        points,
        color: RIGGING_COLOR,
        colors: Vec::new(),
        indices: mesh.segments.iter().flatten().copied().collect(),
    });
    SceneUpdate {
        deletions: ["canopy", "rigging"]
            .map(|id| SceneEntityDeletion {
                timestamp: stamp,
                deletion_type: 0,
                id: id.into(),
            })
            .into(),
        entities: vec![e],
    }
}

/// Simulated seconds between re-sent frame-locked entities.
pub const STATIC_EVERY_S: f64 = 10.0;
/// Simulated seconds between updates of the trajectory line strip.
pub const TRAJECTORY_EVERY_S: f64 = 1.0;

const CANOPY_COLOR: Color = Color {
    r: 1.0,
    g: 0.45,
    b: 0.1,
    a: 0.85,
};
const RIGGING_COLOR: Color = Color {
    r: 0.25,
    g: 0.25,
    b: 0.25,
    a: 1.0,
};
const PAYLOAD_COLOR: Color = Color {
    r: 0.35,
    g: 0.45,
    b: 0.25,
    a: 1.0,
};
const TRAJECTORY_COLOR: Color = Color {
    r: 0.1,
    g: 0.4,
    b: 1.0,
    a: 1.0,
};

fn v3(p: [f64; 3]) -> Vector3 {
    Vector3 {
        x: p[0],
        y: p[1],
        z: p[2],
    }
}

/// A point rounded to the millimetre: the scene is for looking at, and short numbers keep
/// the re-sent meshes small in the record.
fn mm(p: [f64; 3]) -> Vector3 {
    let r = |v: f64| (v * 1000.0).round() / 1000.0;
    v3([r(p[0]), r(p[1]), r(p[2])])
}

fn quat(q: &UnitQuat) -> foxglove::Quaternion {
    let q = q.quaternion();
    foxglove::Quaternion {
        x: q.i,
        y: q.j,
        z: q.k,
        w: q.w,
    }
}

/// What the scene draws, in body frames (built once per run).
#[derive(Debug, Clone)]
pub struct SceneGeometry {
    /// Parachute centre of mass in the parachute body frame (origin O), m.
    parachute_cm: Vec3,
    /// Payload centre of mass in the payload body frame (origin O), m.
    payload_cm: Vec3,
    /// Payload box: length along body x, diameter across.
    payload_size: [f64; 3],
    /// Canopy nodes in the `parachute` frame and the triangles' indices.
    canopy: (Vec<Vector3>, Vec<u32>),
    /// Segments as pairs of indices into the canopy's nodes.
    rigging: Vec<u32>,
    /// Geodetic position of the world origin, for `/gps`.
    origin: Option<GeodeticOrigin>,
}

impl SceneGeometry {
    /// The geometry of a configuration's parachute and payload.
    pub fn of(cfg: &Config, inputs: &FlightInputs) -> Self {
        // A display mesh: the design shape at a few elements per gore (about 1,000 nodes
        // instead of the FEM's tens of thousands), so the re-sent entity stays small.
        let mut canopy = cfg.canopy.clone();
        canopy.mesh = paradyn_canopy::geometry::MeshParams {
            disk_radial_divisions: 8,
            gap_divisions: 1,
            band_divisions: 3,
            hoop_divisions: 3,
            line_divisions: 1,
        };
        let mesh = paradyn_canopy::CanopyMesh::generate(&canopy, &cfg.lines);
        let parachute_cm = Vec3::new(-inputs.body.cm_distance_m, 0.0, 0.0);
        // Mesh coordinates are world coordinates of the canopy hanging vertically, which is
        // the parachute body frame at zero Euler angles (world_from_descent).
        let to_body = frames::world_from_descent().inverse();
        let o = Vec3::from(mesh.inflated.get(mesh.confluence as usize));
        let body = |i: u32| -> Vector3 {
            let p = to_body * (Vec3::from(mesh.inflated.get(i as usize)) - o) - parachute_cm;
            mm(p.into())
        };
        let points = (0..mesh.inflated.len() as u32).map(body).collect();
        let indices = mesh.mesh.triangles.iter().flatten().copied().collect();
        let rigging = mesh.mesh.segments.iter().flatten().copied().collect();
        let p = &inputs.payload;
        Self {
            parachute_cm,
            payload_cm: Vec3::new(p.cm_offset_m, 0.0, 0.0),
            payload_size: [p.length_m, p.diameter_m, p.diameter_m],
            canopy: (points, indices),
            rigging,
            origin: cfg.output.geodetic_origin,
        }
    }

    /// Canopy triangles and nodes drawn.
    pub fn canopy_size(&self) -> (usize, usize) {
        (self.canopy.1.len() / 3, self.canopy.0.len())
    }
}

struct Progress {
    track: Vec<Vector3>,
    next_static_s: f64,
    next_track_s: f64,
}

/// The `/scene` and `/gps` channels of a flight record and the trajectory so far.
pub struct SceneChannels {
    scene: ChannelId,
    gps: Option<ChannelId>,
    geometry: SceneGeometry,
    progress: Mutex<Progress>,
}

impl SceneChannels {
    /// Register `/scene` (and `/gps` with a geodetic origin).
    pub fn open(
        rec: &mut McapRecorder,
        geometry: SceneGeometry,
    ) -> Result<Self, paradyn_record::Error> {
        let scene = rec.add_foxglove_channel("/scene", foxglove::SCENE_UPDATE)?;
        let gps = match geometry.origin {
            Some(_) => Some(rec.add_foxglove_channel("/gps", foxglove::LOCATION_FIX)?),
            None => None,
        };
        Ok(Self {
            scene,
            gps,
            geometry,
            progress: Mutex::new(Progress {
                track: Vec::new(),
                next_static_s: 0.0,
                next_track_s: 0.0,
            }),
        })
    }

    /// The three `/tf` frames at joint position `r` with the parachute and payload attitudes.
    pub fn frames(
        &self,
        stamp: foxglove::Time,
        r: &Vec3,
        qp: &UnitQuat,
        qb: &UnitQuat,
    ) -> [FrameTransform; 3] {
        let g = &self.geometry;
        let tf = |child: &str, at: Vec3, q: foxglove::Quaternion| FrameTransform {
            timestamp: stamp,
            parent_frame_id: "world".into(),
            child_frame_id: child.into(),
            translation: v3(at.into()),
            rotation: q,
        };
        [
            tf("joint", *r, foxglove::Quaternion::default()),
            tf("parachute", r + qp * g.parachute_cm, quat(qp)),
            tf("payload", r + qb * g.payload_cm, quat(qb)),
        ]
    }

    fn entity(&self, stamp: foxglove::Time, frame: &str, id: &str) -> SceneEntity {
        SceneEntity {
            timestamp: stamp,
            frame_id: frame.into(),
            id: id.into(),
            frame_locked: true,
            ..Default::default()
        }
    }

    /// The frame-locked entities: canopy, rigging, payload.
    fn static_entities(&self, stamp: foxglove::Time) -> Vec<SceneEntity> {
        let g = &self.geometry;
        let mut canopy = self.entity(stamp, "parachute", "canopy");
        canopy.triangles.push(TriangleListPrimitive {
            points: g.canopy.0.clone(),
            indices: g.canopy.1.clone(),
            color: CANOPY_COLOR,
            ..Default::default()
        });
        let mut rigging = self.entity(stamp, "parachute", "rigging");
        rigging.lines.push(LinePrimitive {
            line_type: LineType::LineList,
            pose: Pose::default(),
            thickness: 1.5,
            scale_invariant: true,
            points: g.canopy.0.clone(),
            color: RIGGING_COLOR,
            colors: Vec::new(),
            indices: g.rigging.clone(),
        });
        let mut payload = self.entity(stamp, "payload", "payload");
        let cube = CubePrimitive {
            pose: Pose::default(),
            size: v3(g.payload_size),
            color: PAYLOAD_COLOR,
        };
        payload
            .cubes
            .push(serde_json::to_value(cube).unwrap_or_default());
        vec![canopy, rigging, payload]
    }

    /// Record the scene at simulated time `t` (the joint at `r`, the payload attitude `qb`):
    /// `/gps` every call, the trajectory and the frame-locked entities when due.
    pub fn write(
        &self,
        rec: &mut McapRecorder,
        t: f64,
        r: &Vec3,
        qb: &UnitQuat,
    ) -> Result<(), paradyn_record::Error> {
        let stamp = rec.stamp(t);
        let ns = paradyn_record::mcap::ns_from_secs(t);
        let mut p = self
            .progress
            .lock()
            .unwrap_or_else(std::sync::PoisonError::into_inner);
        let mut entities = Vec::new();
        let mut deletions = Vec::new();
        if t >= p.next_static_s {
            entities.extend(self.static_entities(stamp));
            // The design shape replaces a coupled phase's FEM mesh.
            deletions.push(SceneEntityDeletion {
                timestamp: stamp,
                deletion_type: 0,
                id: FEM_ID.into(),
            });
            p.next_static_s = t + STATIC_EVERY_S;
        }
        if t >= p.next_track_s {
            p.track.push(mm((*r).into()));
            p.next_track_s = t + TRAJECTORY_EVERY_S;
            let mut points = p.track.clone();
            // The strip ends at the current position.
            points.push(mm((*r).into()));
            let mut track = self.entity(stamp, "world", "trajectory");
            track.frame_locked = false;
            track.lines.push(LinePrimitive {
                line_type: LineType::LineStrip,
                pose: Pose::default(),
                thickness: 2.0,
                scale_invariant: true,
                points,
                color: TRAJECTORY_COLOR,
                colors: Vec::new(),
                indices: Vec::new(),
            });
            entities.push(track);
        }
        drop(p);
        if !entities.is_empty() {
            rec.write(
                self.scene,
                ns,
                &SceneUpdate {
                    deletions,
                    entities,
                },
            )?;
        }
        if let (Some(ch), Some(o)) = (self.gps, self.geometry.origin) {
            let at = r + qb * self.geometry.payload_cm;
            let (lat, lon, h) = o.enu_to_geodetic(at.into());
            rec.write(
                ch,
                ns,
                &LocationFix {
                    timestamp: stamp,
                    frame_id: "payload".into(),
                    latitude: lat,
                    longitude: lon,
                    altitude: h,
                    position_covariance: [0.0; 9],
                    position_covariance_type: 0,
                },
            )?;
        }
        Ok(())
    }
}
