//! Streaming by cells: box queries through a GeoPackage's R-tree return exactly what a scan
//! finds; stands filled cell by cell, in any order, are the whole stand's fill, seamless
//! across the cells' borders; a scene streamed cell by cell holds the plants the resident
//! path places.

use std::collections::BTreeSet;
use std::path::{Path, PathBuf};

use rand::seq::SliceRandom;
use rand::{Rng, SeedableRng};
use sylva_population::{SpeciesId, Transform};
use sylva_scene::vector::{LayerOptions, Placed, VectorLayer};
use sylva_scene::{Bbox, LoadedScene, SceneFrame, StandFill, StreamMode, parse_scene_with};

fn vector(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../tests/data/vector").join(name)
}

fn dem() -> String {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../tests/data/landscape/dem_i16_lzw.tif").display().to_string()
}

/// Every feature id and point of a layer (a scan), in scene coordinates.
fn scan(layer: &mut VectorLayer) -> Vec<(i64, f64, f64)> {
    let mut out = Vec::new();
    layer
        .features(&[], &mut |id, placed, _| {
            if let Placed::Point(e, n) = placed? {
                out.push((id, e, n));
            }
            Ok(())
        })
        .unwrap();
    out
}

#[test]
fn box_queries_return_exactly_what_a_scan_finds() {
    let frame = SceneFrame::new(Some("EPSG:25832"), (512_000.0, 5_400_000.0)).unwrap();
    let mut rng = rand_pcg::Pcg64Mcg::seed_from_u64(11);
    for file in ["trees_25832.gpkg", "trees_4326.gpkg", "trees.shp"] {
        let mut layer = VectorLayer::open(&vector(file), &LayerOptions::default(), &frame).unwrap();
        assert_eq!(layer.has_index(), file.ends_with(".gpkg"), "{file}");
        let all = scan(&mut layer);
        assert!(all.len() >= 30, "{file}: {} points", all.len());
        let (lo, hi) = all.iter().fold(((f64::MAX, f64::MAX), (f64::MIN, f64::MIN)), |(lo, hi), p| {
            ((lo.0.min(p.1), lo.1.min(p.2)), (hi.0.max(p.1), hi.1.max(p.2)))
        });
        let mut nonempty = 0;
        for k in 0..300 {
            let (w, h) = (rng.random_range(1.0..120.0), rng.random_range(1.0..120.0));
            let (x, y) = (rng.random_range(lo.0 - 20.0..hi.0), rng.random_range(lo.1 - 20.0..hi.1));
            // Some boxes start exactly on a point: half-open, it is inside.
            let (x, y) = if k % 10 == 0 { (all[k % all.len()].1, all[k % all.len()].2) } else { (x, y) };
            let b = Bbox { min: (x, y), max: (x + w, y + h) };
            let want: BTreeSet<i64> = all.iter().filter(|p| b.contains(p.1, p.2)).map(|p| p.0).collect();
            let mut got = BTreeSet::new();
            layer
                .features_in(b, &[], &mut |id, placed, _| {
                    placed?;
                    assert!(got.insert(id), "{file}: feature {id} twice");
                    Ok(())
                })
                .unwrap();
            assert_eq!(got, want, "{file}: box {b:?}");
            nonempty += usize::from(!want.is_empty());
        }
        assert!(nonempty > 50, "{file}: only {nonempty} boxes held a point");
    }
}

fn stand(density: f64, min_spacing: Option<f64>) -> sylva_scene::Stand {
    let outer = geo::LineString::from(vec![(0.0, 0.0), (300.0, 0.0), (300.0, 200.0), (0.0, 200.0), (0.0, 0.0)]);
    let hole = geo::LineString::from(vec![(100.0, 50.0), (160.0, 50.0), (160.0, 120.0), (100.0, 120.0), (100.0, 50.0)]);
    sylva_scene::Stand {
        name: "test".into(),
        shape: geo::MultiPolygon::new(vec![geo::Polygon::new(outer, vec![hole])]),
        density,
        mix: vec![("oak".into(), 1.0)],
        min_spacing,
        height: None,
        cover: None,
    }
}

fn rect(x0: f64, y0: f64, x1: f64, y1: f64) -> geo::Rect<f64> {
    geo::Rect::new(geo::Coord { x: x0, y: y0 }, geo::Coord { x: x1, y: y1 })
}

