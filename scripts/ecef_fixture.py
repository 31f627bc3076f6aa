"""Writes crates/scene/tests/data/ecef_pyproj.csv: scene origins in several CRSs and where
PROJ (through pyproj) puts them in ECEF (EPSG:4978), with the point 100 m grid north of each,
for the test that checks Sylva's 3D Tiles root transform (sylva-scene's geodesy.rs).

    pip install pyproj==3.7.2 && python3 scripts/ecef_fixture.py
"""
import pyproj

ROWS = [
    ("EPSG:25832", 512000.0, 5400000.0),   # UTM 32N, central Europe, near the central meridian
    ("EPSG:25832", 690500.0, 5335100.0),   # far east of the zone: convergence about 2.5°
    ("EPSG:32633", 389000.0, 5819000.0),   # UTM 33N, Berlin
    ("EPSG:2056", 2600000.0, 1200000.0),   # Swiss LV95 (oblique Mercator)
    ("EPSG:27700", 530000.0, 180000.0),    # British National Grid, London
    ("EPSG:3857", 1113194.9, 6800125.5),   # Web Mercator (scale factor about 1.5)
    ("EPSG:32718", 350000.0, 8650000.0),   # UTM 18S, Peru (southern hemisphere)
]

print_rows = ["crs,east,north,x,y,z,north_x,north_y,north_z"]
for crs, e, n in ROWS:
    t = pyproj.Transformer.from_crs(crs, "EPSG:4326", always_xy=True)
    to_ecef = pyproj.Transformer.from_crs("EPSG:4326", "EPSG:4978", always_xy=True)
    lon, lat = t.transform(e, n)
    x, y, z = to_ecef.transform(lon, lat, 0.0)
    lon2, lat2 = t.transform(e, n + 100.0)
    x2, y2, z2 = to_ecef.transform(lon2, lat2, 0.0)
    print_rows.append(f"{crs},{e},{n},{x:.4f},{y:.4f},{z:.4f},{x2:.4f},{y2:.4f},{z2:.4f}")
with open("crates/scene/tests/data/ecef_pyproj.csv", "w") as f:
    f.write("\n".join(print_rows) + "\n")
print("\n".join(print_rows))
