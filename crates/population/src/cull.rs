//! Frustum culling: an obvhs BVH over the plants' bounding spheres with our own frustum
//! traversal (obvhs has none), and the brute-force loops it is measured against.
//!
//! The result is exactly the set of plants whose sphere is not entirely outside any plane
//! ([`Frustum::intersects_sphere`]): nodes are only rejected or accepted whole when they are
//! clear of every plane by a margin, and everything in between is decided by the exact test.

use glam::{Vec3, Vec4};
use hecs::Entity;
use obvhs::aabb::Aabb;
use obvhs::bvh2::Bvh2;
use rayon::prelude::*;

use crate::camera::Frustum;
use crate::world::{Population, SpeciesId, Transform, WorldSphere};

/// A removed slot's sphere: NaN fails every test.
const FREE: Vec4 = Vec4::new(f32::NAN, f32::NAN, f32::NAN, f32::NAN);
const INVALID: u32 = u32::MAX;

/// Dense per-plant data mirrored from the ECS for the hot loops, plus the BVH over it.
/// Slots are stable while a plant lives; felled plants free their slot for the next planting.
pub struct PlantIndex {
    bvh: Bvh2,
    /// Slot → sphere (centre, radius).
    spheres: Vec<Vec4>,
    /// Slot → entity.
    entities: Vec<Entity>,
    /// Entity id → slot.
    slot_of: Vec<u32>,
    free: Vec<u32>,
    /// Counts plantings and fellings, so that caches of the plants (a shadow map) know when
    /// they are stale.
    generation: u64,
}

fn sphere_aabb(s: Vec4) -> Aabb {
    let c = s.truncate();
    let r = Vec3::splat(s.w);
    Aabb::new((c - r).into(), (c + r).into())
}

/// Growth of a box the BVH is built over, as a share of its sphere's radius (at most).
const BUILD_SPREAD: f32 = 0.05;

/// The box a sphere enters the BVH build with: its own box grown unevenly per axis by up to
/// [`BUILD_SPREAD`] of the radius, by a hash of its slot. Plants on one point (an export that
/// put every missing coordinate at one default) then have distinct boxes and centres, and
/// the builder costs what it costs for spread plants, where identical boxes degenerate its
/// merging. Each box still contains its sphere, so the cull is conservative as before and
/// the exact sphere test decides.
fn build_aabb(s: Vec4, slot: u32) -> Aabb {
    let mut h = (slot as u64).wrapping_add(1).wrapping_mul(0x9E37_79B9_7F4A_7C15);
    let mut unit = || {
        h ^= h >> 29;
        h = h.wrapping_mul(0xBF58_476D_1CE4_E5B9);
        h ^= h >> 32;
        (h >> 40) as f32 / (1u64 << 24) as f32
    };
    let g = s.w.max(1e-3) * BUILD_SPREAD;
    let lo = Vec3::new(unit(), unit(), unit()) * g;
    let hi = Vec3::new(unit(), unit(), unit()) * g;
    let (c, r) = (s.truncate(), Vec3::splat(s.w));
    Aabb::new((c - r - lo).into(), (c + r + hi).into())
}

/// Node classification against the planes still in question (bit i: plane i).
enum Class {
    Outside,
    Partial(u8),
}

#[inline]
fn classify(f: &Frustum, min: Vec3, max: Vec3, mask: u8) -> Class {
    let c = (min + max) * 0.5;
    let e = (max - min) * 0.5;
    let mut out_mask = 0u8;
    for (i, p) in f.planes.iter().enumerate() {
        if mask & (1 << i) == 0 {
            continue;
        }
        let n = p.truncate();
        let dist = n.dot(c) + p.w;
        let reach = n.abs().dot(e);
        // Margins keep rounding from deciding: borderline boxes go to the exact test.
        let margin = 1e-4 * (1.0 + p.w.abs() + n.dot(c).abs() + reach);
        if dist + reach < -margin {
            return Class::Outside;
        }
        if dist - reach <= margin {
            out_mask |= 1 << i;
        }
    }
    Class::Partial(out_mask)
}

