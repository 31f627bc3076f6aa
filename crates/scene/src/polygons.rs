//! Polygon checks and operations for vegetation areas that must stay fast on large inputs (a
//! stand of a million vertices): validity (no ring crossing itself or another, holes inside
//! their shell) through a grid of edge buckets instead of testing every pair of edges,
//! clipping to the terrain, and point-in-polygon queries in O(log n) (geo's monotone
//! subdivision, which needs the valid polygons checked here).

use anyhow::{Result, bail};
use geo::{BooleanOps, Coord, Intersects, LineString, MonotonicPolygons, MultiPolygon, Polygon, Rect};

/// Edges of all rings of a polygon, each as (ring, index of its first point).
type Edge = (usize, usize);

fn orient(a: Coord<f64>, b: Coord<f64>, c: Coord<f64>) -> f64 {
    (b.x - a.x) * (c.y - a.y) - (b.y - a.y) * (c.x - a.x)
}

fn on_segment(a: Coord<f64>, b: Coord<f64>, p: Coord<f64>) -> bool {
    p.x >= a.x.min(b.x) && p.x <= a.x.max(b.x) && p.y >= a.y.min(b.y) && p.y <= a.y.max(b.y)
}

/// Whether segments `ab` and `cd` share more than the endpoints they may have in common:
/// a proper crossing, a touch in the middle of one, or a collinear overlap.
fn conflict(a: Coord<f64>, b: Coord<f64>, c: Coord<f64>, d: Coord<f64>) -> bool {
    if (a == c && b == d) || (a == d && b == c) {
        return true;
    }
    let (d1, d2, d3, d4) = (orient(c, d, a), orient(c, d, b), orient(a, b, c), orient(a, b, d));
    if ((d1 > 0.0 && d2 < 0.0) || (d1 < 0.0 && d2 > 0.0)) && ((d3 > 0.0 && d4 < 0.0) || (d3 < 0.0 && d4 > 0.0)) {
        return true;
    }
    let shared = |p: Coord<f64>| p == c || p == d;
    let touches = |o: f64, p: Coord<f64>, s: Coord<f64>, e: Coord<f64>, end_shared: bool| {
        o == 0.0 && on_segment(s, e, p) && !end_shared
    };
    // A point of one segment lying on the other, unless it is an endpoint both share.
    if touches(d1, a, c, d, shared(a)) || touches(d2, b, c, d, shared(b)) {
        return true;
    }
    let shared_ab = |p: Coord<f64>| p == a || p == b;
    if touches(d3, c, a, b, shared_ab(c)) || touches(d4, d, a, b, shared_ab(d)) {
        return true;
    }
    // Collinear segments meeting at a shared endpoint but doubling back (a spike).
    if d1 == 0.0 && d2 == 0.0 {
        let overlap = |p: Coord<f64>, s: Coord<f64>, e: Coord<f64>| on_segment(s, e, p) && p != s && p != e;
        return overlap(a, c, d) || overlap(b, c, d) || overlap(c, a, b) || overlap(d, a, b);
    }
    false
}

/// Whether neighbouring edges `ab` and `cd` (sharing a point) run back along each other: a
/// spike of zero width.
fn doubles_back(a: Coord<f64>, b: Coord<f64>, c: Coord<f64>, d: Coord<f64>) -> bool {
    let (s, p, q) = if b == c {
        (b, a, d)
    } else if a == d {
        (a, b, c)
    } else if a == c {
        (a, b, d)
    } else {
        (b, a, c)
    };
    let (u, v) = (p - s, q - s);
    u.x * v.y - u.y * v.x == 0.0 && u.x * v.x + u.y * v.y > 0.0
}

