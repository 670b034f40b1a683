//! Recording of coupled (FSI) runs, shared by `inflate` and `coeffs`: one row per recorded
//! step to CSV and MCAP (`/fsi/state`), canopy snapshots (`.vtu` + `canopy.pvd`) and fluid
//! snapshots (`.vti` + `fluid.pvd`).

use paradyn_record::csv::{CsvWriter, TableRow};
use paradyn_record::mcap::foxglove::{self, LogLevel};
use paradyn_record::mcap::{ns_from_secs, schema_from_example, ChannelId, McapRecorder};
use paradyn_record::vtk::{write_vtu, DataArray, Encoding, PvdSeries, UnstructuredMesh};
use serde::{Deserialize, Serialize};

use crate::fsi::{FsiStep, FsiSystem};
use crate::recorder::RunLog;
use crate::{RunContext, SimError};

paradyn_record::table_row! {
    /// One recorded step: a CSV row and a `/fsi/state` message.
    #[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
    pub struct FsiRow {
        pub t_s: f64,
        pub alpha_deg: f64,
        pub altitude_m: f64,
        pub x_m: f64,
        pub y_m: f64,
        pub vx_mps: f64,
        pub vy_mps: f64,
        pub vz_mps: f64,
        pub speed_mps: f64,
        pub projected_area_m2: f64,
        pub drag_n: f64,
        pub line_force_n: f64,
        pub cd: f64,
        pub cm: f64,
        pub aero_force_x_n: f64,
        pub aero_force_y_n: f64,
        pub aero_force_z_n: f64,
        pub moment_o_y_nm: f64,
        pub moment_o_x_nm: f64,
        pub moment_o_z_nm: f64,
        pub max_penetration_m: f64,
        pub max_pressure_pa: f64,
        pub coupled_points: f64,
        pub dt_s: f64,
        pub substeps: f64,
    }
}

/// CSV columns, in the order of [`FsiRow`].
pub const COLUMNS: &[&str] = <FsiRow as TableRow>::COLUMNS;

impl FsiRow {
    /// The row of a step of `sys` at angle of attack `alpha_deg` (reference area `s0`,
    /// length `dc`). `C_D` and `C_m` use the speed of O relative to the ambient air; `C_m` is
    /// about the world y axis (the axis about which alpha grows for the tilted velocity of
    /// [`FsiSystem::velocity_direction`]).
    pub fn of(sys: &FsiSystem, r: &FsiStep, alpha_deg: f64, s0: f64, dc: f64) -> Self {
        let lf = r.line_force_n;
        Self {
            projected_area_m2: sys.projected_area_m2(),
            line_force_n: (lf[0] * lf[0] + lf[1] * lf[1] + lf[2] * lf[2]).sqrt(),
            max_penetration_m: r.coupling.max_penetration_m,
            max_pressure_pa: r.coupling.max_pressure_pa,
            coupled_points: r.coupling.active as f64,
            dt_s: r.dt_s,
            substeps: r.substeps as f64,
            ..Self::of_loads(
                r.t_s,
                alpha_deg,
                sys.o_m,
                sys.v_o_mps,
                &sys.fluid.ambient(),
                (r.aero_force_n, r.aero_moment_o_nm),
                s0,
                dc,
            )
        }
    }