impl PlantIndex {
    /// Builds the index over every plant of the population.
    pub fn build(pop: &Population) -> Self {
        let mut spheres = Vec::with_capacity(pop.len());
        let mut entities = Vec::with_capacity(pop.len());
        let mut slot_of = Vec::new();
        for (e, w) in pop.world.query::<(Entity, &WorldSphere)>().iter() {
            let slot = spheres.len() as u32;
            spheres.push(w.center.extend(w.radius));
            entities.push(e);
            let id = e.id() as usize;
            if slot_of.len() <= id {
                slot_of.resize(id + 1, INVALID);
            }
            slot_of[id] = slot;
        }
        let aabbs: Vec<Aabb> = spheres.iter().enumerate().map(|(i, &s)| build_aabb(s, i as u32)).collect();
        let bvh = if aabbs.is_empty() {
            Bvh2::default()
        } else {
            let mut t = std::time::Duration::ZERO;
            obvhs::bvh2::builder::build_bvh2(&aabbs, obvhs::BvhBuildParams::fast_build(), &mut t)
        };
        Self { bvh, spheres, entities, slot_of, free: Vec::new(), generation: 0 }
    }

    /// Number of live plants indexed.
    pub fn len(&self) -> usize {
        self.spheres.len() - self.free.len()
    }

    /// Whether no plant is indexed.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Slots in use or free (every slot below this is one or the other).
    pub fn slots(&self) -> u32 {
        self.spheres.len() as u32
    }

    /// The entity in a slot.
    pub fn entity(&self, slot: u32) -> Entity {
        self.entities[slot as usize]
    }

    /// The slot of a planted entity.
    pub fn slot(&self, e: Entity) -> Option<u32> {
        let slot = *self.slot_of.get(e.id() as usize)?;
        (slot != INVALID && self.entities.get(slot as usize) == Some(&e)).then_some(slot)
    }

    /// Sphere (centre, radius) of a slot.
    pub fn sphere(&self, slot: u32) -> Vec4 {
        self.spheres[slot as usize]
    }

    /// Bytes held by the index (BVH nodes and indices, mirrored spheres, slot maps).
    pub fn memory_bytes(&self) -> usize {
        use std::mem::size_of;
        self.bvh.nodes.capacity() * size_of::<obvhs::bvh2::node::Bvh2Node>()
            + self.bvh.primitive_indices.capacity() * 4
            + self.bvh.primitives_to_nodes.capacity() * 4
            + self.bvh.parents.capacity() * 4
            + self.spheres.capacity() * size_of::<Vec4>()
            + self.entities.capacity() * size_of::<Entity>()
            + self.slot_of.capacity() * 4
            + self.free.capacity() * 4
    }

    /// Plants into the population and gives the plant a slot (a free one first): its entity,
    /// sphere and slot. The BVH is the caller's to update.
    fn take_slot(
        &mut self,
        pop: &mut Population,
        species: SpeciesId,
        t: Transform,
    ) -> Result<(Entity, Vec4, u32), crate::error::PopulationError> {
        let e = pop.plant(species, t)?;
        let w = *pop
            .world
            .get::<&WorldSphere>(e)
            .map_err(|_| crate::error::PopulationError::Invalid("planted entity vanished".into()))?;
        let s = w.center.extend(w.radius);
        let slot = match self.free.pop() {
            Some(slot) => {
                self.spheres[slot as usize] = s;
                self.entities[slot as usize] = e;
                slot
            }
            None => {
                self.spheres.push(s);
                self.entities.push(e);
                (self.spheres.len() - 1) as u32
            }
        };
        let id = e.id() as usize;
        if self.slot_of.len() <= id {
            self.slot_of.resize(id + 1, INVALID);
        }
        self.slot_of[id] = slot;
        Ok((e, s, slot))
    }

