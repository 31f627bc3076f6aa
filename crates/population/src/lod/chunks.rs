//! Spatial chunks of a species' leaf points, so that a plant partly outside the frame draws
//! only the parts of its crown inside it, at the whole crown's density.
//!
//! A walker's frame cuts the crowns of the trees near it: within 60 m of the eye most of a
//! crown stands above the frame, yet a prefix of the randomly ordered set (Deu02) spreads
//! its points over the whole crown. Thinning the prefix by the share inside would make the
//! visible points large (blobs), keeping it whole draws points nobody sees. So each species'
//! leaf points also exist in a chunked copy: split into [`CHUNK_SLABS`] slabs by height and
//! each slab into 2 × 2 across, every chunk keeping the set's random order among its own
//! points (a prefix of a chunk is a fair sample of the chunk). A chunk inside the view gets
//! the plant's share of its points; one outside gets none.

use glam::{Quat, Vec3};

use super::{Lod, Projector};
use crate::camera::Frustum;
use crate::world::Transform;

/// Height slabs a set is split into (each then into 2 × 2 across): 16 chunks.
pub const CHUNK_SLABS: usize = 4;

/// A chunk of which less than this share passes the crowns in front of it is hidden: a
/// tenth of a whole plant's [`super::HIDDEN_BELOW`]. Chunks of the crowns seen through the
/// gaps between nearer ones are where a walker's frame spends most of its points, and the
/// coverage grid's statistical crowns (bins of 5 pixels) are too coarse for those gaps: at
/// the plants' 4 %, the 1 M forest's frames lost 0.02 of FLIP against the frames without
/// occlusion; at 0.4 % they keep half the points the frame would draw without it.
pub const CHUNK_HIDDEN_BELOW: f32 = 0.004;

/// Sets with fewer points than this stay one chunk (nothing worth culling).
const MIN_CHUNKED_POINTS: usize = 256;

/// One chunk of a chunked leaf set: points `start..start + len` of the chunked copy, whose
/// positions (model space, unshaped) lie in `lo..hi`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PointChunk {
    /// First point in the chunked copy.
    pub start: u32,
    /// Points in the chunk.
    pub len: u32,
    /// Lowest corner of its points' positions.
    pub lo: Vec3,
    /// Highest corner.
    pub hi: Vec3,
}

/// The chunked copy of a randomly ordered set: `order[i]` is the set's index of the copy's
/// point `i`; chunks list their runs of the copy in order. Deterministic (it depends on the
/// positions only), so the renderer's copy and the LOD's boxes agree.
pub fn chunk_points(positions: &[Vec3]) -> (Vec<u32>, Vec<PointChunk>) {
    let n = positions.len();
    let all: Vec<u32> = (0..n as u32).collect();
    let groups = if n < MIN_CHUNKED_POINTS {
        vec![all]
    } else {
        let key = |axis: usize| move |i: &u32| positions[*i as usize][axis];
        split(all, CHUNK_SLABS, key(1))
            .into_iter()
            .flat_map(|slab| split(slab, 2, key(0)))
            .flat_map(|column| split(column, 2, key(2)))
            .collect()
    };
    let mut order = Vec::with_capacity(n);
    let mut chunks = Vec::with_capacity(groups.len());
    for mut g in groups.into_iter().filter(|g| !g.is_empty()) {
        // The set's own order within the chunk: it is random, so prefixes stay fair samples.
        g.sort_unstable();
        let (lo, hi) = g
            .iter()
            .map(|&i| positions[i as usize])
            .fold((Vec3::splat(f32::INFINITY), Vec3::splat(f32::NEG_INFINITY)), |(lo, hi), p| (lo.min(p), hi.max(p)));
        chunks.push(PointChunk { start: order.len() as u32, len: g.len() as u32, lo, hi });
        order.extend(g);
    }
    (order, chunks)
}

/// Splits indices into `parts` runs of (nearly) equal count along `key`.
fn split(mut idx: Vec<u32>, parts: usize, key: impl Fn(&u32) -> f32) -> Vec<Vec<u32>> {
    idx.sort_by(|a, b| key(a).total_cmp(&key(b)).then(a.cmp(b)));
    let n = idx.len();
    let mut out = Vec::with_capacity(parts);
    for k in (0..parts).rev() {
        let at = n * k / parts;
        out.push(idx.split_off(at));
    }
    out.reverse();
    out
}

/// The world boxes (lowest, highest corner) of a plant's chunks under `t` (the form's
/// crown base `knee`), each grown by `margin` metres (the drawn points' half size).
pub fn chunk_boxes<'a>(
    chunks: &'a [PointChunk],
    knee: f32,
    t: &'a Transform,
    margin: f32,
) -> impl Iterator<Item = (Vec3, Vec3)> + 'a {
    let warp = t.shape.warper(knee);
    let rot = Quat::from_rotation_y(t.yaw);
    // |R| of a turn about y, for the box's half extents.
    let (s, c) = t.yaw.sin_cos();
    let (s, c) = (s.abs(), c.abs());
    chunks.iter().map(move |ch| {
        // The warp is monotone along each axis (heights by the bole and crown factors,
        // across by the crown's width), so the warped corners bound the warped points.
        let (lo, hi) = (warp.warp(ch.lo, Vec3::ZERO, true), warp.warp(ch.hi, Vec3::ZERO, true));
        let centre = rot * ((lo + hi) * 0.5 * t.scale) + t.position;
        let h = (hi - lo) * 0.5 * t.scale;
        let half = Vec3::new(c * h.x + s * h.z, h.y, s * h.x + c * h.z) + Vec3::splat(margin);
        (centre - half, centre + half)
    })
}

