//! The hecs world of plants and the scatter that fills it.

use glam::{Mat4, Quat, Vec2, Vec3};
use rand::{Rng, SeedableRng};
use rand_pcg::Pcg64Mcg;

use crate::error::PopulationError;
use crate::shape::Shape;
use crate::terrain::Terrain;

/// Spreads the 16 low bits of `x` to the even bit positions (for Morton codes).
fn spread(mut x: u32) -> u32 {
    x &= 0xffff;
    x = (x | (x << 8)) & 0x00ff_00ff;
    x = (x | (x << 4)) & 0x0f0f_0f0f;
    x = (x | (x << 2)) & 0x3333_3333;
    (x | (x << 1)) & 0x5555_5555
}

/// Where a plant stands: position on the ground, rotation about +Y, uniform scale, and the
/// per-part scales of its [`Shape`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Transform {
    /// Base of the plant in world space.
    pub position: Vec3,
    /// Rotation about +Y in radians.
    pub yaw: f32,
    /// Uniform scale of the model (its height's, for an unshaped plant).
    pub scale: f32,
    /// Bole, crown and stem scales relative to `scale` ([`Shape::UNIFORM`]: the model's own
    /// proportions).
    pub shape: Shape,
}

impl Transform {
    /// An unshaped plant.
    pub fn uniform(position: Vec3, yaw: f32, scale: f32) -> Self {
        Transform { position, yaw, scale, shape: Shape::UNIFORM }
    }

    /// Scale along x, y, z of the model as one per-axis scale (the crown's width across,
    /// the uniform scale up): exact for unshaped and widened plants, what a format without
    /// per-part scales (glTF instancing) can carry of a shaped one.
    pub fn axes(&self) -> Vec3 {
        let w = self.scale * self.shape.factors()[2];
        Vec3::new(w, self.scale, w)
    }

    /// One scale standing for a leaf's size on screen: the uniform scale times the shape's
    /// organ scale.
    pub fn mean_scale(&self) -> f32 {
        self.scale * self.shape.organ_scale()
    }

    /// Model matrix (rotation and uniform scale; the shape is applied before it, per vertex)
    /// with the translation taken relative to `origin` (the camera, so that far coordinates
    /// keep their precision on the GPU).
    pub fn matrix_relative(&self, origin: Vec3) -> Mat4 {
        Mat4::from_scale_rotation_translation(
            Vec3::splat(self.scale),
            Quat::from_rotation_y(self.yaw),
            self.position - origin,
        )
    }

    /// [`Transform::matrix_relative`]'s columns with the shape's factors (bole, crown height,
    /// crown width, stem) in their fourth components, as the shaders read an instance.
    pub fn gpu_columns(&self, origin: Vec3) -> [[f32; 4]; 4] {
        let mut c = self.matrix_relative(origin).to_cols_array_2d();
        for (col, f) in c.iter_mut().zip(self.shape.factors()) {
            col[3] = f;
        }
        c
    }

    /// A model-space vertex in world space relative to `origin`: shaped about its anchor
    /// (`offset` from it; see [`Shape::warp`]) under the species' `knee`, then placed.
    pub fn place(&self, origin: Vec3, knee: f32, p: Vec3, offset: Vec3, organ: bool) -> Vec3 {
        self.matrix_relative(origin).transform_point3(self.shape.warp(knee, p, offset, organ))
    }
}

/// What shaping needs to know of a species' model (model space).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Form {
    /// Height of the crown's base (the lowest leaf or petal).
    pub knee: f32,
    /// Lowest corner of the model's box.
    pub lo: Vec3,
    /// Highest corner.
    pub hi: Vec3,
    /// Longest vertex offset from its anchor.
    pub reach: f32,
    /// The model's bounding-sphere radius over its box's half diagonal (≤ 1): how round it
    /// fills its box, kept by a shaped plant's sphere.
    pub fill: f32,
    /// Radius of the trunk at its base (0: no trunk, as a flower's).
    pub trunk: f32,
}

