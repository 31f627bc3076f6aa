#!/usr/bin/python3
"""Makes the landscape test data (tests/data/landscape/) and the park scene (data/scenes/park/)
with GDAL/OGR, the tools users' DEMs and vector files come from, and records what GDAL itself
reads back (georeference, EPSG, nodata, samples, polygon areas) in expected.json, so the Rust
tests compare Sylva's readers with an independent implementation.

Needs Debian's gdal-bin and python3-gdal:  /usr/bin/python3 scripts/make_landscapes.py
"""
import json
import math
import os
import random

import numpy as np
from osgeo import gdal, ogr, osr

gdal.UseExceptions()
ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
TEST = os.path.join(ROOT, "tests/data/landscape")
PARK = os.path.join(ROOT, "data/scenes/park")
EPSG = 25832


def srs(code):
    s = osr.SpatialReference()
    s.ImportFromEPSG(code)
    s.SetAxisMappingStrategy(osr.OAMS_TRADITIONAL_GIS_ORDER)
    return s


TO_WGS84 = osr.CoordinateTransformation(srs(EPSG), srs(4326))
FROM_WGS84 = osr.CoordinateTransformation(srs(4326), srs(EPSG))


def lonlat(e, n):
    lon, lat, _ = TO_WGS84.TransformPoint(e, n)
    return [round(lon, 9), round(lat, 9)]


def write_tif(path, array, corner, pixel, dtype, options, nodata=None, point=False, epsg=EPSG):
    rows, cols = array.shape
    mem = gdal.GetDriverByName("MEM").Create("", cols, rows, 1, dtype)
    mem.SetGeoTransform([corner[0], pixel, 0.0, corner[1], 0.0, -pixel])
    mem.SetProjection(srs(epsg).ExportToWkt())
    band = mem.GetRasterBand(1)
    if nodata is not None:
        band.SetNoDataValue(nodata)
    band.WriteArray(array)
    if point:
        mem.SetMetadataItem("AREA_OR_POINT", "Point")
    gdal.GetDriverByName("GTiff").CreateCopy(path, mem, options=options)


def describe(path):
    """What GDAL reads back: sample-centre georeference, EPSG, nodata and some samples."""
    ds = gdal.Open(path)
    gt = ds.GetGeoTransform()
    band = ds.GetRasterBand(1)
    arr = band.ReadAsArray().astype(np.float64)
    s = osr.SpatialReference(wkt=ds.GetProjection())
    s.AutoIdentifyEPSG()
    nodata = band.GetNoDataValue()
    point = ds.GetMetadataItem("AREA_OR_POINT") == "Point"
    picks = [(0, 0), (ds.RasterXSize - 1, ds.RasterYSize - 1), (17, 23), (60, 11)]
    return {
        "cols": ds.RasterXSize,
        "rows": ds.RasterYSize,
        # GDAL's geotransform is pixel-corner based even for PixelIsPoint files.
        "first": [gt[0] + 0.5 * gt[1], gt[3] + 0.5 * gt[5]],
        "spacing": [gt[1], -gt[5]],
        "epsg": int(s.GetAuthorityCode(None)) if s.GetAuthorityCode(None) else None,
        "nodata": nodata,
        "nodata_count": int(np.sum(arr == nodata)) if nodata is not None else 0,
        "point": point,
        "samples": [[i, j, float(arr[j, i])] for i, j in picks],
    }


def bilinear(arr, first, spacing, e, n):
    u = (e - first[0]) / spacing[0]
    v = (first[1] - n) / spacing[1]
    i, j = min(int(math.floor(u)), arr.shape[1] - 2), min(int(math.floor(v)), arr.shape[0] - 2)
    fu, fv = u - i, v - j
    top = arr[j, i] * (1 - fu) + arr[j, i + 1] * fu
    bottom = arr[j + 1, i] * (1 - fu) + arr[j + 1, i + 1] * fu
    return top * (1 - fv) + bottom * fv


def ogr_area(coords_lonlat_rings):
    """Area in m² (EPSG:25832) of a polygon given as WGS84 rings, by OGR."""
    poly = ogr.Geometry(ogr.wkbPolygon)
    for ring in coords_lonlat_rings:
        r = ogr.Geometry(ogr.wkbLinearRing)
        for lon, lat in ring:
            r.AddPoint_2D(lon, lat)
        poly.AddGeometry(r)
    poly.AssignSpatialReference(srs(4326))
    poly.TransformTo(srs(EPSG))
    return poly.GetArea()


