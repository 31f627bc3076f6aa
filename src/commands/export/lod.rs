//! What an exported species' mesh is: its polygons; its stem polygons with a prefix of its
//! randomly ordered leaf and petal points (Sylva's middle level of detail); or a prefix of
//! its randomly ordered point sets (Deussen et al. 2002) as glTF points.

use std::str::FromStr;

use sylva_plants::gltf_io::PointCloud;
use sylva_plants::lod_sets::LodSets;
use sylva_plants::{PartKind, PlantModel};

/// A species' mesh in an export.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum ExportLod {
    /// The model's polygons.
    Full,
    /// The stem polygons and the first share (0..1] of the organ point set: as Sylva draws a
    /// plant between full polygons and points.
    Mixed(f32),
    /// The first share (0..1] of the organ and stem point sets.
    Points(f32),
}

impl FromStr for ExportLod {
    type Err = String;

    fn from_str(s: &str) -> Result<Self, String> {
        let share = |v: &str| match v.parse::<f32>() {
            Ok(v) if v > 0.0 && v <= 1.0 => Ok(v),
            _ => Err(format!("`{v}`: the share of points is a number in (0, 1]")),
        };
        match s.split_once(':') {
            None if s == "full" => Ok(Self::Full),
            None if s == "points" => Ok(Self::Points(1.0)),
            None if s == "mixed" => Ok(Self::Mixed(1.0)),
            Some(("points", v)) => share(v).map(Self::Points),
            Some(("mixed", v)) => share(v).map(Self::Mixed),
            _ => Err(format!("`{s}`: expected full, mixed[:SHARE] or points[:SHARE]")),
        }
    }
}

/// A model's stem primitives (`None`: it has none).
pub fn stem_model(model: &PlantModel) -> Option<PlantModel> {
    let primitives: Vec<_> = model.primitives.iter().filter(|p| p.kind() == PartKind::Stem).cloned().collect();
    (!primitives.is_empty()).then(|| PlantModel { primitives, ..model.clone() })
}

/// The first `share` of a species' organ and stem points (at least one of each non-empty
/// set), each sized for the share it stands for: a point set's side × √(1 / share).
pub fn species_points(sets: &LodSets, share: f32) -> PointCloud {
    set_points(sets, share, true)
}

/// [`species_points`] of the organ points alone.
pub fn organ_points(sets: &LodSets, share: f32) -> PointCloud {
    set_points(sets, share, false)
}

fn set_points(sets: &LodSets, share: f32, stems: bool) -> PointCloud {
    let mut cloud = PointCloud::default();
    let stem = if stems { Some((&sets.stem_points, sets.stem_point_size)) } else { None };
    for (points, size) in std::iter::once((&sets.organ_points, sets.organ_point_size)).chain(stem) {
        if points.is_empty() {
            continue;
        }
        let n = ((points.len() as f32 * share).ceil() as usize).clamp(1, points.len());
        let side = size * (points.len() as f32 / n as f32).sqrt();
        for p in &points[..n] {
            cloud.push_srgb(p.position, p.color, side);
        }
    }
    cloud
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn lod_parses_and_refuses() {
        assert_eq!("full".parse::<ExportLod>(), Ok(ExportLod::Full));
        assert_eq!("points".parse::<ExportLod>(), Ok(ExportLod::Points(1.0)));
        assert_eq!("points:0.25".parse::<ExportLod>(), Ok(ExportLod::Points(0.25)));
        assert_eq!("mixed".parse::<ExportLod>(), Ok(ExportLod::Mixed(1.0)));
        assert_eq!("mixed:0.5".parse::<ExportLod>(), Ok(ExportLod::Mixed(0.5)));
        for bad in ["points:0", "points:1.5", "points:nan", "lines", "points:", "mixed:2", "full:0.5"] {
            assert!(bad.parse::<ExportLod>().is_err(), "{bad}");
        }
    }
}
