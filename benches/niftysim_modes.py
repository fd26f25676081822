#!/usr/bin/env python3
"""Where a compression result differs from NiftySim's, by mode.

    python3 benches/niftysim_modes.py OUT/deformed.vtu \
        ../shared/data/niftysim-breast-compression/volmesh3_compressed.vtk \
        ../shared/data/niftysim-breast-compression/volmesh3.vtk

Prints the nodal distance from NiftySim's compressed mesh (RMS, largest, per axis), then what
is left after taking out, by least squares, the affine x-y shear and turn
(d_x = t_x + a Y, d_y = t_y + b X in the reference coordinates X, Y), then after a rigid
alignment (Kabsch), then after a full affine map. Between frictionless plates along y, on a
chest wall held only in z, the shear/turn is the mode that only the stabilization's springs
hold in a static solve and only inertia in NiftySim's explicit dynamics (benches/README.md,
"The NiftySim breast"). Needs numpy.
"""
import base64
import re
import sys

import numpy as np


def vtu_point_arrays(path):
    """The named arrays of a mammasim .vtu (inline binary, UInt64 headers)."""
    text = open(path).read()
    types = {"Float64": "<f8", "Float32": "<f4", "Int64": "<i8", "Int32": "<i4", "UInt8": "u1"}
    out = {}
    for m in re.finditer(r'<DataArray ([^>]*)format="binary">([^<]*)</DataArray>', text):
        attrs = dict(re.findall(r'(\w+)="([^"]*)"', m.group(1)))
        raw = base64.b64decode(m.group(2).strip())
        n = int.from_bytes(raw[:8], "little")
        a = np.frombuffer(raw[8 : 8 + n], dtype=types[attrs["type"]])
        nc = int(attrs.get("NumberOfComponents", 1))
        if "Name" in attrs:
            out.setdefault(attrs["Name"], a.reshape(-1, nc) if nc > 1 else a)
    return out


def legacy_vtk_points(path):
    """The POINTS of a legacy ASCII .vtk."""
    tokens = open(path).read().split()
    i = tokens.index("POINTS")
    n = int(tokens[i + 1])
    return np.array(tokens[i + 3 : i + 3 + 3 * n], dtype=float).reshape(n, 3)


def rms(e):
    return float(np.sqrt((e**2).sum(1).mean()))


def main():
    if len(sys.argv) != 4:
        sys.exit(__doc__)
    arrays = vtu_point_arrays(sys.argv[1])
    x0 = legacy_vtk_points(sys.argv[3])
    ours = x0 + arrays["displacement"]
    ref = legacy_vtk_points(sys.argv[2])
    if ours.shape != ref.shape:
        sys.exit(f"{ours.shape[0]} nodes against the reference's {ref.shape[0]}")
    d = ours - ref
    axis = lambda e: np.sqrt((e**2).mean(0)).round(3).tolist()
    print(f"nodes {len(d)}: RMS {rms(d):.3f} mm, largest {np.sqrt((d**2).sum(1)).max():.2f} mm, per axis {axis(d)}")

    one = np.ones(len(x0))
    ax = np.column_stack([one, x0[:, 1]])
    ay = np.column_stack([one, x0[:, 0]])
    cx, *_ = np.linalg.lstsq(ax, d[:, 0], rcond=None)
    cy, *_ = np.linalg.lstsq(ay, d[:, 1], rcond=None)
    e = d.copy()
    e[:, 0] -= ax @ cx
    e[:, 1] -= ay @ cy
    print(f"without the x-y shear/turn (d_x = {cx[1]:+.4f} Y, d_y = {cy[1]:+.4f} X): RMS {rms(e):.3f} mm, per axis {axis(e)}")

    p = ours - ours.mean(0)
    q = ref - ref.mean(0)
    u, _, vt = np.linalg.svd(p.T @ q)
    r = u @ np.diag([1.0, 1.0, np.sign(np.linalg.det(u @ vt))]) @ vt
    turn = np.degrees(np.arccos(np.clip((np.trace(r) - 1) / 2, -1, 1)))
    print(f"after a rigid alignment (a turn of {turn:.2f} deg): RMS {rms(p @ r - q):.3f} mm")

    m = np.column_stack([one, x0])
    c, *_ = np.linalg.lstsq(m, d, rcond=None)
    print(f"without a full affine map: RMS {rms(d - m @ c):.3f} mm")


if __name__ == "__main__":
    main()