def test_data():
    os.makedirs(TEST, exist_ok=True)
    corner, pixel, cols, rows = (512000.0, 5400200.0), 2.0, 97, 81
    e = corner[0] + (np.arange(cols) + 0.5) * pixel
    n = corner[1] - (np.arange(rows) + 0.5) * pixel
    E, N = np.meshgrid(e - 512000.0, n - 5400000.0)
    h = 310 + 12 * np.sin(E / 40) + 8 * np.cos(N / 33) + 0.05 * E
    holes = h.copy()
    holes[30:32, 40:43] = -9999.0
    files = {
        "dem_f32_deflate_tiled.tif": (holes, gdal.GDT_Float32, ["COMPRESS=DEFLATE", "TILED=YES", "BLOCKXSIZE=32", "BLOCKYSIZE=32"], -9999.0, False),
        "dem_i16_lzw.tif": (np.round(h), gdal.GDT_Int16, ["COMPRESS=LZW"], None, False),
        "dem_u16_point.tif": (np.round(h), gdal.GDT_UInt16, [], None, True),
        "dem_u8.tif": (np.round(h - 250), gdal.GDT_Byte, [], None, False),
        "dem_i16_lzw_tiled_predictor.tif": (np.round(h), gdal.GDT_Int16, ["COMPRESS=LZW", "PREDICTOR=2", "TILED=YES", "BLOCKXSIZE=16", "BLOCKYSIZE=16"], None, False),
        "dem_u32_lzw_tiled.tif": (np.round(h), gdal.GDT_UInt32, ["COMPRESS=LZW", "TILED=YES", "BLOCKXSIZE=16", "BLOCKYSIZE=16"], None, False),
    }
    expected = {"dems": {}}
    for name, (arr, dtype, opts, nodata, point) in files.items():
        path = os.path.join(TEST, name)
        write_tif(path, arr, corner, pixel, dtype, opts, nodata, point)
        expected["dems"][name] = describe(path)
    write_tif(os.path.join(TEST, "dem_geographic.tif"), h[:10, :10], (9.0, 48.8), 0.0001, gdal.GDT_Float32, [], epsg=4326)
    # A 16-bit PNG heightmap of the same ground: centimetres above 250 m.
    png = np.round((h - 250) * 100).astype(np.uint16)
    mem = gdal.GetDriverByName("MEM").Create("", cols, rows, 1, gdal.GDT_UInt16)
    mem.GetRasterBand(1).WriteArray(png)
    gdal.GetDriverByName("PNG").CreateCopy(os.path.join(TEST, "heightmap.png"), mem)
    os.remove(os.path.join(TEST, "heightmap.png.aux.xml")) if os.path.exists(os.path.join(TEST, "heightmap.png.aux.xml")) else None
    expected["png"] = {"corner": list(corner), "pixel": pixel, "samples": [[i, j, float(png[j, i]) * 0.01 + 250] for i, j in [(0, 0), (96, 80), (17, 23)]]}

    # The inventory as a European export: `;`-separated, its own column names, Latin species.
    rng = random.Random(5)
    species = ["Quercus robur", "Fagus sylvatica", "Corylus avellana"]
    f32 = describe(os.path.join(TEST, "dem_f32_deflate_tiled.tif"))
    arr = gdal.Open(os.path.join(TEST, "dem_i16_lzw.tif")).ReadAsArray().astype(np.float64)
    first = [corner[0] + pixel / 2, corner[1] - pixel / 2]
    trees = []
    with open(os.path.join(TEST, "trees.csv"), "w") as f:
        f.write("Nr;Rechtswert;Hochwert;Baumart;Hoehe_m;Krone_m;Bemerkung\n")
        for k in range(40):
            te = round(first[0] + rng.uniform(2, 190), 2)
            tn = round(first[1] - rng.uniform(2, 156), 2)
            sp = species[k % 3]
            height = round(rng.uniform(4, 22) if k % 3 != 2 else rng.uniform(1.5, 4), 1)
            crown = round(height * 0.5, 1)
            f.write(f"{k + 1};{te};{tn};{sp};{height};{crown};gepflanzt 19{50 + k}\n")
            trees.append({"east": te, "north": tn, "species": sp, "height": height, "crown": crown,
                          "z_i16": bilinear(arr, first, [pixel, pixel], te, tn)})
    expected["trees"] = trees
    # The same trees as GeoJSON points in WGS84 (RFC 7946), with English property names.
    feats = [{"type": "Feature", "geometry": {"type": "Point", "coordinates": lonlat(t["east"], t["north"])},
              "properties": {"species": t["species"], "height": t["height"], "id": k}} for k, t in enumerate(trees)]
    with open(os.path.join(TEST, "trees.geojson"), "w") as f:
        json.dump({"type": "FeatureCollection", "features": feats}, f)

    # Stands: a polygon with a hole and a two-part MultiPolygon, in WGS84.
    def ring(pts):
        r = [lonlat(x, y) for x, y in pts]
        return r + [r[0]]
    o = (512000.0, 5400000.0)
    outer = ring([(o[0] + 20, o[1] + 60), (o[0] + 150, o[1] + 60), (o[0] + 150, o[1] + 190), (o[0] + 20, o[1] + 190)])
    hole = ring([(o[0] + 60, o[1] + 100), (o[0] + 60, o[1] + 140), (o[0] + 110, o[1] + 140), (o[0] + 110, o[1] + 100)])
    a = ring([(o[0] + 160, o[1] + 50), (o[0] + 190, o[1] + 50), (o[0] + 190, o[1] + 120)])
    b = ring([(o[0] + 160, o[1] + 140), (o[0] + 190, o[1] + 140), (o[0] + 190, o[1] + 190), (o[0] + 160, o[1] + 190)])
    stands = {"type": "FeatureCollection", "features": [
        {"type": "Feature", "geometry": {"type": "Polygon", "coordinates": [outer, hole]},
         "properties": {"name": "oak wood", "density": 300, "species": {"Quercus robur": 0.7, "Corylus avellana": 0.3},
                        "min_spacing": 2.0}},
        {"type": "Feature", "geometry": {"type": "MultiPolygon", "coordinates": [[a], [b]]},
         "properties": {"name": "hazel", "density": 800, "species": {"Corylus avellana": 1.0}, "height": [1.5, 3.0]}},
    ]}
    with open(os.path.join(TEST, "stands.geojson"), "w") as f:
        json.dump(stands, f)
    expected["stands"] = [
        {"area_m2": ogr_area([outer, hole]), "density": 300, "min_spacing": 2.0},
        {"area_m2": ogr_area([a]) + ogr_area([b]), "density": 800},
    ]
    with open(os.path.join(TEST, "expected.json"), "w") as f:
        json.dump(expected, f, indent=1)
    print("test data:", sorted(os.listdir(TEST)))
    for k, v in expected["dems"].items():
        print(f"  {k}: {v['cols']}x{v['rows']} first {v['first']} epsg {v['epsg']} nodata {v['nodata_count']} point {v['point']}")
    print("  stand areas (OGR, m²):", [round(s["area_m2"], 2) for s in expected["stands"]])


