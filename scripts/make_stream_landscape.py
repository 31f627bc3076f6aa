#!/usr/bin/env python3
"""Makes a forest landscape of N trees for `sylva bench stream`, with GDAL or sqlite3.

    /usr/bin/python3 scripts/make_stream_landscape.py --plants 10000000 --out target/stream/10000000
    /usr/bin/python3 scripts/make_stream_landscape.py --plants 100000000 --writer sqlite \
        --out target/stream/100000000

Writes into OUT:
  dem.tif       a GeoTIFF DEM (EPSG:25832, 20 m samples) of rolling hills over the extent
  trees.gpkg    a GeoPackage point layer `trees` (species, height), with its R-tree, written
                by ogr2ogr from CSV chunks (`--writer ogr`, the default), or by Python's sqlite3
                (`--writer sqlite`): the trees made block by block (1 km squares, in row
                order), so rows and R-tree inserts follow the ground and a 100 M layer takes
                minutes where ogr2ogr's R-tree took over an hour
  scene.toml    the scene: six stand-grown species, the inventory, a 600 m walk through the
                middle
Densities are those of managed forest: 300-800 trees/ha, varying by 100 m block (a smooth
field, so stands read as stands), mixed species by block. The layer is read back by OGR
(feature count, extent, a sample of rows) and the numbers checked before the script ends.
"""
import argparse
import math
import os
import subprocess
import sys

import numpy as np
from osgeo import gdal, ogr, osr

gdal.UseExceptions()

SPECIES = ["beech", "spruce", "douglas_fir", "pine", "birch", "oak"]
# Height ranges (m) of each species' mature trees in managed stands.
HEIGHTS = {"beech": (22, 34), "spruce": (24, 36), "douglas_fir": (28, 42), "pine": (18, 28),
           "birch": (14, 24), "oak": (20, 30)}
MEAN_DENSITY = 550.0  # trees/ha, the middle of 300-800
ORIGIN = (500_000.0, 5_400_000.0)  # south-west corner, EPSG:25832
CHUNK = 2_000_000


def density_field(e, n, seed):
    """Trees per hectare at (e, n): 300-800, smooth over a few hundred metres."""
    rng = np.random.default_rng(seed)
    ph = rng.uniform(0, 2 * np.pi, 6)
    f = (np.sin(e / 310.0 + ph[0]) * np.cos(n / 270.0 + ph[1]) + 0.6 * np.sin((e + n) / 530.0 + ph[2])
         + 0.4 * np.cos((e - n) / 190.0 + ph[3]))
    return 550.0 + 250.0 * np.tanh(f / 1.2)


def hills(e, n):
    return 320.0 + 25.0 * np.sin(e / 700.0) * np.cos(n / 900.0) + 8.0 * np.sin((e + 2 * n) / 260.0)


def trees(rng, m, x_range, y_range, seed):
    """m trees rejection-sampled against the density field over the box, and their species
    (by 100 m block: each block's main species and its mix) and heights."""
    (xa, xb), (ya, yb) = x_range, y_range
    xs = np.empty(0)
    ys = np.empty(0)
    while xs.size < m:
        cx = rng.uniform(xa, xb, 2 * m)
        cy = rng.uniform(ya, yb, 2 * m)
        keep = rng.uniform(0, 800, 2 * m) < density_field(cx, cy, seed)
        xs = np.concatenate([xs, cx[keep]])
        ys = np.concatenate([ys, cy[keep]])
    xs, ys = xs[:m], ys[:m]
    x0, y0 = ORIGIN
    block = (np.floor((xs - x0) / 100).astype(np.int64) * 7919 + np.floor((ys - y0) / 100).astype(np.int64))
    main = (block * 2654435761 % 2**32) % len(SPECIES)
    other = rng.integers(0, len(SPECIES), m)
    sp = np.where(rng.uniform(0, 1, m) < 0.7, main, other)
    lo = np.array([HEIGHTS[s][0] for s in SPECIES])[sp]
    hi = np.array([HEIGHTS[s][1] for s in SPECIES])[sp]
    h = lo + (hi - lo) * rng.uniform(0, 1, m)
    return xs, ys, sp, h


