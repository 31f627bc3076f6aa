use std::sync::Arc;

use glam::{Vec2, Vec3};

use super::*;
use crate::camera::Camera;
use crate::terrain::Terrain;

pub(crate) fn meadow() -> CoverParams {
    CoverParams {
        name: "meadow".into(),
        density: 3000.0,
        height: (0.2, 0.5),
        width: 0.006,
        bend: 0.3,
        base_color: [0.05, 0.1, 0.02],
        tip_color: [0.2, 0.35, 0.08],
        color_variation: 0.3,
        clumping: 0.3,
        row_spacing: 0.0,
        accept: 1.0,
    }
}

fn none() -> CoverParams {
    CoverParams { name: "none".into(), density: 0.0, accept: 0.0, ..meadow() }
}

fn lawn() -> CoverParams {
    CoverParams { name: "lawn".into(), density: 1500.0, height: (0.03, 0.06), clumping: 0.0, ..meadow() }
}

/// Meadow west of x = 0, lawn east of it, nothing in a disc of 1.5 m around (10, 10).
struct Halves;

impl CoverField for Halves {
    fn cover_at(&self, p: Vec2) -> u8 {
        if p.distance(Vec2::new(10.0, 10.0)) < 1.5 {
            NO_COVER
        } else if p.x < 0.0 {
            1
        } else {
            2
        }
    }
}

fn cover(trunks: TrunkGrid) -> GroundCover {
    GroundCover::new(vec![none(), meadow(), lawn()], Arc::new(Halves), trunks, 7).unwrap()
}

fn flat() -> Terrain {
    Terrain::hills(200.0, 0.0, 1, Vec2::ZERO)
}

#[test]
fn a_tile_gives_the_same_blades_bit_for_bit_in_any_order() {
    let t = Terrain::hills(200.0, 3.0, 1, Vec2::ZERO);
    let mut a = cover(TrunkGrid::default());
    let first = a.blades(&t, (3, -2));
    let _ = a.blades(&t, (0, 0));
    let mut b = cover(TrunkGrid::default());
    let _ = b.blades(&t, (-5, 4));
    let _ = b.blades(&t, (0, 0));
    let again = b.blades(&t, (3, -2));
    assert!(!first.is_empty());
    assert_eq!(first.len(), again.len());
    for (x, y) in first.iter().zip(&again) {
        assert_eq!(x.base.to_array().map(f32::to_bits), y.base.to_array().map(f32::to_bits));
        assert_eq!((x.height.to_bits(), x.yaw.to_bits(), x.rank), (y.height.to_bits(), y.yaw.to_bits(), y.rank));
    }
    // Another tile and another seed give other blades.
    let other = a.blades(&t, (4, -2));
    assert_ne!(first[0].base, other[0].base);
}

#[test]
fn density_is_within_5_percent_over_a_10_m_square() {
    let t = flat();
    for (cover_index, x0, want) in [(1u8, -40.0f32, 3000.0f32), (2, 40.0, 1500.0)] {
        let mut g = cover(TrunkGrid::default());
        // A 10 × 10 m square not aligned with the tiles.
        let (lo, hi) = (Vec2::new(x0 + 1.0, 21.0), Vec2::new(x0 + 11.0, 31.0));
        let mut n = 0usize;
        for iz in (lo.y / TILE_SIZE).floor() as i32..=(hi.y / TILE_SIZE).floor() as i32 {
            for ix in (lo.x / TILE_SIZE).floor() as i32..=(hi.x / TILE_SIZE).floor() as i32 {
                for b in g.blades(&t, (ix, iz)) {
                    let p = Vec2::new(b.base.x, b.base.z);
                    if p.cmpge(lo).all() && p.cmplt(hi).all() {
                        assert_eq!(b.cover, cover_index);
                        n += 1;
                    }
                }
            }
        }
        let got = n as f32 / 100.0;
        assert!((got / want - 1.0).abs() < 0.05, "cover {cover_index}: {got} blades/m², want {want}");
    }
}

#[test]
fn no_blades_where_the_cover_is_none_or_under_trunks() {
    let t = flat();
    let mut trunks = TrunkGrid::default();
    trunks.add(Vec2::new(-21.0, 5.0), 0.4);
    trunks.add(Vec2::new(-20.2, 4.1), 0.25);
    let mut g = cover(trunks);
    let mut seen = 0;
    for key in [(2, 2), (1, 2), (2, 1), (-6, 1), (-5, 1)] {
        for b in g.blades(&t, key) {
            let p = Vec2::new(b.base.x, b.base.z);
            assert!(p.distance(Vec2::new(10.0, 10.0)) >= 1.5 - 0.25 * 1.5, "blade in the hole at {p}");
            assert!(p.distance(Vec2::new(-21.0, 5.0)) >= 0.4, "blade under a trunk at {p}");
            assert!(p.distance(Vec2::new(-20.2, 4.1)) >= 0.25, "blade under a trunk at {p}");
            seen += 1;
        }
    }
    assert!(seen > 10_000);
    // The hole's cells (25 cm) hold no blade at all.
    let tile = g.tile(&t, (2, 2));
    for b in g.blades(&t, (2, 2)) {
        let l = Vec2::new(b.base.x, b.base.z) - tile.origin;
        let c = (l / TILE_SIZE * COVER_GRID as f32).floor();
        assert_ne!(tile.covers[c.y as usize * COVER_GRID + c.x as usize], NO_COVER);
    }
    // Outside the terrain nothing grows.
    assert!(g.blades(&t, (40, 0)).is_empty());
}