    /// Plants a plant into the population and the index without rebuilding the BVH.
    pub fn plant(
        &mut self,
        pop: &mut Population,
        species: SpeciesId,
        t: Transform,
    ) -> Result<Entity, crate::error::PopulationError> {
        let (e, s, slot) = self.take_slot(pop, species, t)?;
        self.generation += 1;
        if self.bvh.nodes.is_empty() {
            let generation = self.generation;
            *self = PlantIndex::build(pop);
            self.generation = generation;
        } else {
            self.bvh.insert_primitive(sphere_aabb(s), slot);
        }
        Ok(e)
    }

    /// Plants many plants at once: each takes a slot as [`PlantIndex::plant`] gives it; the
    /// BVH takes them one by one when they are few beside the plants indexed, and is built
    /// again over every live slot (the slots kept) when they are many (a streamed cell's
    /// plants arrive together and near each other, which greedy insertion handles badly).
    ///
    /// With `quiet`, the [`PlantIndex::generation`] stays as it was: a stream's plants arrive
    /// at the edge of its reach, where the last shadow cascade has faded, and must not make
    /// every cached cascade redraw.
    pub fn plant_many(
        &mut self,
        pop: &mut Population,
        plants: &[(SpeciesId, Transform)],
        quiet: bool,
    ) -> Result<Vec<Entity>, crate::error::PopulationError> {
        let generation = self.generation;
        if plants.len() * 16 < self.len() {
            let out = plants.iter().map(|&(s, t)| self.plant(pop, s, t)).collect();
            if quiet {
                self.generation = generation;
            }
            return out;
        }
        let mut out = Vec::with_capacity(plants.len());
        for &(species, t) in plants {
            out.push(self.take_slot(pop, species, t)?.0);
        }
        if !quiet {
            self.generation += 1;
        }
        self.rebuild_bvh();
        Ok(out)
    }

    /// Builds the BVH again over every live slot, keeping the slots: its primitives are the
    /// live slots alone. Free slots entered once as points at one live plant's centre, then
    /// left again; after a stream released cells behind the walker there were thousands,
    /// all at one place, and the build over 75,000 plants took 80–300 ms instead of 23
    /// (the 10 M forest's slowest frames).
    fn rebuild_bvh(&mut self) {
        let live: Vec<u32> =
            (0..self.spheres.len() as u32).filter(|&i| self.spheres[i as usize].w.is_finite()).collect();
        if live.is_empty() {
            self.bvh = Bvh2::default();
            return;
        }
        let aabbs: Vec<Aabb> = live.iter().map(|&slot| build_aabb(self.spheres[slot as usize], slot)).collect();
        let mut t = std::time::Duration::ZERO;
        let mut bvh = obvhs::bvh2::builder::build_bvh2(&aabbs, obvhs::BvhBuildParams::fast_build(), &mut t);
        // The builder numbers primitives by their place in `aabbs`: back to slots, and the
        // map from slots to leaves (insertion and removal read it) over every slot.
        for p in bvh.primitive_indices.iter_mut().filter(|p| **p != obvhs::INVALID) {
            *p = live[*p as usize];
        }
        let mut to_nodes = vec![obvhs::INVALID; self.spheres.len()];
        for (id, node) in bvh.nodes.iter().enumerate().filter(|(_, n)| n.is_leaf()) {
            for k in node.first_index..node.first_index + node.prim_count {
                to_nodes[bvh.primitive_indices[k as usize] as usize] = id as u32;
            }
        }
        bvh.primitives_to_nodes = to_nodes;
        self.bvh = bvh;
    }

    /// Fells a plant: removes it from the population and the index. False if it was not there.
    pub fn fell(&mut self, pop: &mut Population, e: Entity) -> bool {
        let Some(&slot) = self.slot_of.get(e.id() as usize) else { return false };
        if slot == INVALID || self.entities.get(slot as usize) != Some(&e) || pop.world.despawn(e).is_err() {
            return false;
        }
        self.bvh.remove_primitive(slot);
        self.spheres[slot as usize] = FREE;
        self.slot_of[e.id() as usize] = INVALID;
        self.free.push(slot);
        self.generation += 1;
        true
    }

