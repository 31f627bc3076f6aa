//! `FrameDraws`: the one hand-off from population to lighting, plain data.

use glam::Vec3;

use crate::camera::Frustum;
use crate::world::{Population, SpeciesId, Transform, WorldSphere};

/// One plant to draw.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Instance {
    /// Placement.
    pub transform: Transform,
    /// World bounding sphere (the luminance term needs centre and diameter).
    pub sphere: WorldSphere,
}

/// What to draw for one species.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct SpeciesDraws {
    /// Instances drawn with full polygons.
    pub polygons: Vec<Instance>,
}

/// Everything one frame (or one shadow pass) draws, per species.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct FrameDraws {
    /// Indexed by species id.
    pub species: Vec<SpeciesDraws>,
}

impl FrameDraws {
    /// Total instances.
    pub fn instances(&self) -> usize {
        self.species.iter().map(|s| s.polygons.len()).sum()
    }
}

/// Collects every plant whose sphere meets the frustum (or every plant, with `None`).
pub fn collect_visible(pop: &Population, frustum: Option<&Frustum>) -> FrameDraws {
    let mut out = FrameDraws { species: vec![SpeciesDraws::default(); pop.species.len()] };
    for (t, s, w) in pop.world.query::<(&Transform, &SpeciesId, &WorldSphere)>().iter() {
        if frustum.is_none_or(|f| f.intersects_sphere(w.center, w.radius))
            && let Some(d) = out.species.get_mut(s.0 as usize)
        {
            d.polygons.push(Instance { transform: *t, sphere: *w });
        }
    }
    out
}

/// The point of a set of spheres farthest from `from`, plus its radius: bounds for fitting
/// shadow maps and far planes.
pub fn farthest_extent(draws: &FrameDraws, from: Vec3) -> f32 {
    draws
        .species
        .iter()
        .flat_map(|s| s.polygons.iter())
        .map(|i| i.sphere.center.distance(from) + i.sphere.radius)
        .fold(0.0, f32::max)
}