#[test]
fn blades_stand_on_the_ground() {
    let t = Terrain::hills(200.0, 4.0, 3, Vec2::ZERO);
    let mut g = cover(TrunkGrid::default());
    for b in g.blades(&t, (-7, 9)).iter().step_by(97) {
        let h = t.height(b.base.x, b.base.z);
        assert!((b.base.y - h).abs() < 0.01, "{} vs {h}", b.base.y);
        assert!(b.height >= 0.2 && b.height <= 0.5);
    }
}

fn walker() -> Camera {
    Camera {
        eye: Vec3::new(-30.0, 1.7, 60.0),
        target: Vec3::new(-30.0, 0.5, 0.0),
        fov_y_deg: 60.0,
        aspect: 16.0 / 9.0,
        near: 0.1,
        far: 600.0,
    }
}

#[test]
fn blades_per_distance_band_fall_off_monotonically() {
    let t = flat();
    let mut g = cover(TrunkGrid::default());
    let cam = walker();
    let mut draws = GroundDraws::default();
    g.select(&t, &cam, &mut draws);
    assert!(!draws.clamped);
    let f = draws.frame;
    // Blades drawn per m² of ground, in rings of 5 m.
    let mut drawn = [0f64; 10];
    for td in &draws.tiles {
        for k in 0..td.evaluate {
            if let Some(b) = blade(&td.tile, g.covers(), k) {
                let d = (b.base - cam.eye).length();
                if band(d, b.rank, g.covers()[b.cover as usize].width, &f) != Band::None && d < 50.0 {
                    drawn[(d / 5.0) as usize] += 1.0;
                }
            }
        }
        // Nothing past the evaluated prefix would be drawn.
        for k in td.evaluate..(td.evaluate + 200).min(f.candidates) {
            if let Some(b) = blade(&td.tile, g.covers(), k) {
                let d = (b.base - cam.eye).length();
                assert_eq!(band(d, b.rank, g.covers()[b.cover as usize].width, &f), Band::None, "rank {k} at {d} m");
            }
        }
    }
    // Per ring, divided by the ring's area in the view (a wedge grows with distance).
    let density: Vec<f64> = drawn.iter().enumerate().skip(1).map(|(i, n)| n / (i as f64 + 0.5)).collect();
    for w in density.windows(2) {
        assert!(w[1] <= w[0] * 1.05, "{density:?}");
    }
    assert!(density[0] > density[8] * 5.0, "{density:?}");
}

#[test]
fn the_bands_hand_over_at_their_distances() {
    let f = GroundFrame {
        polygon_distance: 4.0,
        line_distance: 50.0,
        pixel_angle: 0.0032,
        line_px: 1.0,
        thin: 1.0,
        candidates: 48_000,
        coverage: true,
    };
    assert_eq!(band(3.9, 47_999, 0.006, &f), Band::Polygon);
    assert_eq!(band(4.1, 0, 0.006, &f), Band::Line);
    assert_eq!(band(50.0, 0, 0.006, &f), Band::None);
    // Thinning is a prefix: the share drawn falls with distance.
    let share = |d: f32| (0..f.candidates).filter(|&k| band(d, k, 0.006, &f) == Band::Line).count();
    let s: Vec<usize> = [5.0, 10.0, 20.0, 30.0, 40.0, 45.0, 49.0].iter().map(|&d| share(d)).collect();
    assert!(s.windows(2).all(|w| w[1] < w[0]), "{s:?}");
    // A line stands for (its width / the blade's width) blades.
    let px = 0.006 / (10.0 * 0.0032);
    assert!((s[1] as f32 / 48_000.0 - px).abs() < 1e-3);
}

#[test]
fn over_the_budget_blades_thin_evenly_with_a_flag_never_an_abort() {
    let t = flat();
    let mut g = cover(TrunkGrid::default());
    g.settings.budget = 50_000;
    let mut draws = GroundDraws::default();
    g.select(&t, &walker(), &mut draws);
    assert!(draws.clamped);
    assert!(draws.frame.thin < 1.0 && draws.frame.thin > 0.0);
    assert!(draws.evaluated() <= 50_000 + draws.tiles.len() as u64);
    let mut wide = cover(TrunkGrid::default());
    let mut all = GroundDraws::default();
    wide.select(&t, &walker(), &mut all);
    assert!(!all.clamped && all.evaluated() > 50_000);
}

#[test]
fn bad_cover_values_are_errors_naming_the_cover() {
    for (bad, word) in [
        (CoverParams { density: 0.0, ..meadow() }, "density"),
        (CoverParams { height: (0.5, 0.2), ..meadow() }, "height"),
        (CoverParams { width: f32::NAN, ..meadow() }, "width"),
        (CoverParams { clumping: 2.0, ..meadow() }, "clumping"),
    ] {
        let e = GroundCover::new(vec![none(), bad], Arc::new(UniformCover(1)), TrunkGrid::default(), 1).unwrap_err();
        let msg = e.to_string();
        assert!(msg.contains("meadow") && msg.contains(word), "{msg}");
    }
}