/// Why a polygon is invalid, if it is: a ring that crosses itself or another ring, a hole
/// that is not inside its shell, a non-finite coordinate. `what` names the part.
pub fn invalid_reason(poly: &Polygon<f64>) -> Option<String> {
    let rings: Vec<&LineString<f64>> = std::iter::once(poly.exterior()).chain(poly.interiors()).collect();
    let name = |r: usize| if r == 0 { "the outer ring".to_string() } else { format!("hole {r}") };
    for (r, ring) in rings.iter().enumerate() {
        if ring.0.iter().any(|c| !c.x.is_finite() || !c.y.is_finite()) {
            return Some(format!("{} has a non-finite coordinate", name(r)));
        }
        let mut distinct = ring.0.clone();
        distinct.dedup();
        if distinct.len() < 4 {
            return Some(format!("{} has fewer than 3 distinct points", name(r)));
        }
    }
    let edges: Vec<Edge> = rings
        .iter()
        .enumerate()
        .flat_map(|(r, ring)| (0..ring.0.len().saturating_sub(1)).map(move |i| (r, i)))
        .collect();
    let seg = |(r, i): Edge| (rings[r].0[i], rings[r].0[i + 1]);
    let bounds = geo::BoundingRect::bounding_rect(poly)?;
    // Cells about twice the mean edge length; each edge is entered into the cells it passes
    // through (not its box), so a cell holds a few edges and the entries number about the
    // perimeter over the cell size, whatever the edges' lengths.
    let perimeter: f64 = edges
        .iter()
        .map(|&e| {
            let (a, b) = seg(e);
            (b - a).x.hypot((b - a).y)
        })
        .sum();
    let extent = bounds.width().max(bounds.height()).max(1e-9);
    let size = (2.0 * perimeter / edges.len().max(1) as f64).max(extent * 1e-9).max(1e-12);
    let cell = |c: Coord<f64>| {
        let i = ((c.x - bounds.min().x) / size).clamp(0.0, u32::MAX as f64) as u64;
        let j = ((c.y - bounds.min().y) / size).clamp(0.0, u32::MAX as f64) as u64;
        (i, j)
    };
    let mut entries: Vec<(u64, u32)> = Vec::with_capacity(edges.len() * 3);
    for (k, &e) in edges.iter().enumerate() {
        let (a, b) = seg(e);
        let steps = (((b - a).x.hypot((b - a).y) / size) * 4.0).ceil().min(1e7) as usize + 1;
        let mut last: Option<(u64, u64)> = None;
        for s in 0..=steps {
            let t = s as f64 / steps as f64;
            let here = cell(a + (b - a) * t);
            if let Some(prev) = last {
                if prev == here {
                    continue;
                }
                // A diagonal step: the two cells beside the corner too.
                if prev.0 != here.0 && prev.1 != here.1 {
                    entries.push((prev.0 << 32 | here.1, k as u32));
                    entries.push((here.0 << 32 | prev.1, k as u32));
                }
            }
            entries.push((here.0 << 32 | here.1, k as u32));
            last = Some(here);
        }
    }
    entries.sort_unstable();
    entries.dedup();
    let buckets = entries.chunk_by(|x, y| x.0 == y.0).map(|c| c.iter().map(|e| e.1).collect::<Vec<u32>>());
    let adjacent = |(r1, i1): Edge, (r2, i2): Edge| {
        let n = rings[r1].0.len() - 1;
        r1 == r2 && (i1 + 1 == i2 || i2 + 1 == i1 || (i1 == 0 && i2 == n - 1) || (i2 == 0 && i1 == n - 1))
    };
    for bucket in buckets {
        for (x, &p) in bucket.iter().enumerate() {
            for &q in &bucket[x + 1..] {
                let (e, f) = (edges[p as usize], edges[q as usize]);
                let ((a, b), (c, d)) = (seg(e), seg(f));
                let hit = if adjacent(e, f) { doubles_back(a, b, c, d) } else { conflict(a, b, c, d) };
                if hit {
                    return Some(if e.0 == f.0 {
                        format!("{} crosses itself (edges {} and {})", name(e.0), e.1, f.1)
                    } else {
                        format!("{} and {} cross", name(e.0), name(f.0))
                    });
                }
            }
        }
    }
    // No ring crosses another: a hole is inside its shell if one of its points is.
    let shell = Polygon::new(poly.exterior().clone(), Vec::new());
    for (k, hole) in poly.interiors().iter().enumerate() {
        let inside = hole.0.iter().find(|c| !shell.exterior().0.contains(c)).is_none_or(|c| shell.intersects(c));
        if !inside {
            return Some(format!("hole {} lies outside the outer ring", k + 1));
        }
    }
    None
}

/// The part of `shape` inside `rect`.
pub fn clip(shape: &MultiPolygon<f64>, rect: Rect<f64>) -> MultiPolygon<f64> {
    shape.intersection(&MultiPolygon::new(vec![rect.to_polygon()]))
}

/// A shape prepared for many point-in-polygon queries (valid polygons only).
pub struct Inside(Vec<MonotonicPolygons<f64>>);

impl Inside {
    /// Prepares each part of `shape`.
    pub fn new(shape: &MultiPolygon<f64>) -> Inside {
        Inside(shape.0.iter().map(|p| MonotonicPolygons::from(p.clone())).collect())
    }

    /// Whether part `part` holds `(x, y)` (its boundary included).
    pub fn part_contains(&self, part: usize, x: f64, y: f64) -> bool {
        self.0.get(part).is_some_and(|m| m.intersects(&Coord { x, y }))
    }
}

