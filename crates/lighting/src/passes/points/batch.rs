//! A frame's point and line draws: per species and set, instances sorted by prefix length
//! and bucketed by octave, so one draw's vertex count fits all of its instances closely;
//! far cells are one draw each.

use glam::Vec3;
use sylva_population::{FrameDraws, Instance, Representation};

use super::sets::{LodSetsGpu, SetKind};
use crate::gpu_types::GpuLodInstance;

/// What a draw reads: a species' set or a far cell's.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum DrawSet {
    Species(usize, SetKind),
    Cell(u32),
}

/// One draw: a run of instances of one set with one vertex count.
#[derive(Debug, Clone, Copy)]
pub(crate) struct LodDraw {
    pub(crate) set: DrawSet,
    pub(crate) first: u64,
    pub(crate) count: u64,
    pub(crate) max_prefix: u32,
}

impl LodDraw {
    pub(crate) fn is_lines(&self) -> bool {
        matches!(self.set, DrawSet::Species(_, SetKind::Lines))
    }
}

/// Counts of what the draws of one pass hold.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub(crate) struct BatchCounts {
    pub(crate) points: u64,
    pub(crate) lines: u64,
}

fn lod_instance(inst: &Instance, eye: Vec3, (prefix, first): (u32, u32), kind: SetKind) -> GpuLodInstance {
    let c = inst.sphere.center - eye;
    let [m0, m1, m2, m3] = inst.transform.gpu_columns(eye);
    GpuLodInstance {
        m0,
        m1,
        m2,
        m3,
        sphere: [c.x, c.y, c.z, 2.0 * inst.sphere.radius],
        prefix,
        two_sided: (kind == SetKind::Organ) as u32,
        point_scale: if kind == SetKind::Lines { 1.0 } else { inst.point_scale },
        first,
    }
}

/// One instance's draw of a set: points drawn, the instance, the first point read.
type Entry<'a> = (u32, &'a Instance, u32);

/// Appends the draws of `draws` (and of its far cells when `frame` is given: the frame
/// number marks the cells used) to `out`, their instances to `data`.
pub(crate) fn collect(
    sets: &mut LodSetsGpu,
    draws: &FrameDraws,
    eye: Vec3,
    cells_frame: Option<u64>,
    data: &mut Vec<GpuLodInstance>,
    out: &mut Vec<LodDraw>,
) -> BatchCounts {
    let mut counts = BatchCounts::default();
    for (si, sd) in draws.species.iter().enumerate() {
        let Some(species_sets) = sets.species.get(si) else { continue };
        // A fixed order of sets keeps frames deterministic.
        let mut entries: [(SetKind, Vec<Entry>); 3] =
            [(SetKind::Organ, Vec::new()), (SetKind::Stem, Vec::new()), (SetKind::Lines, Vec::new())];
        let organ_len = species_sets.len(SetKind::Organ);
        for rep in [Representation::Mixed, Representation::LinesPoints, Representation::Points] {
            for inst in sd.list(rep) {
                let c = inst.counts;
                if inst.chunks == 0 {
                    entries[0].1.push((c.organ_points, inst, 0));
                } else {
                    // Each chunk drawn gets the plant's share of its own points (rounded so
                    // that all chunks together hold the plant's count: no chunk denser than
                    // the whole), read from the chunked copy after the set.
                    let n = u64::from(c.organ_points.min(organ_len));
                    let at = |start: u32| {
                        (u64::from(start) * n * 2 + u64::from(organ_len)) / (2 * u64::from(organ_len.max(1)))
                    };
                    for (k, ch) in species_sets.organ_chunks.iter().enumerate().take(32) {
                        let count = (at(ch.start + ch.len) - at(ch.start)) as u32;
                        if inst.chunks & (1 << k) != 0 && count > 0 {
                            entries[0].1.push((count.min(ch.len), inst, organ_len + ch.start));
                        }
                    }
                }
                if rep == Representation::LinesPoints {
                    entries[2].1.push((c.lines, inst, 0));
                }
                if rep == Representation::Points {
                    entries[1].1.push((c.stem_points, inst, 0));
                }
            }
        }
        for (kind, mut list) in entries {
            let len = species_sets.len(kind);
            if len == 0 {
                continue;
            }
            list.retain(|(n, ..)| *n > 0);
            // Stable: equal counts keep the population's order.
            list.sort_by_key(|(n, ..)| std::cmp::Reverse(*n));
            let mut i = 0;
            while i < list.len() {
                let max = list[i].0.min(len);
                let octave = 32 - max.leading_zeros();
                let first = data.len() as u64;
                while i < list.len() && 32 - list[i].0.min(len).leading_zeros() == octave {
                    let (n, inst, first) = list[i];
                    let n = n.min(len);
                    data.push(lod_instance(inst, eye, (n, first), kind));
                    if kind == SetKind::Lines {
                        counts.lines += n as u64;
                    } else {
                        counts.points += n as u64;
                    }
                    i += 1;
                }
                let count = data.len() as u64 - first;
                out.push(LodDraw { set: DrawSet::Species(si, kind), first, count, max_prefix: max });
            }
        }
    }
    let Some(frame) = cells_frame else { return counts };
    for cd in &draws.cells {
        let Some((len, origin)) = sets.use_cell(cd.cell, frame) else { continue };
        let n = cd.count.min(len);
        let t = origin - eye;
        // Unshaped (the cell's points are placed already): every column's w is 1.
        let [m0, m1, m2, m3] = glam::Mat4::from_translation(t).to_cols_array_2d().map(|mut c| {
            c[3] = 1.0;
            c
        });
        data.push(GpuLodInstance {
            m0,
            m1,
            m2,
            m3,
            sphere: [t.x, t.y, t.z, 0.0],
            prefix: n,
            two_sided: 1,
            point_scale: cd.point_scale,
            first: 0,
        });
        counts.points += n as u64;
        out.push(LodDraw { set: DrawSet::Cell(cd.cell), first: data.len() as u64 - 1, count: 1, max_prefix: n });
    }
    counts
}
