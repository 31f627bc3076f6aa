#!/usr/bin/env python3
"""Checks `sylva sun` against pvlib's NREL SPA (an independent implementation) on random
instants 1950–2100 at latitudes within ±66°, any longitude and UTC offsets of −12…+14 h:
azimuth and elevation within 0.01° where the sun is above −1°.

    pip install pvlib
    python3 scripts/check_sun_pvlib.py [--sylva target/release/sylva] [--n 1000] [--seed 1]
"""
import argparse
import json
import random
import subprocess
import sys

import pandas as pd
import pvlib


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument('--sylva', default='target/release/sylva')
    ap.add_argument('--n', type=int, default=1000)
    ap.add_argument('--seed', type=int, default=1)
    a = ap.parse_args()
    rng = random.Random(a.seed)
    t0, t1 = pd.Timestamp('1950-01-01', tz='UTC').value // 10**9, pd.Timestamp('2100-12-31', tz='UTC').value // 10**9
    worst = {'azimuth': 0.0, 'elevation': 0.0}
    compared = 0
    for _ in range(a.n):
        unix = rng.randrange(t0, t1)
        lat, lon = rng.uniform(-66, 66), rng.uniform(-180, 180)
        offset_min = rng.randrange(-12 * 60, 14 * 60 + 1, 15)
        local = pd.Timestamp(unix, unit='s', tz='UTC') + pd.Timedelta(minutes=offset_min)
        sign = '+' if offset_min >= 0 else '-'
        off = f'{sign}{abs(offset_min) // 60:02d}:{abs(offset_min) % 60:02d}'
        date = local.strftime('%Y-%m-%dT%H:%M:%S') + off
        out = subprocess.run([a.sylva, 'sun', '--date', date, '--lat', repr(lat), '--lon', repr(lon), '--json', '-'],
                             capture_output=True, text=True, check=True)
        s = json.loads(out.stdout)
        ref = pvlib.solarposition.spa_python(pd.DatetimeIndex([pd.Timestamp(unix, unit='s', tz='UTC')]), lat, lon,
                                             altitude=0, pressure=101325, temperature=12, delta_t=67)
        el, az = float(ref['apparent_elevation'].iloc[0]), float(ref['azimuth'].iloc[0])
        if el < -1.0:
            continue
        compared += 1
        d_el = abs(s['elevation_deg'] - el)
        d_az = abs((s['azimuth_deg'] - az + 180) % 360 - 180)
        worst['elevation'] = max(worst['elevation'], d_el)
        worst['azimuth'] = max(worst['azimuth'], d_az)
        if d_el > 0.01 or d_az > 0.01:
            print(f'MISMATCH {date} {lat} {lon}: sylva {s["azimuth_deg"]}, {s["elevation_deg"]}; pvlib {az}, {el}')
    print(json.dumps({'instants': a.n, 'compared_above_minus_1deg': compared,
                      'worst_azimuth_deg': worst['azimuth'], 'worst_elevation_deg': worst['elevation']}))
    sys.exit(0 if worst['azimuth'] <= 0.01 and worst['elevation'] <= 0.01 else 1)


if __name__ == '__main__':
    main()