impl Form {
    /// The shaped model's box (lowest, highest corner) in model units before the uniform
    /// scale: conservative by the offsets' reach.
    pub fn shaped_box(&self, s: &Shape) -> (Vec3, Vec3) {
        let [b, c, w, st] = s.factors();
        let k = s.organ_scale().max(st);
        let side = self.reach * (w + k);
        let up = self.reach * (b.max(c) + k);
        (
            Vec3::new(self.lo.x * w - side, s.height_of(self.knee, self.lo.y) - up, self.lo.z * w - side),
            Vec3::new(self.hi.x * w + side, s.height_of(self.knee, self.hi.y) + up, self.hi.z * w + side),
        )
    }
}

/// Index of the plant's species in the scene's species list.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct SpeciesId(pub u16);

/// Most species a population holds: ids are 16 bits, and scenes are capped far below (see
/// `sylva_scene::MAX_SPECIES`).
pub const MAX_SPECIES_IDS: usize = u16::MAX as usize + 1;

impl SpeciesId {
    /// The id of species `index`, or an error naming the limit (never a wrapped id).
    pub fn from_index(index: usize) -> Result<SpeciesId, PopulationError> {
        u16::try_from(index)
            .map(SpeciesId)
            .map_err(|_| PopulationError::Invalid(format!("species {index}: at most {MAX_SPECIES_IDS} species")))
    }
}

/// World-space bounding sphere of a plant (the model's sphere, transformed).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WorldSphere {
    /// Centre.
    pub center: Vec3,
    /// Radius.
    pub radius: f32,
}

/// What the population needs to know of a species.
#[derive(Debug, Clone, PartialEq)]
pub struct SpeciesInfo {
    /// Name (for reports).
    pub name: String,
    /// Model-space bounding-sphere centre.
    pub sphere_center: Vec3,
    /// Model-space bounding-sphere radius.
    pub sphere_radius: f32,
    /// Relative share of the plants.
    pub weight: f32,
    /// Random uniform scale range.
    pub scale_range: (f32, f32),
    /// The model's form, for shaped plants (unshaped ones use the sphere above).
    pub form: Form,
}

impl SpeciesInfo {
    /// The world sphere of this species under a transform: the model's sphere transformed for
    /// an unshaped plant; for a shaped one, the sphere of its shaped box, as round as the
    /// model's sphere fills its own box.
    pub fn world_sphere(&self, t: &Transform) -> WorldSphere {
        let rot = Quat::from_rotation_y(t.yaw);
        if t.shape.is_uniform() {
            let c = rot * (self.sphere_center * t.scale) + t.position;
            return WorldSphere { center: c, radius: self.sphere_radius * t.scale };
        }
        let (lo, hi) = self.form.shaped_box(&t.shape);
        let fill = if self.form.fill > 0.0 { self.form.fill } else { 1.0 };
        let c = rot * ((lo + hi) * 0.5 * t.scale) + t.position;
        WorldSphere { center: c, radius: (hi - lo).length() * 0.5 * fill * t.scale }
    }
}

/// Bytes of one plant while it is scattered (transform, species, sphere).
const PLANT_BYTES: usize = std::mem::size_of::<(Transform, SpeciesId, WorldSphere)>();

/// A plant population: entities with [`Transform`], [`SpeciesId`] and [`WorldSphere`].
pub struct Population {
    /// The ECS world.
    pub world: hecs::World,
    /// Species, indexed by [`SpeciesId`].
    pub species: Vec<SpeciesInfo>,
}

impl Population {
    /// An empty population of these species.
    pub fn new(species: Vec<SpeciesInfo>) -> Self {
        Self { world: hecs::World::new(), species }
    }

    /// Plants a batch (an inventory, say): spawned in spatial order like [`Population::scatter`].
    pub fn plant_batch(
        &mut self,
        plants: Vec<(Transform, SpeciesId)>,
        terrain: &Terrain,
    ) -> Result<(), PopulationError> {
        let mut batch = Vec::new();
        batch
            .try_reserve_exact(plants.len())
            .map_err(|_| PopulationError::Invalid(format!("{} plants do not fit in memory", plants.len())))?;
        for (t, id) in plants {
            let info = self
                .species
                .get(id.0 as usize)
                .ok_or_else(|| PopulationError::Invalid(format!("species {} of {}", id.0, self.species.len())))?;
            batch.push((t, id, info.world_sphere(&t)));
        }
        sort_spatially(&mut batch, terrain);
        self.world.spawn_batch(batch);
        Ok(())
    }

