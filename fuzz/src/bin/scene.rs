//! AFL target: scene files (TOML) through the whole validation of `parse_scene`, with the
//! shipped built-in species. Inputs asking for more than 2,000 scattered plants are skipped:
//! they are valid, only slow (the limits on counts are tested in the main test suite).

use std::path::Path;

fn main() {
    afl::fuzz!(|data: &[u8]| {
        let Ok(text) = std::str::from_utf8(data) else { return };
        if let Ok(table) = text.parse::<toml::Table>() {
            if table.get("plants").and_then(|v| v.as_integer()).is_some_and(|n| n > 2000) {
                return;
            }
        }
        // Relative paths resolve under a folder that does not exist.
        let _ = sylva_scene::parse_scene(text, "fuzz.toml", Path::new("/nonexistent-sylva-fuzz"));
    });
}
