//! The commands: one module each, and [`ALL`], the one registry of them that the binary's
//! command line, the Python bindings ([`crate::api`]) and `paradyn resume` read.
//!
//! A command module imports no other command module (tests/architecture.rs): what two
//! commands share lives outside `commands` ([`crate::fsi_loop`], [`crate::flight_out`],
//! [`crate::snapshots`], ...).

use crate::scenario::{launch, Finished, Host, Scenario};
use crate::{ConfigSource, SimError};

/// The registry: each line names a command module and its scenario(s). It declares the
/// module and puts the scenarios in [`ALL`], in `--help` order.
macro_rules! registry {
    ($($module:ident => $($scenario:ident),+;)+) => {
        $(pub mod $module;)+
        /// Every command but `resume` and `inspect` (which the binary owns), in `--help` order.
        pub const ALL: &[Command] = &[$($(Command::of::<$module::$scenario>(),)+)+];
    };
}

registry! {
    drop => DropScenario;
    inflate => InflateScenario;
    coeffs => CoeffsScenario;
    fluid => FluidScenario;
    mesh => MeshScenario;
    stability => StabilityScenario;
    planning => CarpScenario, DispersionScenario;
}

/// A registered command.
#[derive(Clone, Copy)]
pub struct Command {
    /// Its name (`paradyn <name>`).
    pub name: &'static str,
    /// One line of help.
    pub about: &'static str,
    /// Whether its runs write checkpoints and `paradyn resume` continues them.
    pub resumable: bool,
    launch: fn(&ConfigSource, &mut dyn Host) -> Result<Finished, SimError>,
}

impl Command {
    /// The registry entry of scenario `S`.
    pub const fn of<S: Scenario>() -> Self {
        Self {
            name: S::NAME,
            about: S::ABOUT,
            resumable: S::RESUMABLE,
            launch: launch::<S>,
        }
    }

    /// Run it ([`launch`]).
    pub fn launch(&self, src: &ConfigSource, host: &mut dyn Host) -> Result<Finished, SimError> {
        (self.launch)(src, host)
    }
}

/// The command named `name`.
pub fn find(name: &str) -> Option<&'static Command> {
    ALL.iter().find(|c| c.name == name)
}

/// The names of the resumable commands.
pub fn resumable() -> Vec<&'static str> {
    ALL.iter().filter(|c| c.resumable).map(|c| c.name).collect()
}

/// The names of every command.
pub fn names() -> Vec<&'static str> {
    ALL.iter().map(|c| c.name).collect()
}