impl Lod {
    /// The chunks of a plant (under `t`, its form's crown base `knee`, points of half size
    /// `margin`) to draw: those whose boxes meet the frustum and pass more than
    /// [`CHUNK_HIDDEN_BELOW`] through the crowns drawn so far.
    pub(super) fn chunks_shown(
        &self,
        chunks: &[PointChunk],
        (knee, t, margin): (f32, &Transform, f32),
        frustum: &Frustum,
        proj: &Projector,
    ) -> u32 {
        let mut mask = 0u32;
        for (k, (lo, hi)) in chunk_boxes(chunks, knee, t, margin).enumerate().take(32) {
            let hidden = || proj.aabb(lo, hi).is_some_and(|r| self.coverage.passing(&r) < CHUNK_HIDDEN_BELOW);
            if frustum.intersects_aabb(lo, hi) && !hidden() {
                mask |= 1 << k;
            }
        }
        mask
    }
}

/// Mask of every chunk of a list (the first 32).
pub fn all_chunks(chunks: &[PointChunk]) -> u32 {
    match chunks.len() {
        0 => 0,
        n if n >= 32 => u32::MAX,
        n => (1u32 << n) - 1,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::camera::Camera;

    fn cloud(n: usize) -> Vec<Vec3> {
        // A deterministic scatter over a crown-like box, in no spatial order.
        (0..n)
            .map(|i| {
                let f = |k: u32| {
                    ((i as u32).wrapping_mul(2_654_435_761).wrapping_add(k * 40_503) % 10_007) as f32 / 10_007.0
                };
                Vec3::new(f(1) * 4.0 - 2.0, 5.0 + f(2) * 10.0, f(3) * 4.0 - 2.0)
            })
            .collect()
    }

    #[test]
    fn chunks_partition_the_set_each_in_its_order_and_box() {
        let pts = cloud(4000);
        let (order, chunks) = chunk_points(&pts);
        assert_eq!(chunks.len(), CHUNK_SLABS * 4);
        let mut seen = order.clone();
        seen.sort_unstable();
        assert_eq!(seen, (0..4000).collect::<Vec<u32>>(), "a permutation");
        let mut next = 0;
        for c in &chunks {
            assert_eq!(c.start, next);
            next += c.len;
            let run = &order[c.start as usize..(c.start + c.len) as usize];
            assert!(run.windows(2).all(|w| w[0] < w[1]), "the set's order within a chunk");
            assert!(run.iter().all(|&i| pts[i as usize].cmpge(c.lo).all() && pts[i as usize].cmple(c.hi).all()));
            assert!((c.len as i32 - 250).abs() <= 1, "equal counts: {}", c.len);
        }
        // The slabs stack: the first chunks lie lowest.
        assert!(chunks[0].hi.y <= chunks[15].lo.y);
        // Deterministic, and a small set stays one chunk.
        assert_eq!(chunk_points(&pts), (order, chunks));
        let (o, c) = chunk_points(&pts[..100]);
        assert_eq!((o.len(), c.len()), (100, 1));
        assert_eq!(chunk_points(&[]).1.len(), 0);
    }

    #[test]
    fn a_crown_above_the_frame_shows_only_its_low_chunks() {
        let pts = cloud(4000);
        let (_, chunks) = chunk_points(&pts);
        // A walker 12 m from the stem looking level: the frame's top reaches about 8.6 m there.
        let cam = Camera {
            eye: Vec3::new(0.0, 1.7, 12.0),
            target: Vec3::new(0.0, 1.7, 0.0),
            fov_y_deg: 60.0,
            aspect: 16.0 / 9.0,
            near: 0.1,
            far: 500.0,
        };
        let t = Transform::uniform(Vec3::ZERO, 0.7, 1.0);
        let frustum = cam.frustum();
        let in_view = |t: &Transform| {
            chunk_boxes(&chunks, 4.0, t, 0.0)
                .enumerate()
                .filter(|(_, (lo, hi))| frustum.intersects_aabb(*lo, *hi))
                .fold(0u32, |m, (k, _)| m | 1 << k)
        };
        let mask = in_view(&t);
        for (k, c) in chunks.iter().enumerate() {
            let shown = mask & (1 << k) != 0;
            if c.hi.y < 7.0 {
                assert!(shown, "chunk {k} low in the frame");
            }
            if c.lo.y > 10.0 {
                assert!(!shown, "chunk {k} above the frame");
            }
        }
        // Scaled twice as tall the whole crown lies above.
        let tall = Transform::uniform(Vec3::new(0.0, 6.0, 0.0), 0.0, 2.0);
        assert_eq!(in_view(&tall), 0);
        assert_eq!(all_chunks(&chunks), 0xffff);
    }
}