    /// Scatters `count` plants uniformly over the terrain (`margin` metres in from its edge),
    /// picking species by weight, with random yaw and scale; deterministic for a seed.
    pub fn scatter(&mut self, terrain: &Terrain, count: usize, margin: f32, seed: u64) -> Result<(), PopulationError> {
        self.scatter_clear(terrain, count, margin, seed, None)
    }

    /// [`Population::scatter`] keeping trunks out of `corridor` (positions inside it are drawn
    /// again, at most 64 times, so that a corridor covering the terrain cannot hang).
    pub fn scatter_clear(
        &mut self,
        terrain: &Terrain,
        count: usize,
        margin: f32,
        seed: u64,
        corridor: Option<&crate::corridor::Corridor>,
    ) -> Result<(), PopulationError> {
        let total: f32 = self.species.iter().map(|s| s.weight.max(0.0)).sum();
        if self.species.is_empty() || !(total > 0.0 && total.is_finite()) {
            return Err(PopulationError::Invalid("species weights must be positive and finite".into()));
        }
        let half = (terrain.half_extent() - Vec2::splat(margin)).max(Vec2::ZERO);
        let mut rng = Pcg64Mcg::seed_from_u64(seed);
        // Asked of the allocator, so that a count the machine cannot hold is an error, not an
        // abort.
        let mut batch = Vec::new();
        batch.try_reserve_exact(count).map_err(|_| {
            PopulationError::Invalid(format!("{count} plants do not fit in memory ({} bytes each)", PLANT_BYTES))
        })?;
        for _ in 0..count {
            let mut pick = rng.random::<f32>() * total;
            let mut sid = self.species.len() - 1;
            for (i, s) in self.species.iter().enumerate() {
                if pick < s.weight.max(0.0) {
                    sid = i;
                    break;
                }
                pick -= s.weight.max(0.0);
            }
            let mut p =
                terrain.center + Vec2::new(rng.random_range(-half.x..=half.x), rng.random_range(-half.y..=half.y));
            if let Some(c) = corridor {
                for _ in 0..64 {
                    if !c.contains(p) {
                        break;
                    }
                    p = terrain.center
                        + Vec2::new(rng.random_range(-half.x..=half.x), rng.random_range(-half.y..=half.y));
                }
            }
            let info = &self.species[sid];
            let (lo, hi) = info.scale_range;
            let scale = if hi > lo { rng.random_range(lo..hi) } else { lo };
            let t = Transform {
                position: Vec3::new(p.x, terrain.height(p.x, p.y), p.y),
                yaw: rng.random_range(0.0..std::f32::consts::TAU),
                scale,
                shape: Shape::UNIFORM,
            };
            batch.push((t, SpeciesId::from_index(sid)?, info.world_sphere(&t)));
        }
        sort_spatially(&mut batch, terrain);
        self.world.spawn_batch(batch);
        Ok(())
    }

    /// Plants one plant of species `id` (a planner's edit); returns its entity.
    pub fn plant(&mut self, id: SpeciesId, t: Transform) -> Result<hecs::Entity, PopulationError> {
        let info = self
            .species
            .get(id.0 as usize)
            .ok_or_else(|| PopulationError::Invalid(format!("species {} does not exist", id.0)))?;
        if !(t.position.is_finite() && t.yaw.is_finite() && t.scale.is_finite() && t.scale > 0.0) {
            return Err(PopulationError::Invalid("plant transform must be finite with a positive scale".into()));
        }
        let w = info.world_sphere(&t);
        Ok(self.world.spawn((t, id, w)))
    }

    /// Number of plants.
    pub fn len(&self) -> usize {
        self.world.len() as usize
    }

    /// Whether there are no plants.
    pub fn is_empty(&self) -> bool {
        self.world.is_empty()
    }
}

/// Sorts plants into Morton order of position: neighbours in space become neighbours in
/// memory, so culling and LOD walk the ECS columns with few cache misses.
fn sort_spatially(batch: &mut [(Transform, SpeciesId, WorldSphere)], terrain: &Terrain) {
    let (c, size) = (terrain.center, terrain.size);
    let morton = |p: Vec3| {
        let q = |v: f32, c: f32| ((v - c + size) / (size * 2.0) * 65535.0).clamp(0.0, 65535.0) as u32;
        spread(q(p.x, c.x)) | (spread(q(p.z, c.y)) << 1)
    };
    batch.sort_by_cached_key(|(t, _, _)| morton(t.position));
}
