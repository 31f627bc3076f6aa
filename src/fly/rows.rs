//! The rows of `sylva fly`'s CSV and JSON report: one per frame, its columns, and the summary
//! rows of the times.

use serde::Serialize;

use crate::report::stats::percentile_sorted as percentile;

/// One frame's row.
#[derive(Serialize, Clone, Default)]
pub(crate) struct FrameRow {
    pub(crate) frame: usize,
    pub(crate) total_ms: f64,
    pub(crate) cull_lod_ms: f64,
    pub(crate) casters_ms: f64,
    pub(crate) cells_ms: f64,
    pub(crate) upload_ms: f64,
    pub(crate) encode_ms: f64,
    pub(crate) submit_ms: f64,
    pub(crate) wait_ms: f64,
    pub(crate) gpu_shadow_ms: Option<f64>,
    pub(crate) gpu_lighting_ms: Option<f64>,
    pub(crate) gpu_ground_ms: Option<f64>,
    pub(crate) readback_ms: f64,
    pub(crate) visible_plants: u64,
    /// Plants in the frustum left out as hidden behind others (`--occlusion`).
    pub(crate) hidden_plants: u64,
    /// Far cells in view left out as hidden.
    pub(crate) hidden_cells: u64,
    /// Far-field nodes drawn (a streamed scene's plants beyond the loaded cells).
    pub(crate) far_nodes: u64,
    pub(crate) triangles: u64,
    pub(crate) points: u64,
    pub(crate) lines: u64,
    pub(crate) ground_blades: u64,
    /// Triangles, points and lines drawn into the shadow cascades this frame (0 when every
    /// map was reused).
    pub(crate) shadow_triangles: u64,
    pub(crate) shadow_points: u64,
    pub(crate) shadow_lines: u64,
    pub(crate) draw_calls: u32,
    /// Shadow cascades drawn this frame, bit k for cascade k (0: every map reused).
    pub(crate) cascade_mask: u32,
    /// Least share of their points the casters of a cascade drawn this frame kept under the
    /// map's point budget (1: none thinned; empty when no cascade was drawn).
    pub(crate) caster_share: Option<f32>,
}

/// One column of the report: its name (as in `FrameRow`), its value, and whether it is a
/// time (times get summary rows; counts do not).
pub(crate) struct Column {
    pub(crate) name: &'static str,
    pub(crate) value: fn(&FrameRow) -> Option<f64>,
    pub(crate) time: bool,
}

macro_rules! columns {
    ($($kind:ident $field:ident),* $(,)?) => {
        &[$(Column { name: stringify!($field), value: |r| columns!(@get $kind r.$field), time: columns!(@time $kind) }),*]
    };
    (@get ms $v:expr) => { Some($v) };
    (@get opt $v:expr) => { $v };
    (@get count $v:expr) => { Some($v as f64) };
    (@get share $v:expr) => { $v.map(f64::from) };
    (@time count) => { false };
    (@time share) => { false };
    (@time $k:ident) => { true };
}

/// Every column of the CSV after `frame`, in order; the JSON rows are `FrameRow` itself (a
/// test holds the two together).
pub(crate) const COLUMNS: &[Column] = columns![
    ms total_ms, ms cull_lod_ms, ms casters_ms, ms cells_ms, ms upload_ms, ms encode_ms, ms submit_ms,
    ms wait_ms, opt gpu_shadow_ms, opt gpu_lighting_ms, opt gpu_ground_ms, ms readback_ms,
    count visible_plants, count hidden_plants, count hidden_cells, count far_nodes, count triangles, count points, count lines, count ground_blades,
    count shadow_triangles, count shadow_points, count shadow_lines, count draw_calls, count cascade_mask,
    share caster_share,
];

pub(crate) fn column(r: &FrameRow, name: &str) -> Option<f64> {
    COLUMNS.iter().find(|c| c.name == name).and_then(|c| (c.value)(r))
}

pub(crate) fn times() -> impl Iterator<Item = &'static Column> {
    COLUMNS.iter().filter(|c| c.time)
}

