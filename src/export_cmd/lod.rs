//! What an exported species' mesh is: its polygons, or a prefix of its randomly ordered
//! point set (Deussen et al. 2002) as glTF points.

use std::str::FromStr;

use sylva_plants::gltf_io::PointCloud;
use sylva_plants::lod_sets::LodSets;

/// A species' mesh in an export.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum ExportLod {
    /// The model's polygons.
    Full,
    /// The first share (0..1] of the organ and stem point sets.
    Points(f32),
}

impl FromStr for ExportLod {
    type Err = String;

    fn from_str(s: &str) -> Result<Self, String> {
        match s.split_once(':') {
            None if s == "full" => Ok(Self::Full),
            None if s == "points" => Ok(Self::Points(1.0)),
            Some(("points", share)) => match share.parse::<f32>() {
                Ok(v) if v > 0.0 && v <= 1.0 => Ok(Self::Points(v)),
                _ => Err(format!("`{share}`: the share of points is a number in (0, 1]")),
            },
            _ => Err(format!("`{s}`: expected full, points or points:SHARE")),
        }
    }
}

/// The first `share` of a species' organ and stem points (at least one of each non-empty
/// set), each sized for the share it stands for: a point set's side × √(1 / share).
pub fn species_points(sets: &LodSets, share: f32) -> PointCloud {
    let mut cloud = PointCloud::default();
    for (points, size) in [(&sets.organ_points, sets.organ_point_size), (&sets.stem_points, sets.stem_point_size)] {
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
        for bad in ["points:0", "points:1.5", "points:nan", "lines", "points:"] {
            assert!(bad.parse::<ExportLod>().is_err(), "{bad}");
        }
    }
}
