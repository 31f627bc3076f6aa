#!/usr/bin/env python3
"""Makes a forest landscape of N trees for `sylva bench stream`, with GDAL.

    /usr/bin/python3 scripts/make_stream_landscape.py --plants 10000000 --out target/stream/10000000

Writes into OUT:
  dem.tif       a GeoTIFF DEM (EPSG:25832, 20 m samples) of rolling hills over the extent
  trees.gpkg    a GeoPackage point layer `trees` (species, height), with its R-tree, written
                by ogr2ogr from CSV chunks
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


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--plants", type=int, required=True)
    ap.add_argument("--out", required=True)
    ap.add_argument("--seed", type=int, default=7)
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

    # Trees: rejection-sampled against the density field, chunk by chunk, as CSV for ogr2ogr.
    rng = np.random.default_rng(a.seed)
    csv_path = os.path.join(a.out, "trees.csv")
    written = 0
    with open(csv_path, "w") as f:
        f.write("x,y,species,height\n")
        while written < a.plants:
            m = min(CHUNK, a.plants - written)
            xs = np.empty(0)
            ys = np.empty(0)
            while xs.size < m:
                cx = rng.uniform(x0 + 5, x0 + side - 5, 2 * m)
                cy = rng.uniform(y0 + 5, y0 + side - 5, 2 * m)
                keep = rng.uniform(0, 800, 2 * m) < density_field(cx, cy, a.seed)
                xs = np.concatenate([xs, cx[keep]])
                ys = np.concatenate([ys, cy[keep]])
            xs, ys = xs[:m], ys[:m]
            # Species by 100 m block: each block's main species and its mix.
            block = (np.floor((xs - x0) / 100).astype(np.int64) * 7919 + np.floor((ys - y0) / 100).astype(np.int64))
            main = (block * 2654435761 % 2**32) % len(SPECIES)
            other = rng.integers(0, len(SPECIES), m)
            sp = np.where(rng.uniform(0, 1, m) < 0.7, main, other)
            lo = np.array([HEIGHTS[s][0] for s in SPECIES])[sp]
            hi = np.array([HEIGHTS[s][1] for s in SPECIES])[sp]
            h = lo + (hi - lo) * rng.uniform(0, 1, m)
            names = np.array(SPECIES)[sp]
            lines = [f"{x:.2f},{y:.2f},{s},{hh:.1f}" for x, y, s, hh in zip(xs, ys, names, h)]
            f.write("\n".join(lines))
            f.write("\n")
            written += m
            print(f"\r{written}/{a.plants} trees", end="", file=sys.stderr, flush=True)
    print(file=sys.stderr)
    gpkg = os.path.join(a.out, "trees.gpkg")
    if os.path.exists(gpkg):
        os.remove(gpkg)
    subprocess.run(["ogr2ogr", "-f", "GPKG", gpkg, csv_path, "-nln", "trees", "-a_srs", "EPSG:25832",
                    "-oo", "X_POSSIBLE_NAMES=x", "-oo", "Y_POSSIBLE_NAMES=y", "-oo", "AUTODETECT_TYPE=YES",
                    "-gt", "500000", "--config", "OGR_SQLITE_SYNCHRONOUS", "OFF", "-nlt", "POINT"], check=True)
    os.remove(csv_path)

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