pub(crate) fn summary(rows: &[FrameRow]) -> serde_json::Value {
    let mut out = serde_json::Map::new();
    for c in times() {
        let mut v: Vec<f64> = rows.iter().filter_map(c.value).collect();
        if v.is_empty() {
            continue;
        }
        v.sort_by(f64::total_cmp);
        out.insert(
            c.name.into(),
            serde_json::json!({
                "median": percentile(&v, 50.0), "p95": percentile(&v, 95.0),
                "p99": percentile(&v, 99.0), "max": v[v.len() - 1],
            }),
        );
    }
    serde_json::Value::Object(out)
}

pub(crate) fn csv_header() -> String {
    let mut s = String::from("frame");
    for c in COLUMNS {
        s += ",";
        s += c.name;
    }
    s + "\n"
}

pub(crate) fn csv_row(r: &FrameRow) -> String {
    let mut s = r.frame.to_string();
    for c in COLUMNS {
        s += &match ((c.value)(r), c.time) {
            (None, _) => ",".to_string(),
            (Some(v), true) => format!(",{v:.3}"),
            (Some(v), false) => format!(",{v}"),
        };
    }
    s + "\n"
}

/// Summary rows of the times: the frame column names the statistic.
pub(crate) fn csv_summary(rows: &[FrameRow]) -> String {
    let mut s = String::new();
    for (name, p) in [("median", 50.0), ("p95", 95.0), ("p99", 99.0), ("max", 100.0)] {
        s += name;
        for c in COLUMNS {
            let mut v: Vec<f64> = if c.time { rows.iter().filter_map(c.value).collect() } else { Vec::new() };
            v.sort_by(f64::total_cmp);
            s += &if v.is_empty() { ",".to_string() } else { format!(",{:.3}", percentile(&v, p)) };
        }
        s += "\n";
    }
    s
}

/// The least share of its points any cascade drawn this frame (bit k of `mask`: cascade k)
/// kept under its map's point budget: 1 when none was thinned, `None` when none was drawn.
pub(crate) fn caster_share(casters: &[sylva_population::FrameDraws], mask: u32) -> Option<f32> {
    let drawn = casters.iter().enumerate().filter(|(k, _)| *k < 32 && mask & (1 << k) != 0);
    drawn.map(|(_, c)| c.thinned.unwrap_or(1.0)).reduce(f32::min)
}

#[cfg(test)]
pub(crate) fn csv(rows: &[FrameRow]) -> String {
    csv_header() + &rows.iter().map(csv_row).collect::<String>() + &csv_summary(rows)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The CSV header and the JSON rows name the same columns.
    #[test]
    fn csv_columns_are_the_json_fields() {
        let row = FrameRow { gpu_shadow_ms: Some(1.0), ..Default::default() };
        let json = serde_json::to_value(&row).unwrap();
        let mut fields: Vec<&str> = json.as_object().unwrap().keys().map(|k| k.as_str()).collect();
        let text = csv(&[row]);
        let header: Vec<&str> = text.lines().next().unwrap().split(',').collect();
        let mut sorted = header.clone();
        sorted.sort();
        fields.sort();
        assert_eq!(sorted, fields);
        assert_eq!(text.lines().nth(1).unwrap().split(',').count(), header.len());
        assert_eq!(text.lines().last().unwrap().split(',').count(), header.len());
    }

    /// Only the cascades drawn this frame count; a reused map's thinning is an older frame's.
    #[test]
    fn the_caster_share_is_the_least_of_the_cascades_drawn() {
        use sylva_population::FrameDraws;
        let with = |t: Option<f32>| FrameDraws { thinned: t, ..Default::default() };
        let casters = [with(None), with(Some(0.5)), with(Some(0.25)), with(None)];
        assert_eq!(caster_share(&casters, 0), None);
        assert_eq!(caster_share(&casters, 0b1001), Some(1.0));
        assert_eq!(caster_share(&casters, 0b0011), Some(0.5));
        assert_eq!(caster_share(&casters, 0b0111), Some(0.25));
    }
}