    /// The kinematic and load columns of a row: O at `o_m` moving at `v_o_mps` through the
    /// air `amb`, the aerodynamic force and moment about O `(f, m)`, the coefficients on the
    /// reference area `s` and length `l`; the coupling columns zero.
    #[allow(clippy::too_many_arguments)]
    pub fn of_loads(
        t_s: f64,
        alpha_deg: f64,
        o_m: [f64; 3],
        v_o_mps: [f64; 3],
        amb: &paradyn_fluid::Ambient,
        (f, m): ([f64; 3], [f64; 3]),
        s: f64,
        l: f64,
    ) -> Self {
        let v = [
            v_o_mps[0] - amb.velocity[0],
            v_o_mps[1] - amb.velocity[1],
            v_o_mps[2] - amb.velocity[2],
        ];
        let speed = (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt();
        let drag = -(f[0] * v[0] + f[1] * v[1] + f[2] * v[2]) / speed;
        let q = 0.5 * amb.rho * speed * speed;
        Self {
            t_s,
            alpha_deg,
            altitude_m: o_m[2],
            x_m: o_m[0],
            y_m: o_m[1],
            vx_mps: v_o_mps[0],
            vy_mps: v_o_mps[1],
            vz_mps: v_o_mps[2],
            speed_mps: speed,
            drag_n: drag,
            cd: drag / (q * s),
            cm: m[1] / (q * s * l),
            aero_force_x_n: f[0],
            aero_force_y_n: f[1],
            aero_force_z_n: f[2],
            moment_o_y_nm: m[1],
            moment_o_x_nm: m[0],
            moment_o_z_nm: m[2],
            ..Self::default()
        }
    }
}

/// Where a coupled run's snapshot series stand (a checkpoint's part).
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct RecorderState {
    canopy: Vec<(f64, String)>,
    fluid: Vec<(f64, String)>,
    canopy_k: usize,
    fluid_k: usize,
}

/// The open outputs of a coupled run.
pub struct FsiRecorder {
    /// The MCAP record.
    pub rec: McapRecorder,
    state_ch: ChannelId,
    log: RunLog,
    /// `/scene`: the FEM mesh at each canopy snapshot (shared with a flight record's).
    scene_ch: ChannelId,
    csv: CsvWriter,
    canopy_pvd: PvdSeries,
    fluid_pvd: PvdSeries,
    canopy_k: usize,
    fluid_k: usize,
}

/// Register `/fsi/state` in `rec` (a resumed record copies messages onto it).
pub fn state_channel(rec: &mut McapRecorder) -> Result<ChannelId, SimError> {
    rec.add_channel(
        "/fsi/state",
        "paradyn.FsiState",
        &schema_from_example("paradyn.FsiState", &FsiRow::default())?,
    )
    .map_err(SimError::from)
}

impl FsiRecorder {
    /// Open `run.mcap` (with the resolved config) and the CSV `csv_name`; create `vtk/`.
    pub fn open(ctx: &RunContext, resolved_toml: &str, csv_name: &str) -> Result<Self, SimError> {
        let rec = crate::recorder::create(ctx, resolved_toml, None)?;
        Self::attach(ctx, rec, csv_name, None)
    }

    /// Record into an open MCAP recorder (which already holds the config) and the CSV
    /// `csv_name`; create `vtk/`. [`FsiRecorder::detach`] hands the recorder back. `log` is an
    /// existing `/log` channel to share (else one is added).
    pub fn attach(
        ctx: &RunContext,
        mut rec: McapRecorder,
        csv_name: &str,
        log: Option<ChannelId>,
    ) -> Result<Self, SimError> {
        let state_ch = state_channel(&mut rec)?;
        let log = match log {
            Some(c) => RunLog::shared(c, "paradyn.fsi"),
            None => RunLog::open(&mut rec, "paradyn.fsi")?,
        };
        let scene_ch = rec.add_foxglove_channel("/scene", foxglove::SCENE_UPDATE)?;
        let csv = CsvWriter::create(ctx.path(csv_name), COLUMNS)?;
        std::fs::create_dir_all(ctx.path("vtk")).map_err(|e| SimError::Output(e.to_string()))?;
        Ok(Self {
            rec,
            state_ch,
            log,
            scene_ch,
            csv,
            canopy_pvd: PvdSeries::new(ctx.path("canopy.pvd")),
            fluid_pvd: PvdSeries::new(ctx.path("fluid.pvd")),
            canopy_k: 0,
            fluid_k: 0,
        })
    }

    /// The snapshot series so far.
    pub fn state(&self) -> RecorderState {
        RecorderState {
            canopy: self.canopy_pvd.entries().to_vec(),
            fluid: self.fluid_pvd.entries().to_vec(),
            canopy_k: self.canopy_k,
            fluid_k: self.fluid_k,
        }
    }

    /// Continue a resumed run: the CSV holds `rows` again (the MCAP has its own copy, see
    /// [`McapRecorder::copy_messages`]), the snapshot series `state` (later snapshot files
    /// are written over).
    pub fn resume(
        &mut self,
        ctx: &RunContext,
        state: RecorderState,
        rows: &[FsiRow],
    ) -> Result<(), SimError> {
        for r in rows {
            self.csv.write_row(&r.cells())?;
        }
        self.canopy_pvd = PvdSeries::resumed(ctx.path("canopy.pvd"), state.canopy)?;
        self.fluid_pvd = PvdSeries::resumed(ctx.path("fluid.pvd"), state.fluid)?;
        self.canopy_k = state.canopy_k;
        self.fluid_k = state.fluid_k;
        Ok(())
    }

