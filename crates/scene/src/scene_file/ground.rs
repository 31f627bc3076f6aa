//! `[ground]`, `[[cover]]`, the covers of `[[area]]` stands and `[camera] path_cover`: the
//! scene's cover types and the field of which grows where.

use std::collections::HashMap;
use std::sync::Arc;

use anyhow::{Result, bail};
use glam::Vec2;
use sylva_population::CameraPath;
use sylva_population::ground::{CoverField, CoverParams, MAX_COVERS, NO_COVER};

use super::schema::{CoverSpec, SceneFile};
use crate::areas::Stand;
use crate::covers::{BUILTIN_COVERS, GroundSpec, builtin_cover};
use crate::crs::SceneFrame;
use crate::polygons::Inside;

/// Where each cover grows: a strip along the walk, then stands (first listed first), then
/// the land-cover raster, then the ground's default.
struct SceneCoverField {
    default: u8,
    frame: SceneFrame,
    stands: Vec<(Inside, usize, u8)>,
    path: Option<(Vec<Vec2>, f32, u8)>,
    landcover: Option<Landcover>,
}

/// A land-cover raster as cover indices, one a pixel.
struct Landcover {
    /// Easting and northing of pixel (0, 0)'s centre.
    first: (f64, f64),
    /// Metres between pixel centres east and south.
    spacing: (f64, f64),
    cols: usize,
    rows: usize,
    covers: Vec<u8>,
}

impl Landcover {
    /// The cover at scene (east, north), or `None` outside the raster.
    fn at(&self, e: f64, n: f64) -> Option<u8> {
        let i = ((e - self.first.0) / self.spacing.0).round();
        let j = ((self.first.1 - n) / self.spacing.1).round();
        if !(i >= 0.0 && j >= 0.0 && (i as usize) < self.cols && (j as usize) < self.rows) {
            return None;
        }
        self.covers.get(j as usize * self.cols + i as usize).copied()
    }
}

/// Reads a land-cover GeoTIFF (with the DEM reader: any sample type, compression, tiling;
/// nodata pixels take a neighbour's class) and maps its class codes to covers; a code
/// without a class is an error naming the file and the code.
fn read_landcover(
    path: &std::path::Path,
    classes: &HashMap<String, String>,
    table: &mut Table,
    ctx: &dyn Fn(&str) -> String,
    frame: &SceneFrame,
) -> Result<Landcover> {
    let name = path.display().to_string();
    let dem = crate::dem::load_dem(path, None)?;
    if let (Some(file), Some(scene)) = (dem.epsg, frame.crs.as_deref().and_then(crate::crs::epsg_code))
        && file != scene as u32
    {
        bail!("{name}: EPSG:{file}, but the scene is in EPSG:{scene} (gdalwarp -t_srs EPSG:{scene} first)");
    }
    let mut by_code = HashMap::new();
    for (code, cover) in classes {
        let c: i64 = code
            .trim()
            .parse()
            .map_err(|_| anyhow::anyhow!("{}: {code:?} is not a class code (a whole number)", ctx("ground.classes")))?;
        by_code.insert(c, table.index(cover, &ctx(&format!("ground.classes.{code}")))?);
    }
    let h = &dem.heights;
    let (cols, rows) = (h.cols() as usize, h.rows() as usize);
    let mut covers = Vec::with_capacity(cols * rows);
    for j in 0..rows {
        for i in 0..cols {
            let v = h.sample(i as i64, j as i64);
            let code = v.round() as i64;
            let Some(&c) = by_code.get(&code).filter(|_| v.fract() == 0.0) else {
                bail!(
                    "{name}: class code {v} (pixel {i}, {j}) has no entry in {} (add {code} = \"none\" or a cover)",
                    ctx("ground.classes")
                )
            };
            covers.push(c);
        }
    }
    Ok(Landcover { first: dem.georef.first, spacing: dem.georef.spacing, cols, rows, covers })
}