def park():
    """A small park: a valley with a stream bed, an avenue, scattered trees, two stands, a walk."""
    os.makedirs(PARK, exist_ok=True)
    corner, pixel, size = (512000.0, 5400300.0), 1.0, 301
    c = (np.arange(size) + 0.5) * pixel
    X, Y = np.meshgrid(c, c)  # Y: metres south of the north edge
    h = 240 + 6 * np.sin(X / 55) * np.cos(Y / 70) + 0.04 * (300 - Y) - 4 * np.exp(-((X - 150 - 20 * np.sin(Y / 40)) ** 2) / 300)
    write_tif(os.path.join(PARK, "dem.tif"), h, corner, pixel, gdal.GDT_Float32,
              ["COMPRESS=DEFLATE", "PREDICTOR=3", "TILED=YES", "BLOCKXSIZE=128", "BLOCKYSIZE=128"])
    rng = random.Random(11)
    rows = []
    # An avenue of limes... drawn as broadleaves: two rows along the walk.
    for k in range(24):
        y = 30 + k * 10
        for side in (-6, 6):
            rows.append((corner[0] + 100 + side, corner[1] - y, "Tilia cordata", rng.uniform(12, 16), rng.uniform(0, 360)))
    # Scattered oaks, pines and shrubs on the slopes.
    for k in range(260):
        x, y = rng.uniform(8, 292), rng.uniform(8, 292)
        if abs(x - 100) < 12 or abs(x - 150 - 20 * math.sin(y / 40)) < 6:
            continue
        sp = rng.choices(["Quercus robur", "Pinus sylvestris", "Corylus avellana"], [0.4, 0.25, 0.35])[0]
        height = {"Quercus robur": rng.uniform(10, 20), "Pinus sylvestris": rng.uniform(12, 22), "Corylus avellana": rng.uniform(2, 4)}[sp]
        rows.append((corner[0] + x, corner[1] - y, sp, height, rng.uniform(0, 360)))
    with open(os.path.join(PARK, "trees.csv"), "w") as f:
        f.write("tree_id,easting,northing,species_latin,tree_height_m,rotation\n")
        for k, (e, n, sp, height, rot) in enumerate(rows):
            f.write(f"{k + 1},{e:.2f},{n:.2f},{sp},{height:.1f},{rot:.0f}\n")

    def ring(pts):
        r = [lonlat(corner[0] + x, corner[1] - y) for x, y in pts]
        return r + [r[0]]
    meadow = ring([(180, 20), (285, 25), (290, 120), (200, 130), (175, 70)])
    pond = ring([(220, 60), (240, 60), (245, 80), (225, 85)])
    thicket = ring([(20, 200), (80, 190), (85, 280), (15, 285)])
    stands = {"type": "FeatureCollection", "features": [
        {"type": "Feature", "geometry": {"type": "Polygon", "coordinates": [meadow, pond]},
         "properties": {"name": "flower meadow", "density": 6000, "species": {"poppy": 0.4, "cornflower": 0.35, "buttercup": 0.25}, "cover": "meadow"}},
        {"type": "Feature", "geometry": {"type": "Polygon", "coordinates": [thicket]},
         "properties": {"name": "hazel thicket", "density": 500, "species": {"Corylus avellana": 1.0}, "min_spacing": 2.5, "height": [2.0, 4.0], "cover": "forest_floor"}},
    ]}
    with open(os.path.join(PARK, "stands.geojson"), "w") as f:
        json.dump(stands, f)
    walk = [lonlat(corner[0] + x, corner[1] - y) for x, y in [(100, 290), (100, 200), (105, 120), (140, 70), (200, 40), (250, 100), (200, 160), (120, 230)]]
    with open(os.path.join(PARK, "walk.geojson"), "w") as f:
        json.dump({"type": "FeatureCollection", "features": [
            {"type": "Feature", "geometry": {"type": "LineString", "coordinates": walk}, "properties": {"name": "walk"}}]}, f)
    print("park:", len(rows), "inventory rows;", sorted(os.listdir(PARK)))