#[test]
fn cells_filled_in_any_order_are_the_whole_stand_seamless() {
    for (density, spacing) in [(500.0, None), (2000.0, Some(1.5)), (80.0, None)] {
        let s = stand(density, spacing);
        let f = StandFill::new(&s, 42);
        let mut whole = Vec::new();
        f.fill_rect(rect(-1.0, -1.0, 301.0, 201.0), &mut whole, usize::MAX).unwrap();
        // Cells of 37 m (not a divisor of anything here), visited in a random order.
        let mut cells: Vec<(i64, i64)> = (-1..10).flat_map(|i| (-1..7).map(move |j| (i, j))).collect();
        cells.shuffle(&mut rand_pcg::Pcg64Mcg::seed_from_u64(3));
        let mut parts = Vec::new();
        for (i, j) in cells {
            let c = 37.0;
            f.fill_rect(
                rect(i as f64 * c, j as f64 * c, (i + 1) as f64 * c, (j + 1) as f64 * c),
                &mut parts,
                usize::MAX,
            )
            .unwrap();
        }
        let key = |p: &sylva_scene::FillPoint| (p.east.to_bits(), p.north.to_bits(), p.key);
        let mut a: Vec<_> = whole.iter().map(key).collect();
        let mut b: Vec<_> = parts.iter().map(key).collect();
        a.sort_unstable();
        b.sort_unstable();
        assert_eq!(a.len(), b.len(), "density {density}: a point in two cells or none");
        assert_eq!(a, b, "density {density}");
        // The count is the density's (area 300 × 200 less the 60 × 70 hole).
        let target = density * (60_000.0 - 4200.0) / 10_000.0;
        assert!((whole.len() as f64 - target).abs() <= 3.0 * target.sqrt() + 2.0, "{} for {target}", whole.len());
        // Spacing held everywhere, across cell borders too.
        let r = spacing.unwrap_or(0.6 / (density / 10_000.0f64).sqrt());
        let mut grid: std::collections::HashMap<(i64, i64), Vec<(f64, f64)>> = Default::default();
        for p in &whole {
            grid.entry(((p.east / r).floor() as i64, (p.north / r).floor() as i64))
                .or_default()
                .push((p.east, p.north));
        }
        for p in &whole {
            let (gi, gj) = ((p.east / r).floor() as i64, (p.north / r).floor() as i64);
            for dj in -1..=1 {
                for di in -1..=1 {
                    for q in grid.get(&(gi + di, gj + dj)).into_iter().flatten() {
                        let d = (q.0 - p.east).hypot(q.1 - p.north);
                        assert!(d == 0.0 || d >= r - 1e-9, "two plants {d} m apart (spacing {r})");
                    }
                }
            }
        }
        // No gap along the cells' borders: the plants within 2 m of a vertical border are
        // as many per m² as elsewhere.
        let near = |x: f64| ((x / 37.0).round() * 37.0 - x).abs() < 2.0;
        let outside_hole = |p: &&sylva_scene::FillPoint| !(96.0..164.0).contains(&p.east);
        let (strip, rest): (Vec<&sylva_scene::FillPoint>, Vec<_>) =
            whole.iter().filter(outside_hole).partition(|p| near(p.east));
        let strip_share = strip.len() as f64 / (strip.len() + rest.len()) as f64;
        assert!((strip_share - 4.0 / 37.0).abs() < 0.35 * 4.0 / 37.0, "border strips hold {strip_share} of the plants");
    }
}

fn park(mode: StreamMode) -> LoadedScene {
    sylva_scene::load_scene_file_with(&vector("park_streamed.toml"), mode).unwrap()
}

fn sorted(mut v: Vec<(Transform, SpeciesId)>) -> Vec<(Transform, SpeciesId)> {
    v.sort_by(|a, b| (a.0.position.x, a.0.position.z).partial_cmp(&(b.0.position.x, b.0.position.z)).unwrap());
    v
}

#[test]
fn a_streamed_scene_holds_the_resident_plants_cell_by_cell() {
    let resident = park(StreamMode::Off);
    let streamed = park(StreamMode::On);
    assert!(resident.stream.is_none());
    let sources = streamed.stream.clone().expect("streamed");
    assert_eq!(streamed.scene.population.len(), 0, "nothing resident when every source streams");
    assert!(streamed.report.sources.iter().all(|s| s.streamed.is_some()));
    let mut q = resident.scene.population.world.query::<(&Transform, &SpeciesId)>();
    let want = sorted(q.iter().map(|(t, id)| (*t, *id)).collect());
    assert!(want.len() > 300, "{} plants", want.len());
    // Every cell of the terrain, in a random order, on two loaders.
    let t = &streamed.scene.terrain;
    let (c, h) = (t.center, t.half_extent());
    let (w, s) = streamed.scene.frame.to_scene(c.x - h.x, c.y + h.y);
    let (e, n) = streamed.scene.frame.to_scene(c.x + h.x, c.y - h.y);
    let (lo, hi) = (sources.cell_of(w, s), sources.cell_of(e, n));
    let mut cells: Vec<(i64, i64)> = (lo.0..=hi.0).flat_map(|i| (lo.1..=hi.1).map(move |j| (i, j))).collect();
    cells.shuffle(&mut rand_pcg::Pcg64Mcg::seed_from_u64(9));
    let mut loaders = [sources.loader().unwrap(), sources.loader().unwrap()];
    let mut got = Vec::new();
    for (k, cell) in cells.iter().enumerate() {
        loaders[k % 2].load(*cell, &mut got).unwrap();
    }
    let got = sorted(got);
    assert_eq!(got.len(), want.len());
    for (a, b) in got.iter().zip(&want) {
        assert_eq!(a.1, b.1);
        assert_eq!(a.0.position, b.0.position);
        assert_eq!((a.0.yaw, a.0.scale, a.0.shape), (b.0.yaw, b.0.scale, b.0.shape));
    }
}

#[test]
fn auto_streams_past_the_budget_only() {
    let body = |budget: u64| {
        format!(
            "seed = 4\n[terrain]\nheightmap = {:?}\n[stream]\nbudget = {budget}\n[[area]]\nfile = \"stands_25832.gpkg\"\n[[species]]\nname = \"Quercus robur\"\nbuiltin = \"broadleaf\"\n[[species]]\nname = \"Corylus avellana\"\nbuiltin = \"bush\"\n",
            dem()
        )
    };
    let small = parse_scene_with(&body(1_000_000), "t.toml", &vector(""), StreamMode::Auto).unwrap();
    assert!(small.stream.is_none() && small.scene.population.len() > 100);
    let big = parse_scene_with(&body(10), "t.toml", &vector(""), StreamMode::Auto).unwrap();
    assert!(big.stream.is_some() && big.scene.population.is_empty());
    let bad = format!(
        "{:#}",
        parse_scene_with(&body(10).replace("budget = 10", "cell = 2"), "t.toml", &vector(""), StreamMode::Auto)
            .err()
            .unwrap()
    );
    assert!(bad.contains("stream.cell"), "{bad}");
}
