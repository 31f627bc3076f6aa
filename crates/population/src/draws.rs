//! `FrameDraws`: the one hand-off from population to lighting, plain data.

use crate::camera::Frustum;
use crate::world::{Population, SpeciesId, Transform, WorldSphere};

/// Prefix lengths of a species' randomly ordered point and line sets.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct PrefixCounts {
    /// Leaf and petal points.
    pub organ_points: u32,
    /// Stem points.
    pub stem_points: u32,
    /// Branch lines.
    pub lines: u32,
}

/// One plant to draw.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Instance {
    /// Placement.
    pub transform: Transform,
    /// World bounding sphere (the luminance term needs centre and diameter).
    pub sphere: WorldSphere,
    /// How much of the point and line sets to draw (ignored for full polygons).
    pub counts: PrefixCounts,
    /// Point size factor, √(total / drawn), so that fewer points still cover the crown.
    pub point_scale: f32,
}

impl Instance {
    /// A full-polygon instance.
    pub fn full(transform: Transform, sphere: WorldSphere) -> Self {
        Instance { transform, sphere, counts: PrefixCounts::default(), point_scale: 1.0 }
    }
}

/// How a plant is drawn, from near to far.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum Representation {
    /// All polygons.
    Polygons = 0,
    /// Stem polygons, leaves and petals as points.
    Mixed = 1,
    /// Branches as lines, everything else as points.
    LinesPoints = 2,
    /// Points only.
    Points = 3,
}

impl Representation {
    /// All, near to far.
    pub const ALL: [Representation; 4] =
        [Representation::Polygons, Representation::Mixed, Representation::LinesPoints, Representation::Points];
}

/// What to draw for one species, per representation.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct SpeciesDraws {
    /// Instances drawn with full polygons.
    pub polygons: Vec<Instance>,
    /// Stem polygons plus organ points.
    pub mixed: Vec<Instance>,
    /// Lines plus points.
    pub lines_points: Vec<Instance>,
    /// Points only.
    pub points: Vec<Instance>,
}

impl SpeciesDraws {
    /// The list of one representation.
    pub fn list(&self, r: Representation) -> &[Instance] {
        match r {
            Representation::Polygons => &self.polygons,
            Representation::Mixed => &self.mixed,
            Representation::LinesPoints => &self.lines_points,
            Representation::Points => &self.points,
        }
    }

    /// The list of one representation, mutable.
    pub fn list_mut(&mut self, r: Representation) -> &mut Vec<Instance> {
        match r {
            Representation::Polygons => &mut self.polygons,
            Representation::Mixed => &mut self.mixed,
            Representation::LinesPoints => &mut self.lines_points,
            Representation::Points => &mut self.points,
        }
    }

    /// Instances over all representations.
    pub fn len(&self) -> usize {
        self.polygons.len() + self.mixed.len() + self.lines_points.len() + self.points.len()
    }

    /// Whether nothing is drawn.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }
}

/// A far cell drawn from its merged point set.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CellDraw {
    /// Cell index.
    pub cell: u32,
    /// Prefix of the merged point set.
    pub count: u32,
    /// Point size factor √(total / drawn).
    pub point_scale: f32,
}

/// Everything one frame (or one shadow pass) draws.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct FrameDraws {
    /// Indexed by species id.
    pub species: Vec<SpeciesDraws>,
    /// Far cells.
    pub cells: Vec<CellDraw>,
    /// Ground vegetation tiles (empty without a ground cover, and in the shadow pass).
    pub ground: crate::ground::GroundDraws,
    /// Plants in view (or in the light's volume) left out as hidden behind others.
    pub hidden: usize,
    /// Far cells in view left out as hidden.
    pub hidden_cells: usize,
}

impl FrameDraws {
    /// Plant instances over all species and representations.
    pub fn instances(&self) -> usize {
        self.species.iter().map(SpeciesDraws::len).sum()
    }

    /// Instances of one representation.
    pub fn count(&self, r: Representation) -> usize {
        self.species.iter().map(|s| s.list(r).len()).sum()
    }

    /// Empties every list, keeping allocations.
    pub fn clear(&mut self, species: usize) {
        self.species.resize_with(species, Default::default);
        for s in &mut self.species {
            for r in Representation::ALL {
                s.list_mut(r).clear();
            }
        }
        self.cells.clear();
        self.ground.tiles.clear();
        self.hidden = 0;
        self.hidden_cells = 0;
    }
}

/// Collects every plant whose sphere meets the frustum (or every plant, with `None`).
pub fn collect_visible(pop: &Population, frustum: Option<&Frustum>) -> FrameDraws {
    let mut out = FrameDraws { species: vec![SpeciesDraws::default(); pop.species.len()], ..Default::default() };
    for (t, s, w) in pop.world.query::<(&Transform, &SpeciesId, &WorldSphere)>().iter() {
        if frustum.is_none_or(|f| f.intersects_sphere(w.center, w.radius))
            && let Some(d) = out.species.get_mut(s.0 as usize)
        {
            d.polygons.push(Instance::full(*t, *w));
        }
    }
    out
}