    /// Fells a plant as [`PlantIndex::fell`] does, leaving the generation as it was (a
    /// stream's release behind the walker, beyond every cascade).
    pub fn fell_quietly(&mut self, pop: &mut Population, e: Entity) -> bool {
        let generation = self.generation;
        let felled = self.fell(pop, e);
        self.generation = generation;
        felled
    }

    /// Marks the plants changed without changing them: caches of them (a shadow map) are
    /// drawn again.
    pub fn touch(&mut self) {
        self.generation += 1;
    }

    /// Changes with every planting and felling since the index was built.
    pub fn generation(&self) -> u64 {
        self.generation
    }

    /// Visible slots by BVH traversal, appended to `out` (cleared first).
    pub fn cull(&self, f: &Frustum, out: &mut Vec<u32>) {
        out.clear();
        let nodes = &self.bvh.nodes;
        if nodes.is_empty() || self.is_empty() {
            return;
        }
        let mut stack: Vec<(u32, u8)> = Vec::with_capacity(64);
        stack.push((0, 0x3f));
        while let Some((ni, mask)) = stack.pop() {
            let node = &nodes[ni as usize];
            let (min, max) = (Vec3::from(node.aabb.min), Vec3::from(node.aabb.max));
            let mask = match classify(f, min, max, mask) {
                Class::Outside => continue,
                Class::Partial(m) => m,
            };
            if mask == 0 {
                self.accept_subtree(ni, out);
            } else if node.prim_count > 0 {
                let first = node.first_index as usize;
                for &slot in &self.bvh.primitive_indices[first..first + node.prim_count as usize] {
                    if slot != INVALID {
                        let s = self.spheres[slot as usize];
                        if f.intersects_sphere(s.truncate(), s.w) {
                            out.push(slot);
                        }
                    }
                }
            } else {
                stack.push((node.first_index, mask));
                stack.push((node.first_index + 1, mask));
            }
        }
    }

    /// Every primitive under a node that lies wholly inside the frustum.
    fn accept_subtree(&self, root: u32, out: &mut Vec<u32>) {
        let mut stack = vec![root];
        while let Some(ni) = stack.pop() {
            let node = &self.bvh.nodes[ni as usize];
            if node.prim_count > 0 {
                let first = node.first_index as usize;
                out.extend(
                    self.bvh.primitive_indices[first..first + node.prim_count as usize]
                        .iter()
                        .filter(|&&s| s != INVALID),
                );
            } else {
                stack.push(node.first_index);
                stack.push(node.first_index + 1);
            }
        }
    }

    /// Visible slots by testing every sphere, one thread.
    pub fn cull_brute(&self, f: &Frustum, out: &mut Vec<u32>) {
        out.clear();
        out.extend(
            self.spheres
                .iter()
                .enumerate()
                .filter(|(_, s)| f.intersects_sphere(s.truncate(), s.w))
                .map(|(i, _)| i as u32),
        );
    }

    /// Visible slots by testing every sphere on all cores (what general engines do).
    pub fn cull_brute_parallel(&self, f: &Frustum, out: &mut Vec<u32>) {
        const CHUNK: usize = 16 * 1024;
        let parts: Vec<Vec<u32>> = self
            .spheres
            .par_chunks(CHUNK)
            .enumerate()
            .map(|(c, chunk)| {
                let base = (c * CHUNK) as u32;
                chunk
                    .iter()
                    .enumerate()
                    .filter(|(_, s)| f.intersects_sphere(s.truncate(), s.w))
                    .map(|(i, _)| base + i as u32)
                    .collect()
            })
            .collect();
        out.clear();
        for p in parts {
            out.extend(p);
        }
    }
}
