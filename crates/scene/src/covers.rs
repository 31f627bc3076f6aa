//! Ground cover types (built-in and from scene files), where they grow, and the trunks they
//! keep clear of: what a scene hands the app to build `sylva_population::ground::GroundCover`.

use std::sync::Arc;

use anyhow::{Result, bail};
use glam::Vec2;
use sylva_plants::{PartKind, PlantModel};
use sylva_population::ground::{CoverField, CoverParams, NO_COVER, TrunkGrid, UniformCover};
use sylva_population::{Population, SpeciesId, Transform};

/// The built-in cover types, "none" first.
pub const BUILTIN_COVERS: [&str; 5] = ["none", "meadow", "lawn", "field", "forest_floor"];

/// Linear RGB from sRGB bytes.
fn linear(c: [u8; 3]) -> [f32; 3] {
    c.map(|v| srgb_to_linear(v as f32))
}

/// A linear value from an sRGB one in 0–255.
pub(crate) fn srgb_to_linear(v: f32) -> f32 {
    sylva_plants::texture::srgb_to_linear(v / 255.0)
}

/// A built-in cover type by name.
pub fn builtin_cover(name: &str) -> Option<CoverParams> {
    let c = |density, height, width, bend, base, tip, color_variation, clumping, row_spacing| CoverParams {
        name: name.into(),
        density,
        height,
        width,
        bend,
        base_color: linear(base),
        tip_color: linear(tip),
        color_variation,
        clumping,
        row_spacing,
        accept: 1.0,
    };
    Some(match name {
        "none" => CoverParams { density: 0.0, ..c(1.0, (0.1, 0.1), 0.005, 0.0, [0; 3], [0; 3], 0.0, 0.0, 0.0) },
        // A mown-twice hay meadow: grasses 20–55 cm, leaning, patchy.
        "meadow" => c(3000.0, (0.2, 0.55), 0.006, 0.35, [28, 48, 12], [84, 120, 34], 0.5, 0.35, 0.0),
        // A kept lawn: short, dense, even.
        "lawn" => c(5000.0, (0.04, 0.08), 0.004, 0.2, [30, 62, 16], [88, 140, 40], 0.25, 0.0, 0.0),
        // Cereal in drill rows 15 cm apart, 70–90 cm, nearly upright.
        "field" => c(1500.0, (0.7, 0.9), 0.008, 0.12, [70, 82, 26], [168, 160, 78], 0.2, 0.0, 0.15),
        // Sparse, dark herbs and grasses under trees.
        "forest_floor" => c(300.0, (0.08, 0.3), 0.007, 0.4, [26, 34, 14], [70, 86, 34], 0.5, 0.6, 0.0),
        _ => return None,
    })
}

/// A scene's ground cover: its cover types (index 0: none) and the field of where each
/// grows; the app adds the trunks and builds the tile cache.
#[derive(Clone)]
pub struct GroundSpec {
    /// Cover types, "none" first.
    pub covers: Vec<CoverParams>,
    /// Which cover grows where.
    pub field: Arc<dyn CoverField>,
}

impl std::fmt::Debug for GroundSpec {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("GroundSpec").field("covers", &self.covers).finish_non_exhaustive()
    }
}

impl GroundSpec {
    /// One built-in cover over the whole terrain.
    pub fn uniform(name: &str) -> Result<Self> {
        let Some(c) = builtin_cover(name) else {
            bail!("unknown cover {name:?} (built in: {})", BUILTIN_COVERS.join(", "))
        };
        let none = builtin_cover("none").expect("none is built in");
        if name == "none" {
            return Ok(Self { covers: vec![none.clone(), none], field: Arc::new(UniformCover(NO_COVER)) });
        }
        Ok(Self { covers: vec![none, c], field: Arc::new(UniformCover(1)) })
    }

    /// Whether any cover grows anywhere.
    pub fn grows(&self) -> bool {
        self.covers[1..].iter().any(|c| c.density > 0.0 && c.name != "none")
    }
}

/// Radius a species' trunk keeps clear at its base, in model units: the widest stem vertex
/// in the lowest 30 cm (0 for plants without stems there, such as flowers).
pub fn trunk_radius(model: &PlantModel) -> f32 {
    let mut r: f32 = 0.0;
    for p in model.primitives.iter().filter(|p| p.part == Some(PartKind::Stem)) {
        for v in &p.positions {
            if v[1] < 0.3 {
                r = r.max(Vec2::new(v[0], v[2]).length());
            }
        }
    }
    // Flowers' thin stems keep nothing clear.
    if r < 0.02 { 0.0 } else { r }
}

/// The trunks of a population: every plant whose species keeps a radius clear.
pub fn trunks(population: &Population, radii: &[f32]) -> TrunkGrid {
    let mut grid = TrunkGrid::default();
    for (t, s) in population.world.query::<(&Transform, &SpeciesId)>().iter() {
        let r = radii.get(s.0 as usize).copied().unwrap_or(0.0) * t.scale * t.shape.factors()[3];
        if r > 0.0 {
            grid.add(Vec2::new(t.position.x, t.position.z), r);
        }
    }
    grid
}