def landcover():
    """A land-cover raster over the test DEM's extent, ESA WorldCover class codes (10 tree
    cover, 30 grassland, 40 cropland, 80 water, 0 nodata), 5 m pixels, LZW; and the classes
    GDAL reads at some points (landcover.json)."""
    corner, pixel, cols, rows = (512000.0, 5400200.0), 5.0, 39, 33
    codes = np.full((rows, cols), 30, dtype=np.uint8)
    codes[:, :12] = 10
    codes[20:, 25:] = 40
    codes[5:9, 15:22] = 80
    codes[14, 30] = 0
    path = os.path.join(TEST, "landcover_u8_lzw.tif")
    write_tif(path, codes, corner, pixel, gdal.GDT_Byte, ["COMPRESS=LZW"], nodata=0)
    ds = gdal.Open(path)
    gt = ds.GetGeoTransform()
    arr = ds.GetRasterBand(1).ReadAsArray()
    rng = random.Random(11)
    points = []
    for _ in range(60):
        e = gt[0] + rng.uniform(1, cols * pixel - 1)
        n = gt[3] - rng.uniform(1, rows * pixel - 1)
        i, j = int((e - gt[0]) / gt[1]), int((n - gt[3]) / gt[5])
        if arr[j, i] != 0:
            points.append({"east": round(e, 3), "north": round(n, 3), "code": int(arr[j, i])})
    # The centre of a pixel of each class (water included).
    for j, i in [(6, 18), (25, 30), (3, 3), (1, 20)]:
        points.append({"east": gt[0] + (i + 0.5) * gt[1], "north": gt[3] + (j + 0.5) * gt[5], "code": int(arr[j, i])})
    with open(os.path.join(TEST, "landcover.json"), "w") as f:
        json.dump({"file": "landcover_u8_lzw.tif", "nodata": 0, "points": points}, f, indent=1)
    print("landcover:", len(points), "points, codes", sorted(set(p["code"] for p in points)))


if __name__ == "__main__":
    test_data()
    park()
    landcover()