def write_with_ogr(a, x0, y0, side, gpkg):
    """Trees chunk by chunk over the whole extent, as CSV for ogr2ogr."""
    rng = np.random.default_rng(a.seed)
    csv_path = os.path.join(a.out, "trees.csv")
    written = 0
    with open(csv_path, "w") as f:
        f.write("x,y,species,height\n")
        while written < a.plants:
            m = min(CHUNK, a.plants - written)
            xs, ys, sp, h = trees(rng, m, (x0 + 5, x0 + side - 5), (y0 + 5, y0 + side - 5), a.seed)
            names = np.array(SPECIES)[sp]
            lines = [f"{x:.2f},{y:.2f},{s},{hh:.1f}" for x, y, s, hh in zip(xs, ys, names, h)]
            f.write("\n".join(lines))
            f.write("\n")
            written += m
            print(f"\r{written}/{a.plants} trees", end="", file=sys.stderr, flush=True)
    print(file=sys.stderr)
    subprocess.run(["ogr2ogr", "-f", "GPKG", gpkg, csv_path, "-nln", "trees", "-a_srs", "EPSG:25832",
                    "-oo", "X_POSSIBLE_NAMES=x", "-oo", "Y_POSSIBLE_NAMES=y", "-oo", "AUTODETECT_TYPE=YES",
                    "-gt", "500000", "--config", "OGR_SQLITE_SYNCHRONOUS", "OFF", "-nlt", "POINT"], check=True)
    os.remove(csv_path)


BLOCK = 1000.0  # metres: the sqlite writer's squares


