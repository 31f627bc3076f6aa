//! Shaped plants in a format with one scale per instance: a species with shaped plants
//! (bole, crown height, crown width and stem scaled on their own, not only widened) is
//! exported as meshes cut at its crown base besides its whole mesh; each shaped plant is
//! instanced once per part with its own scale: the bole by (stem, bole, stem), the crown by
//! (width, height, width) from where the shaped bole ends, the trunk through the crown (stem
//! triangles along the axis) by (stem, height, stem). Trunks, crown base, crown height and
//! width are then as Sylva draws them; what one scale a part cannot carry is the shape's
//! finer rule (leaves sized by the crown's volume scale, branch thickness by the stem's), an
//! error of a leaf's or a branch's size, not a plant's. The species' other plants are
//! instances of its whole mesh (one row each).

use glam::{Quat, Vec3};
use sylva_plants::PlantModel;
use sylva_plants::gltf_io::Instances;
use sylva_population::{SpeciesId, Transform};
use sylva_scene::Scene;

/// A species' meshes in an export.
// One a species: the size of the split variant does not matter.
#[allow(clippy::large_enum_variant)]
pub enum Parts {
    /// One mesh, instanced with the plant's per-axis scale (exact for unshaped and widened
    /// plants).
    Whole,
    /// The whole mesh for unshaped plants, and the mesh cut at the crown base for shaped ones.
    Split {
        /// What hangs below the crown base.
        bole: PlantModel,
        /// The rest but the axis, its heights from the crown base.
        crown: PlantModel,
        /// The stem along the axis above the crown base, its heights from there (`None`:
        /// the model has none).
        axis: Option<PlantModel>,
        /// The crown base, model metres.
        knee: f32,
    },
}

impl Parts {
    /// How many meshes (and instance sets) the species has.
    pub fn count(&self) -> usize {
        match self {
            Parts::Whole => 1,
            Parts::Split { axis, .. } => 3 + usize::from(axis.is_some()),
        }
    }

    /// The species' meshes with the suffix of their node names: the whole plant and the
    /// bole (unsuffixed: what reads back as a plant), then the parts marked `crown`.
    pub fn models<'a>(&'a self, whole: &'a PlantModel) -> Vec<(&'a PlantModel, &'static str)> {
        match self {
            Parts::Whole => vec![(whole, "")],
            Parts::Split { bole, crown, axis, .. } => {
                let mut v = vec![(whole, ""), (bole, ""), (crown, " crown")];
                v.extend(axis.as_ref().map(|a| (a, " axis")));
                v
            }
        }
    }

    /// The node role of a mesh of [`Parts::models`]: `crown` for the parts that do not
    /// stand for a plant when the file is read back.
    pub fn role(part: usize) -> Option<&'static str> {
        (part > 1).then_some("crown")
    }

    /// Adds a plant's instance rows (relative to `origin`): one of the whole mesh, or one
    /// per part when it is shaped and the species is split.
    pub fn push(&self, t: &Transform, origin: Vec3, rows: &mut [Instances]) {
        let r = Quat::from_rotation_y(t.yaw).to_array();
        let base = t.position - origin;
        let mut row = |k: usize, at: Vec3, scale: [f32; 3]| {
            rows[k].translation.push(at.to_array());
            rows[k].rotation.push(r);
            rows[k].scale.push(scale);
        };
        match self {
            Parts::Split { knee, axis, .. } if is_shaped(t) => {
                let ([b, c, w, st], s) = (t.shape.factors(), t.scale);
                // The crown and the trunk through it stand where the shaped bole ends.
                let crown_base = base + Vec3::Y * (s * knee * b);
                row(1, base, [s * st, s * b, s * st]);
                row(2, crown_base, [s * w, s * c, s * w]);
                if axis.is_some() {
                    row(3, crown_base, [s * st, s * c, s * st]);
                }
            }
            _ => row(0, base, t.axes().to_array()),
        }
    }
}

/// How far from the vertical axis (a share of the model's height) a stem vertex's anchor may
/// lie and still be the trunk's.
const AXIS_SHARE: f32 = 0.005;

/// Whether a shape is more than a widening of the whole model.
fn is_shaped(t: &Transform) -> bool {
    let [b, c, w, st] = t.shape.factors();
    b != 1.0 || c != 1.0 || w != st
}

/// Each species' parts: split where any of its plants is shaped (`shaped`: per species;
/// `None`: where any may be, as for plants streamed in later) and its model has a crown base
/// above the ground.
pub fn species_parts(scene: &Scene, shaped: Option<&[bool]>) -> Vec<Parts> {
    scene
        .species
        .iter()
        .enumerate()
        .map(|(k, s)| {
            let knee = scene.population.species.get(k).map_or(0.0, |i| i.form.knee);
            if !shaped.is_none_or(|v| v.get(k).copied().unwrap_or(false)) || knee <= 0.0 {
                return Parts::Whole;
            }
            // The trunk's ring centres lie on the axis; a branch's leave it at once.
            let height = scene.population.species.get(k).map_or(1.0, |i| i.form.hi.y);
            let (bole, crown, axis) = sylva_plants::split_parts(&s.model, knee, AXIS_SHARE * height);
            if bole.primitives.is_empty() || crown.primitives.is_empty() {
                return Parts::Whole;
            }
            let axis = (!axis.primitives.is_empty()).then_some(axis);
            Parts::Split { bole, crown, axis, knee }
        })
        .collect()
}

/// Per species, whether any of the scene's resident plants is shaped.
pub fn shaped_species(scene: &Scene) -> Vec<bool> {
    let mut shaped = vec![false; scene.species.len()];
    for (t, s) in scene.population.world.query::<(&Transform, &SpeciesId)>().iter() {
        if let Some(f) = shaped.get_mut(s.0 as usize) {
            *f |= is_shaped(t);
        }
    }
    shaped
}
