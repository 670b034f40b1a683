//! The DGB's structure from its configuration: part materials from the `canopy` and `lines`
//! sections ([`PartMaterials::dgb`]) and the assembled [`Structure::dgb`]. The one place where
//! the canopy configuration ([`crate::geometry`]) meets the solver ([`crate::fem`]).

use paradyn_core::InputError;

use crate::fem::{PartMaterial, PartMaterials, Structure};
use crate::geometry::{CanopyParams, LineParams, TapeParams};
use crate::material::CableMat;
use crate::mesh::{part, CanopyMesh};

impl PartMaterials {
    /// The DGB's materials for the ids of [`crate::mesh::part`].
    pub fn dgb(c: &CanopyParams, l: &LineParams) -> Self {
        let fab = PartMaterial::fabric(&c.membrane, c.solver.wrinkling);
        let tape = |t: &TapeParams| {
            let a = c.tape_width_m * t.thickness_m;
            PartMaterial::Cable(CableMat {
                ea: t.modulus_pa * a,
                mass_per_length: t.density_kg_m3 * a,
                damping: t.damping_n_s,
                table: vec![],
            })
        };
        let line = PartMaterial::Cable(CableMat {
            ea: l.modulus_pa * l.area_m2,
            mass_per_length: l.density_kg_m3 * l.area_m2,
            damping: l.damping_n_s,
            table: l.tension_table.clone(),
        });
        Self {
            parts: vec![
                (part::DISK, fab.clone()),
                (part::BAND, fab),
                (part::RADIAL_TAPE, tape(&c.seam)),
                (part::VENT_RING, tape(&c.vent_reinforcement)),
                (part::EDGE_RING, tape(&c.seam)),
                (part::LINE, line),
            ],
        }
    }
}

impl Structure {
    /// The DGB structure from generated parameters: materials of [`PartMaterials::dgb`],
    /// attachment at the confluence node.
    pub fn dgb(m: &CanopyMesh, c: &CanopyParams, l: &LineParams) -> Result<Self, InputError> {
        Self::new(
            &m.mesh,
            &m.warp,
            &PartMaterials::dgb(c, l),
            &c.solver,
            Some(m.confluence),
        )
    }
}