def write_with_sqlite(a, x0, y0, side, gpkg, wkt):
    """A GeoPackage 1.3 written with sqlite3 (the tables, the R-tree extension and its
    triggers as the standard gives them), the trees made block by block: each 1 km square's
    share of the trees (by the density field's mean over it), so rows and R-tree inserts
    follow the ground."""
    import sqlite3
    import struct

    con = sqlite3.connect(gpkg)
    con.executescript(f"""
PRAGMA application_id = 1196444487;
PRAGMA user_version = 10300;
PRAGMA journal_mode = OFF;
PRAGMA synchronous = OFF;
PRAGMA cache_size = -1000000;
CREATE TABLE gpkg_spatial_ref_sys (srs_name TEXT NOT NULL, srs_id INTEGER NOT NULL PRIMARY KEY,
  organization TEXT NOT NULL, organization_coordsys_id INTEGER NOT NULL, definition TEXT NOT NULL,
  description TEXT);
CREATE TABLE gpkg_contents (table_name TEXT NOT NULL PRIMARY KEY, data_type TEXT NOT NULL,
  identifier TEXT UNIQUE, description TEXT DEFAULT '',
  last_change DATETIME NOT NULL DEFAULT (strftime('%Y-%m-%dT%H:%M:%fZ','now')),
  min_x DOUBLE, min_y DOUBLE, max_x DOUBLE, max_y DOUBLE, srs_id INTEGER,
  CONSTRAINT fk_gc_r_srs_id FOREIGN KEY (srs_id) REFERENCES gpkg_spatial_ref_sys(srs_id));
CREATE TABLE gpkg_geometry_columns (table_name TEXT NOT NULL, column_name TEXT NOT NULL,
  geometry_type_name TEXT NOT NULL, srs_id INTEGER NOT NULL, z TINYINT NOT NULL, m TINYINT NOT NULL,
  CONSTRAINT pk_geom_cols PRIMARY KEY (table_name, column_name),
  CONSTRAINT uk_gc_table_name UNIQUE (table_name),
  CONSTRAINT fk_gc_tn FOREIGN KEY (table_name) REFERENCES gpkg_contents(table_name),
  CONSTRAINT fk_gc_srs FOREIGN KEY (srs_id) REFERENCES gpkg_spatial_ref_sys (srs_id));
CREATE TABLE gpkg_extensions (table_name TEXT, column_name TEXT, extension_name TEXT NOT NULL,
  definition TEXT NOT NULL, scope TEXT NOT NULL,
  CONSTRAINT ge_tce UNIQUE (table_name, column_name, extension_name));
CREATE TABLE gpkg_ogr_contents (table_name TEXT NOT NULL PRIMARY KEY, feature_count INTEGER DEFAULT NULL);
CREATE TABLE trees (fid INTEGER PRIMARY KEY AUTOINCREMENT NOT NULL, geom POINT, species TEXT, height REAL);
CREATE VIRTUAL TABLE rtree_trees_geom USING rtree(id, minx, maxx, miny, maxy);
""")
    con.executemany("INSERT INTO gpkg_spatial_ref_sys VALUES (?, ?, ?, ?, ?, ?)", [
        ("Undefined Cartesian SRS", -1, "NONE", -1, "undefined", "undefined Cartesian coordinate reference system"),
        ("Undefined geographic SRS", 0, "NONE", 0, "undefined", "undefined geographic coordinate reference system"),
        ("WGS 84 geodetic", 4326, "EPSG", 4326, osr.SRS_WKT_WGS84_LAT_LONG, "longitude/latitude in WGS 84"),
        ("ETRS89 / UTM zone 32N", 25832, "EPSG", 25832, wkt, None),
    ])
    # Blocks in row order, each with its share of the trees by the density field's mean.
    nb = int(math.ceil(side / BLOCK))
    g = (np.arange(64) + 0.5) / 64
    weights = np.empty((nb, nb))
    for j in range(nb):
        for i in range(nb):
            ex = x0 + (i + g) * BLOCK
            ny = y0 + (j + g) * BLOCK
            ee, nn = np.meshgrid(ex, ny)
            inside = (ee > x0 + 5) & (ee < x0 + side - 5) & (nn > y0 + 5) & (nn < y0 + side - 5)
            weights[j, i] = (density_field(ee, nn, a.seed) * inside).mean()
    counts = np.floor(weights / weights.sum() * a.plants).astype(np.int64)
    rest = a.plants - counts.sum()
    order = np.argsort(-(weights / weights.sum() * a.plants - counts), axis=None)[:rest]
    counts.flat[order] += 1
    rng = np.random.default_rng(a.seed)
    head = struct.pack("<2sBBi", b"GP", 0, 1, 25832) + struct.pack("<BI", 1, 1)
    fid, written = 0, 0
    lo_x, lo_y, hi_x, hi_y = math.inf, math.inf, -math.inf, -math.inf
    for j in range(nb):
        for i in range(nb):
            m = int(counts[j, i])
            if m == 0:
                continue
            xa, ya = max(x0 + i * BLOCK, x0 + 5), max(y0 + j * BLOCK, y0 + 5)
            xb, yb = min(x0 + (i + 1) * BLOCK, x0 + side - 5), min(y0 + (j + 1) * BLOCK, y0 + side - 5)
            xs, ys, sp, h = trees(rng, m, (xa, xb), (ya, yb), a.seed)
            xs, ys, h = np.round(xs, 2), np.round(ys, 2), np.round(h, 1)
            names = [SPECIES[k] for k in sp]
            ids = range(fid + 1, fid + m + 1)
            con.executemany("INSERT INTO trees VALUES (?, ?, ?, ?)",
                            ((k, head + struct.pack("<dd", x, y), s, hh)
                             for k, x, y, s, hh in zip(ids, xs.tolist(), ys.tolist(), names, h.tolist())))
            con.executemany("INSERT INTO rtree_trees_geom VALUES (?, ?, ?, ?, ?)",
                            ((k, x, x, y, y) for k, x, y in zip(ids, xs.tolist(), ys.tolist())))
            fid += m
            written += m
            lo_x, lo_y = min(lo_x, xs.min()), min(lo_y, ys.min())
            hi_x, hi_y = max(hi_x, xs.max()), max(hi_y, ys.max())
        con.commit()
        print(f"\r{written}/{a.plants} trees", end="", file=sys.stderr, flush=True)
    print(file=sys.stderr)
    con.execute("INSERT INTO gpkg_contents (table_name, data_type, identifier, min_x, min_y, max_x, max_y, srs_id) "
                "VALUES ('trees', 'features', 'trees', ?, ?, ?, ?, 25832)", (lo_x, lo_y, hi_x, hi_y))
    con.execute("INSERT INTO gpkg_geometry_columns VALUES ('trees', 'geom', 'POINT', 25832, 0, 0)")
    con.execute("INSERT INTO gpkg_ogr_contents VALUES ('trees', ?)", (written,))
    con.execute("INSERT INTO gpkg_extensions VALUES ('trees', 'geom', 'gpkg_rtree_index', "
                "'http://www.geopackage.org/spec120/#extension_rtree', 'write-only')")
    # The standard's triggers keep the R-tree in step with later edits (as OGR writes them).
    t, c, r = "trees", "geom", "rtree_trees_geom"
    con.executescript(f"""
CREATE TRIGGER {r}_insert AFTER INSERT ON {t} WHEN (new.{c} NOT NULL AND NOT ST_IsEmpty(NEW.{c}))
BEGIN INSERT OR REPLACE INTO {r} VALUES (NEW.fid, ST_MinX(NEW.{c}), ST_MaxX(NEW.{c}), ST_MinY(NEW.{c}), ST_MaxY(NEW.{c})); END;
CREATE TRIGGER {r}_update1 AFTER UPDATE OF {c} ON {t} WHEN OLD.fid = NEW.fid AND (NEW.{c} NOTNULL AND NOT ST_IsEmpty(NEW.{c}))
BEGIN INSERT OR REPLACE INTO {r} VALUES (NEW.fid, ST_MinX(NEW.{c}), ST_MaxX(NEW.{c}), ST_MinY(NEW.{c}), ST_MaxY(NEW.{c})); END;
CREATE TRIGGER {r}_update2 AFTER UPDATE OF {c} ON {t} WHEN OLD.fid = NEW.fid AND (NEW.{c} ISNULL OR ST_IsEmpty(NEW.{c}))
BEGIN DELETE FROM {r} WHERE id = OLD.fid; END;
CREATE TRIGGER {r}_update3 AFTER UPDATE ON {t} WHEN OLD.fid != NEW.fid AND (NEW.{c} NOTNULL AND NOT ST_IsEmpty(NEW.{c}))
BEGIN DELETE FROM {r} WHERE id = OLD.fid; INSERT OR REPLACE INTO {r} VALUES (NEW.fid, ST_MinX(NEW.{c}), ST_MaxX(NEW.{c}), ST_MinY(NEW.{c}), ST_MaxY(NEW.{c})); END;
CREATE TRIGGER {r}_update4 AFTER UPDATE ON {t} WHEN OLD.fid != NEW.fid AND (NEW.{c} ISNULL OR ST_IsEmpty(NEW.{c}))
BEGIN DELETE FROM {r} WHERE id IN (OLD.fid, NEW.fid); END;
CREATE TRIGGER {r}_delete AFTER DELETE ON {t} WHEN old.{c} NOT NULL
BEGIN DELETE FROM {r} WHERE id = OLD.fid; END;
""")
    con.commit()
    con.close()


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--plants", type=int, required=True)
    ap.add_argument("--out", required=True)
    ap.add_argument("--seed", type=int, default=7)
    ap.add_argument("--writer", choices=["ogr", "sqlite"], default="ogr")
    a = ap.parse_args()
    os.makedirs(a.out, exist_ok=True)
    side = math.sqrt(a.plants / MEAN_DENSITY * 10_000.0)
    side = max(side, 800.0)
    x0, y0 = ORIGIN
    spacing = 20.0
    cols = int(math.ceil(side / spacing)) + 1
    # DEM: row 0 north.
    e = x0 + np.arange(cols) * spacing
    n = y0 + side - np.arange(cols) * spacing
    ee, nn = np.meshgrid(e, n)
    z = hills(ee, nn).astype(np.float32)
    srs = osr.SpatialReference()
    srs.ImportFromEPSG(25832)
    dem = gdal.GetDriverByName("GTiff").Create(os.path.join(a.out, "dem.tif"), cols, cols, 1, gdal.GDT_Float32,
                                               options=["COMPRESS=DEFLATE", "TILED=YES"])
    dem.SetGeoTransform((x0 - spacing / 2, spacing, 0, y0 + side + spacing / 2, 0, -spacing))
    dem.SetProjection(srs.ExportToWkt())
    dem.GetRasterBand(1).WriteArray(z)
    dem = None

    gpkg = os.path.join(a.out, "trees.gpkg")
    if os.path.exists(gpkg):
        os.remove(gpkg)
    if a.writer == "ogr":
        write_with_ogr(a, x0, y0, side, gpkg)
    else:
        write_with_sqlite(a, x0, y0, side, gpkg, srs.ExportToWkt())

    # Read back with OGR: count, extent, and that the rows hold what was written.
    ds = ogr.Open(gpkg)
    lyr = ds.GetLayer("trees")
    count = lyr.GetFeatureCount()
    assert count == a.plants, f"OGR counts {count} rows, {a.plants} written"
    minx, maxx, miny, maxy = lyr.GetExtent()
    assert x0 <= minx and maxx <= x0 + side and y0 <= miny and maxy <= y0 + side, (minx, maxx, miny, maxy)
    lyr.SetSpatialFilterRect(x0 + side / 2, y0 + side / 2, x0 + side / 2 + 100, y0 + side / 2 + 100)
    inside = lyr.GetFeatureCount()
    assert 250 <= inside <= 900, f"{inside} trees in the central hectare (300-800 per ha)"
    has_rtree = ds.ExecuteSQL("SELECT HasSpatialIndex('trees', 'geom')")
    assert has_rtree.GetNextFeature().GetField(0) == 1, "no R-tree"
    ds.ReleaseResultSet(has_rtree)
    ds = None

    cx, cy = x0 + side / 2, y0 + side / 2
    with open(os.path.join(a.out, "scene.toml"), "w") as f:
        f.write(f"""# {a.plants} trees for `sylva bench stream`, made by scripts/make_stream_landscape.py.
seed = {a.seed}

[terrain]
heightmap = "dem.tif"

[sun]
azimuth = 215.0
elevation = 30.0

[camera]
keys = [[{cx - 300:.1f}, {cy - 40:.1f}], [{cx:.1f}, {cy + 20:.1f}], [{cx + 300:.1f}, {cy - 10:.1f}]]
eye_height = 1.7

[ground]
cover = "forest_floor"
""")
        for s in SPECIES:
            f.write(f'\n[[species]]\nbuiltin = "{s}"\n')
        f.write('\n[[inventory]]\nfile = "trees.gpkg"\n')
    print(f"{a.out}: {a.plants} trees over {side / 1000:.2f} km x {side / 1000:.2f} km, central hectare {inside}")


if __name__ == "__main__":
    main()