    /// Record one row.
    pub fn row(&mut self, row: &FsiRow) -> Result<(), SimError> {
        self.csv.write_row(&row.cells())?;
        self.rec
            .write(self.state_ch, ns_from_secs(row.t_s), row)
            .map_err(SimError::from)
    }

    /// A message on `/log`.
    pub fn log(&mut self, t: f64, level: LogLevel, msg: &str) {
        self.log.write(&mut self.rec, t, level, msg);
    }

    /// A canopy snapshot (`vtk/canopy_NNNN.vtu`) with node velocities and, per cell, the
    /// wrinkle field: `wrinkle_state` (0 taut, 1 wrinkled, 2 slack; -1 on line elements) and
    /// `wrinkle_direction` (unit tension direction along the wrinkles' crests on wrinkled
    /// triangles, zero elsewhere). Cells are the triangles, then the lines.
    pub fn canopy_snapshot(&mut self, ctx: &RunContext, sys: &FsiSystem) -> Result<(), SimError> {
        let st = &sys.state;
        let pts: Vec<[f64; 3]> = (0..st.len()).map(|i| st.pos(i)).collect();
        let vel: Vec<[f64; 3]> = (0..st.len()).map(|i| st.vel(i)).collect();
        let m = &sys.mesh.mesh;
        let (states, mut dirs) = sys.structure.wrinkle_field(st);
        let mut wstate: Vec<f64> = states.iter().map(|&s| f64::from(s)).collect();
        wstate.resize(m.triangles.len() + m.segments.len(), -1.0);
        dirs.resize(m.triangles.len() + m.segments.len(), [0.0; 3]);
        let name = format!("canopy_{:04}.vtu", self.canopy_k);
        write_vtu(
            ctx.path("vtk").join(&name),
            &UnstructuredMesh {
                points: &pts,
                triangles: &m.triangles,
                lines: &m.segments,
                parts: &[],
            },
            &[DataArray::vector("velocity", &vel)],
            &[
                DataArray::scalar("wrinkle_state", &wstate),
                DataArray::vector("wrinkle_direction", &dirs),
            ],
            Encoding::Base64,
        )?;
        self.canopy_k += 1;
        self.canopy_pvd.push(sys.time_s(), format!("vtk/{name}"))?;
        let t = sys.time_s();
        let scene = crate::scene::fem_scene(self.rec.stamp(t), &pts, m);
        self.rec
            .write(self.scene_ch, paradyn_record::mcap::ns_from_secs(t), &scene)
            .map_err(SimError::from)
    }

    /// A fluid snapshot (`vtk/fluid_NNNN.vti`).
    pub fn fluid_snapshot(
        &mut self,
        ctx: &RunContext,
        fluid: &paradyn_fluid::Fluid,
    ) -> Result<(), SimError> {
        crate::snapshots::write_snapshot(ctx, fluid, self.fluid_k, &mut self.fluid_pvd)?;
        self.fluid_k += 1;
        Ok(())
    }

    /// Flush the CSV and finish the MCAP (summary, CRCs).
    pub fn finish(self) -> Result<(), SimError> {
        let mut rec = self.detach()?;
        rec.finish().map_err(SimError::from)
    }

    /// Flush the CSV and hand back the MCAP recorder, still open.
    pub fn detach(self) -> Result<McapRecorder, SimError> {
        self.csv.finish()?;
        Ok(self.rec)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The CSV header and the MCAP message name the same fields, in the struct's order.
    #[test]
    fn csv_columns_are_the_row_fields_in_order() {
        let row = FsiRow {
            t_s: 1.0,
            ..FsiRow::default()
        };
        // The serialised text keeps the struct's field order (a `serde_json::Value` would
        // sort the keys): every column appears once as a key, in the CSV's order.
        let text = serde_json::to_string(&row).unwrap();
        let n_keys = serde_json::to_value(row)
            .unwrap()
            .as_object()
            .unwrap()
            .len();
        assert_eq!(n_keys, COLUMNS.len(), "{text}");
        let at: Vec<usize> = COLUMNS
            .iter()
            .map(|c| {
                text.find(&format!("\"{c}\":"))
                    .unwrap_or_else(|| panic!("column {c} is not a field: {text}"))
            })
            .collect();
        for (w, c) in at.windows(2).zip(COLUMNS.windows(2)) {
            assert!(
                w[0] < w[1],
                "column {} comes before {} in the CSV, not in the row",
                c[0],
                c[1]
            );
        }
        assert_eq!(row.cells()[0], 1.0);
        assert_eq!(row.cells().len(), COLUMNS.len());
    }
}