impl CoverField for SceneCoverField {
    fn cover_at(&self, p: Vec2) -> u8 {
        if let Some((line, half, c)) = &self.path
            && line.windows(2).any(|w| distance_to_segment(p, w[0], w[1]) <= *half)
        {
            return *c;
        }
        let (e, n) = self.frame.to_scene(p.x, p.y);
        for (inside, parts, c) in &self.stands {
            if (0..*parts).any(|k| inside.part_contains(k, e, n)) {
                return *c;
            }
        }
        self.landcover.as_ref().and_then(|l| l.at(e, n)).unwrap_or(self.default)
    }
}

fn distance_to_segment(p: Vec2, a: Vec2, b: Vec2) -> f32 {
    let ab = b - a;
    let t = if ab.length_squared() > 0.0 { ((p - a).dot(ab) / ab.length_squared()).clamp(0.0, 1.0) } else { 0.0 };
    p.distance(a + ab * t)
}

/// sRGB 0–255 → linear.
fn color(v: &[f32], field: &str) -> Result<[f32; 3]> {
    match v {
        [r, g, b] if [r, g, b].iter().all(|c| (0.0..=255.0).contains(*c)) => {
            Ok([*r, *g, *b].map(crate::covers::srgb_to_linear))
        }
        _ => bail!("{field}: {v:?} must be three sRGB values 0–255 ([r, g, b])"),
    }
}

/// A `[[cover]]` entry's type.
fn cover_of(c: &CoverSpec, field: &str) -> Result<CoverParams> {
    let base = c.base.as_deref().unwrap_or("meadow");
    let Some(mut p) = builtin_cover(base).filter(|_| base != "none") else {
        bail!("{field}.base: unknown cover {base:?} (built in: {})", BUILTIN_COVERS[1..].join(", "))
    };
    p.name = c.name.clone();
    p.density = c.density.unwrap_or(p.density);
    if let Some(h) = &c.height {
        p.height = super::pair(h, &format!("{field}.height"))?.into();
    }
    p.width = c.width.unwrap_or(p.width);
    p.bend = c.bend.unwrap_or(p.bend);
    if let Some(v) = &c.base_color {
        p.base_color = color(v, &format!("{field}.base_color"))?;
    }
    if let Some(v) = &c.tip_color {
        p.tip_color = color(v, &format!("{field}.tip_color"))?;
    }
    p.color_variation = c.color_variation.unwrap_or(p.color_variation);
    p.clumping = c.clumping.unwrap_or(p.clumping);
    p.row_spacing = c.row_spacing.unwrap_or(p.row_spacing);
    p.check().map_err(|e| anyhow::anyhow!("{field}: {e}"))?;
    Ok(p)
}

/// The cover table as it fills: "none" first, then each cover as first named.
struct Table {
    defined: HashMap<String, CoverParams>,
    covers: Vec<CoverParams>,
}

impl Table {
    fn index(&mut self, name: &str, field: &str) -> Result<u8> {
        if let Some(i) = self.covers.iter().position(|c| c.name == name) {
            return Ok(i as u8);
        }
        let Some(c) = self.defined.get(name).cloned().or_else(|| builtin_cover(name)) else {
            let mut known: Vec<&str> = BUILTIN_COVERS.to_vec();
            known.extend(self.defined.keys().map(String::as_str));
            bail!("{field}: unknown cover {name:?} (known: {})", known.join(", "))
        };
        if self.covers.len() >= MAX_COVERS {
            bail!("{field}: more than {} cover types in one scene", MAX_COVERS - 1);
        }
        self.covers.push(c);
        Ok((self.covers.len() - 1) as u8)
    }
}