/// Checks every part of a stand, and that no two parts overlap (their area would count
/// twice).
pub fn check_valid(shape: &MultiPolygon<f64>) -> Result<()> {
    for (k, p) in shape.0.iter().enumerate() {
        if let Some(why) = invalid_reason(p) {
            let part = if shape.0.len() > 1 { format!("part {k}: ") } else { String::new() };
            bail!("invalid polygon: {part}{why} (repair it, e.g. ogr2ogr -makevalid)");
        }
    }
    let boxes: Vec<Option<Rect<f64>>> = shape.0.iter().map(geo::BoundingRect::bounding_rect).collect();
    for i in 0..shape.0.len() {
        for j in i + 1..shape.0.len() {
            let (Some(a), Some(b)) = (boxes[i], boxes[j]) else { continue };
            if a.max().x < b.min().x || b.max().x < a.min().x || a.max().y < b.min().y || b.max().y < a.min().y {
                continue;
            }
            let common = geo::Area::unsigned_area(&shape.0[i].intersection(&shape.0[j]));
            let smaller = geo::Area::unsigned_area(&shape.0[i]).min(geo::Area::unsigned_area(&shape.0[j]));
            if common > 1e-9 * smaller.max(1e-9) {
                bail!(
                    "invalid multipolygon: parts {i} and {j} overlap by {common:.2} m² (dissolve them, e.g. ogr2ogr -explodecollections then a union)"
                );
            }
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use geo::polygon;

    #[test]
    fn bow_ties_spikes_and_holes_outside_are_invalid() {
        let square = polygon![(x: 0., y: 0.), (x: 4., y: 0.), (x: 4., y: 4.), (x: 0., y: 4.), (x: 0., y: 0.)];
        assert_eq!(invalid_reason(&square), None);
        let bow_tie = polygon![(x: 0., y: 0.), (x: 4., y: 4.), (x: 4., y: 0.), (x: 0., y: 4.), (x: 0., y: 0.)];
        assert!(invalid_reason(&bow_tie).unwrap().contains("crosses itself"));
        let spike = polygon![(x: 0., y: 0.), (x: 4., y: 0.), (x: 4., y: 4.), (x: 2., y: 4.), (x: 2., y: 6.), (x: 2., y: 4.), (x: 0., y: 4.), (x: 0., y: 0.)];
        assert!(invalid_reason(&spike).is_some());
        let holed = polygon![
            exterior: [(x: 0., y: 0.), (x: 4., y: 0.), (x: 4., y: 4.), (x: 0., y: 4.), (x: 0., y: 0.)],
            interiors: [[(x: 1., y: 1.), (x: 2., y: 1.), (x: 2., y: 2.), (x: 1., y: 2.), (x: 1., y: 1.)]],
        ];
        assert_eq!(invalid_reason(&holed), None);
        let big_hole = polygon![
            exterior: [(x: 1., y: 1.), (x: 2., y: 1.), (x: 2., y: 2.), (x: 1., y: 2.), (x: 1., y: 1.)],
            interiors: [[(x: 0., y: 0.), (x: 4., y: 0.), (x: 4., y: 4.), (x: 0., y: 4.), (x: 0., y: 0.)]],
        ];
        assert!(invalid_reason(&big_hole).unwrap().contains("outside"));
        let crossing = polygon![
            exterior: [(x: 0., y: 0.), (x: 4., y: 0.), (x: 4., y: 4.), (x: 0., y: 4.), (x: 0., y: 0.)],
            interiors: [[(x: 3., y: 1.), (x: 5., y: 1.), (x: 5., y: 2.), (x: 3., y: 2.), (x: 3., y: 1.)]],
        ];
        assert!(invalid_reason(&crossing).unwrap().contains("cross"));
    }

    #[test]
    fn overlapping_parts_are_invalid_touching_ones_are_not() {
        let sq = |x: f64| polygon![(x: x, y: 0.), (x: x + 4., y: 0.), (x: x + 4., y: 4.), (x: x, y: 4.), (x: x, y: 0.)];
        assert!(check_valid(&MultiPolygon::new(vec![sq(0.0), sq(4.0)])).is_ok(), "touching parts");
        assert!(check_valid(&MultiPolygon::new(vec![sq(0.0), sq(10.0)])).is_ok());
        let e = check_valid(&MultiPolygon::new(vec![sq(0.0), sq(2.0)])).unwrap_err().to_string();
        assert!(e.contains("parts 0 and 1 overlap by 8.00 m²"), "{e}");
    }

    #[test]
    fn a_million_vertex_ring_is_checked_and_queried_fast() {
        // A surveyed boundary of 1,000,000 vertices (a wavy 100 m circle): valid, and every
        // check is near-linear.
        let n = 1_000_000;
        let ring: Vec<Coord<f64>> = (0..=n)
            .map(|i| {
                let a = (i % n) as f64 / n as f64 * std::f64::consts::TAU;
                let r = 100.0 + 3.0 * (a * 40.0).sin() + 0.0002 * ((i % n) as f64 * 0.7).sin();
                Coord { x: r * a.cos(), y: r * a.sin() }
            })
            .collect();
        let poly = Polygon::new(LineString::new(ring), Vec::new());
        // (A test of every pair of edges would take hours; the times are in docs/PERFORMANCE_LANDSCAPES.md.)
        assert_eq!(invalid_reason(&poly), None);
        let inside = Inside::new(&MultiPolygon::new(vec![poly]));
        assert!(inside.part_contains(0, 0.0, 0.0) && !inside.part_contains(0, 150.0, 0.0));
    }
}
