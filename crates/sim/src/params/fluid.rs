//! The configuration of `paradyn fluid`: `[fluid]`, `[problem]` and `[output]`.

use paradyn_core::InputError;
use paradyn_fluid::{Params, Problem, ProblemConfig};
use serde::{Deserialize, Serialize};

use super::limits::{check_memory, check_snapshots};
use crate::Validate;

/// The built-in default problem: Sod's shock tube along x.
const DEFAULT_PROBLEM: &str = include_str!("../../../../solver-configs/verification/sod-x.toml");

/// Configuration of `paradyn fluid`: `[fluid]`, `[problem]` and optional `[output]`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FluidConfig {
    /// Solver parameters.
    #[serde(default)]
    pub fluid: Params,
    /// The verification problem.
    #[serde(default = "default_problem")]
    pub problem: Problem,
    /// Snapshots and record throttling.
    #[serde(default)]
    pub output: FluidOutput,
}

fn default_config() -> ProblemConfig {
    toml::from_str(DEFAULT_PROBLEM).expect("the built-in Sod problem parses")
}

fn default_problem() -> Problem {
    default_config().problem
}

impl Default for FluidConfig {
    fn default() -> Self {
        let c = default_config();
        Self {
            fluid: c.fluid,
            problem: c.problem,
            output: FluidOutput::default(),
        }
    }
}

/// Section `output` of a fluid run.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct FluidOutput {
    /// VTK snapshots over the run (first and last included); 0 writes none. Default 5.
    pub vtk_snapshots: usize,
    /// Record diagnostics to MCAP every n steps. Default 1.
    pub mcap_every_steps: usize,
    /// Plots: a Riemann problem's lineout against the exact solution
    /// (`lineout_{rho,u,p}.png`, not with `grid_velocity_mps`). Default true.
    pub plots: bool,
}

impl Default for FluidOutput {
    fn default() -> Self {
        Self {
            vtk_snapshots: 5,
            mcap_every_steps: 1,
            plots: true,
        }
    }
}

impl Validate for FluidConfig {
    fn validate(&self) -> Result<(), InputError> {
        let pc = ProblemConfig {
            fluid: self.fluid.clone(),
            problem: self.problem.clone(),
        };
        pc.validate()?;
        check_memory(
            "fluid.cells",
            (self.fluid.cell_count() * paradyn_fluid::params::BYTES_PER_CELL_ESTIMATE as f64)
                as u64,
        )?;
        check_snapshots(
            "output.vtk_snapshots",
            self.output.vtk_snapshots,
            Some(self.fluid.cell_count()),
        )?;
        if self.output.mcap_every_steps == 0 {
            return Err(InputError::new(
                "output.mcap_every_steps",
                "must be at least 1",
            ));
        }
        Ok(())
    }
}