/// The scene's ground cover, or `None` where the file names none.
pub(super) fn ground_of(
    file: &SceneFile,
    (ctx, base): (&dyn Fn(&str) -> String, &std::path::Path),
    frame: &SceneFrame,
    path: &CameraPath,
    stands: &[(usize, Vec<Stand>)],
) -> Result<Option<GroundSpec>> {
    let mut defined = HashMap::new();
    for (k, c) in file.cover.iter().enumerate() {
        let field = ctx(&format!("cover[{k}]"));
        if BUILTIN_COVERS.contains(&c.name.as_str()) || defined.contains_key(&c.name) {
            bail!("{field}.name: {:?} is already a cover type (give it another name)", c.name);
        }
        defined.insert(c.name.clone(), cover_of(c, &field)?);
    }
    let none = builtin_cover("none").expect("none is built in");
    let mut table = Table { defined, covers: vec![none] };
    let default = match file.ground.as_ref().and_then(|g| g.cover.as_deref()) {
        Some(name) => table.index(name, &ctx("ground.cover"))?,
        None => NO_COVER,
    };
    let ground = file.ground.as_ref();
    let landcover = match (ground.and_then(|g| g.landcover.as_ref()), ground.and_then(|g| g.classes.as_ref())) {
        (Some(f), Some(classes)) => Some(read_landcover(&base.join(f), classes, &mut table, ctx, frame)?),
        (Some(_), None) => {
            bail!("{}: a land-cover raster needs `classes = {{ 30 = \"meadow\", … }}`", ctx("ground.landcover"))
        }
        (None, Some(_)) => bail!("{}: classes without a `landcover` raster", ctx("ground.classes")),
        (None, None) => None,
    };
    let mut by_stand = Vec::new();
    for (k, list) in stands {
        let fallback = file.area.get(*k).and_then(|a| a.cover.as_deref());
        for s in list {
            let Some(name) = s.cover.as_deref().or(fallback) else { continue };
            let c = table.index(name, &ctx(&format!("area[{k}] stand `{}`: cover", s.name)))?;
            by_stand.push((Inside::new(&s.shape), s.shape.0.len(), c));
        }
    }
    let strip = match file.camera.as_ref().and_then(|c| c.path_cover.as_deref()) {
        Some(name) => {
            let c = table.index(name, &ctx("camera.path_cover"))?;
            let width = file.camera.as_ref().and_then(|c| c.path_cover_width).unwrap_or(2.0);
            super::positive(width, &ctx("camera.path_cover_width"))?;
            let line: Vec<Vec2> = (0..=2000).map(|i| path.ground(i as f32 / 2000.0)).collect();
            Some((line, width * 0.5, c))
        }
        None => None,
    };
    if default == NO_COVER && by_stand.is_empty() && strip.is_none() && landcover.is_none() {
        return Ok(None);
    }
    let field = SceneCoverField { default, frame: frame.clone(), stands: by_stand, path: strip, landcover };
    let covers = table.covers;
    Ok(Some(GroundSpec { covers, field: Arc::new(field) }))
}

/// Area of each cover over the terrain, m², sampled on a grid of `step` metres: for `scene
/// info`.
pub fn cover_areas(spec: &GroundSpec, terrain: &sylva_population::Terrain, step: f32) -> Vec<(String, f64)> {
    let (c, h) = (terrain.center, terrain.half_extent());
    let n = ((2.0 * h) / step).ceil();
    let (nx, nz) = (n.x.clamp(1.0, 4096.0) as usize, n.y.clamp(1.0, 4096.0) as usize);
    let cell = (2.0 * h) / Vec2::new(nx as f32, nz as f32);
    let mut count = vec![0u64; spec.covers.len()];
    for j in 0..nz {
        for i in 0..nx {
            let p = c - h + (Vec2::new(i as f32, j as f32) + 0.5) * cell;
            if let Some(k) = count.get_mut(spec.field.cover_at(p) as usize) {
                *k += 1;
            }
        }
    }
    let a = (cell.x * cell.y) as f64;
    spec.covers.iter().zip(count).map(|(c, k)| (c.name.clone(), k as f64 * a)).collect()
}
