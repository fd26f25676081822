#!/usr/bin/env python3
"""Writes box.vtu with meshio (5.3.5) from box.msh41.msh: the tets only, with the gmsh
physical tags as the integer cell-data array "gmsh:physical" (1 = breast, 2 = chestwall),
binary appended with zlib compression (meshio's default for VTU). Counts: 263 points,
830 tets (532 with tag 1, 298 with tag 2). Run: python3 tests/data/make_vtu_fixture.py"""
import os
import meshio

here = os.path.dirname(os.path.abspath(__file__))
m = meshio.read(os.path.join(here, "box.msh41.msh"))
tets = [(i, c) for i, c in enumerate(m.cells) if c.type == "tetra"]
cells = [meshio.CellBlock("tetra", c.data) for _, c in tets]
phys = [m.cell_data["gmsh:physical"][i] for i, _ in tets]
out = meshio.Mesh(m.points, cells, cell_data={"gmsh:physical": phys})
# drop points no tet uses, keeping order
used = sorted(set(int(n) for c in cells for n in c.data.ravel()))
remap = {old: new for new, old in enumerate(used)}
out = meshio.Mesh(
    m.points[used],
    [meshio.CellBlock("tetra", [[remap[int(n)] for n in t] for t in c.data]) for c in cells],
    cell_data={"gmsh:physical": phys},
)
meshio.write(os.path.join(here, "box.vtu"), out, binary=True)
print(len(out.points), sum(len(c.data) for c in out.cells), [int((p == 1).sum()) for p in phys], [int((p == 2).sum()) for p in phys])
