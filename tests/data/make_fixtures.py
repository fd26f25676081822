#!/usr/bin/env python3
"""Regenerates the Gmsh / Abaqus mesh fixtures used by tests/io_gmsh_abaqus.rs.

Requires the real tools: ``pip install gmsh meshio`` (the ``gmsh`` wheel ships the mesher).
Run from anywhere: ``python3 tests/data/make_fixtures.py``; it writes next to itself.

The body: two stacked boxes (mm), meshed conformingly with the OpenCASCADE kernel.

* "chestwall": the box [0, 80] x [0, 60] x [0, 15] (physical volume, tag 2),
* "breast":    the box [0, 80] x [0, 60] x [15, 55] (physical volume, tag 1),
* "posterior": the bottom face z = 0 of the chestwall (physical surface, tag 3),
* "nipple":    a point (40, 30, 55) embedded in the top face (physical point, tag 4).

Outputs (each < 200 KB):

* ``box.msh41.msh``     Gmsh 4.1 ASCII,
* ``box.msh41bin.msh``  Gmsh 4.1 binary (little endian, 8-byte size_t),
* ``box.msh22.msh``     Gmsh 2.2 ASCII,
* ``box_o2.msh41.msh``  Gmsh 4.1 ASCII, the same mesh made second order (10-node tets,
  6-node triangles),
* ``box.inp``           Abaqus, written by meshio from ``box.msh41.msh`` (tets as C3D4, the
  posterior triangles as R3D3 with an ELSET, cell sets as ELSETs). meshio writes neither
  sections nor surfaces nor node sets, so this script appends, after meshio's output, a
  ``*SOLID SECTION`` per region, a ``*NSET`` "posterior" (nodes of the posterior triangles)
  and "nipple", and a ``*SURFACE, TYPE=ELEMENT, NAME=posterior`` in element-face form
  (``<elset>, S<k>`` with Abaqus' C3D4 face numbering) found from the tets.

Counts printed by this script with gmsh 4.15.2 / meshio 5.3.5 for the committed files
(tests/io_gmsh_abaqus.rs asserts them; the output is deterministic, rerunning gives the same
bytes):

    first order: nodes in file 263 (all used by tets)
      breast:    dim 3, 532 elements (tets), 187 distinct nodes
      chestwall: dim 3, 298 elements (tets), 126 distinct nodes
      posterior: dim 2,  76 elements (triangles), 50 distinct nodes
      nipple:    dim 0,   1 element, 1 node (node tag 13, at (40, 30, 55))
    box.msh41.msh 31457 bytes, box.msh41bin.msh 48471 bytes, box.msh22.msh 33958 bytes
    second order: nodes in file 1570; breast 532 tets (1072 nodes), chestwall 298 tets
      (673 nodes), posterior 76 triangles (175 nodes), nipple 1 node;
      box_o2.msh41.msh 115414 bytes
    box.inp: 41656 bytes; 263 nodes, 830 C3D4, 76 R3D3, posterior nodes 50,
      posterior faces per S-number [24, 15, 15, 22] (S1..S4), nipple node id 13
"""

import os
import sys

import gmsh
import meshio
import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
SIZE = 14.0  # target element size, mm: a coarse mesh of a few hundred tets


def build():
    gmsh.model.add("box")
    occ = gmsh.model.occ
    chest = occ.addBox(0, 0, 0, 80, 60, 15)
    breast = occ.addBox(0, 0, 15, 80, 60, 40)
    occ.fragment([(3, chest)], [(3, breast)])
    p = occ.addPoint(40, 30, 55)
    occ.synchronize()

    vols = {}
    for dim, tag in gmsh.model.getEntities(3):
        bb = gmsh.model.getBoundingBox(dim, tag)
        vols["chestwall" if bb[5] < 20 else "breast"] = tag
    eps = 1e-6
    bottom = gmsh.model.getEntitiesInBoundingBox(-eps, -eps, -eps, 80 + eps, 60 + eps, eps, 2)
    top = gmsh.model.getEntitiesInBoundingBox(
        -eps, -eps, 55 - eps, 80 + eps, 60 + eps, 55 + eps, 2
    )
    assert len(bottom) == 1 and len(top) == 1, (bottom, top)
    gmsh.model.mesh.embed(0, [p], 2, top[0][1])

    gmsh.model.addPhysicalGroup(3, [vols["breast"]], 1, name="breast")
    gmsh.model.addPhysicalGroup(3, [vols["chestwall"]], 2, name="chestwall")
    gmsh.model.addPhysicalGroup(2, [bottom[0][1]], 3, name="posterior")
    gmsh.model.addPhysicalGroup(0, [p], 4, name="nipple")

    gmsh.option.setNumber("Mesh.MeshSizeMin", SIZE)
    gmsh.option.setNumber("Mesh.MeshSizeMax", SIZE)
    gmsh.option.setNumber("Mesh.Algorithm3D", 1)  # Delaunay
    gmsh.option.setNumber("General.NumThreads", 1)
    gmsh.option.setNumber("Mesh.RandomSeed", 1)
    gmsh.model.mesh.generate(3)


def counts(label):
    tags, _, _ = gmsh.model.mesh.getNodes()
    out = {"nodes": len(tags)}
    for dim, ptag in gmsh.model.getPhysicalGroups():
        name = gmsh.model.getPhysicalName(dim, ptag)
        n = 0
        nodes = set()
        for ent in gmsh.model.getEntitiesForPhysicalGroup(dim, ptag):
            types, etags, enodes = gmsh.model.mesh.getElements(dim, ent)
            for t, et, en in zip(types, etags, enodes):
                n += len(et)
                nodes.update(int(x) for x in en)
        out[name] = (dim, n, len(nodes))
    print(f"{label}: nodes in file {out['nodes']}")
    for k, v in out.items():
        if k != "nodes":
            print(f"  {k}: dim {v[0]}, {v[1]} elements, {v[2]} distinct nodes")
    return out


def write(name, version, binary):
    gmsh.option.setNumber("Mesh.MshFileVersion", version)
    gmsh.option.setNumber("Mesh.Binary", 1 if binary else 0)
    path = os.path.join(HERE, name)
    gmsh.write(path)
    print(f"wrote {name}: {os.path.getsize(path)} bytes")


# Abaqus C3D4 faces (1-based local nodes): S1=(1,2,3), S2=(1,4,2), S3=(2,4,3), S4=(3,4,1).
ABAQUS_FACES = [(0, 1, 2), (0, 3, 1), (1, 3, 2), (2, 3, 0)]


def write_inp():
    m = meshio.read(os.path.join(HERE, "box.msh41.msh"))
    keep = [i for i, c in enumerate(m.cells) if c.type in ("tetra", "triangle")]
    cells = [m.cells[i] for i in keep]
    cell_sets = {}
    for k, v in m.cell_sets.items():
        if k.startswith("gmsh:"):
            continue
        sub = [v[i] for i in keep]
        if any(len(s) > 0 for s in sub):
            cell_sets[k] = sub
    out = meshio.Mesh(m.points, cells, cell_sets=cell_sets)
    path = os.path.join(HERE, "box.inp")
    meshio.write(path, out, file_format="abaqus")

    # Element ids as meshio numbers them: consecutive over the cell blocks, from 1.
    tets = []
    tris = []
    eid = 0
    tet_ids = []
    for ic, c in enumerate(cells):
        for row in c.data:
            eid += 1
            if c.type == "tetra":
                tets.append([int(x) for x in row])
                tet_ids.append(eid)
        if c.type == "triangle":
            sets = [k for k, v in cell_sets.items() if len(v[ic]) > 0]
            assert sets == ["posterior"], sets
            tris.extend([int(x) for x in row] for row in c.data)
    face_of = {}
    for t, e in zip(tets, tet_ids):
        for k, f in enumerate(ABAQUS_FACES):
            face_of[tuple(sorted(t[i] for i in f))] = (e, k + 1)
    by_face = {k: [] for k in range(1, 5)}
    for tri in tris:
        e, k = face_of[tuple(sorted(tri))]
        by_face[k].append(e)
    posterior_nodes = sorted({n for tri in tris for n in tri})
    nipple = [
        i
        for i, p in enumerate(m.points)
        if np.allclose(p, [40.0, 30.0, 55.0], atol=1e-9, rtol=0)
    ]
    assert len(nipple) == 1

    def ids(lst):
        return "\n".join(
            ", ".join(str(x) for x in lst[i : i + 8]) for i in range(0, len(lst), 8)
        )

    with open(path, "a") as f:
        f.write("** Appended by make_fixtures.py (meshio writes no sections or surfaces)\n")
        f.write("*Solid Section, elset=breast, material=breast\n,\n")
        f.write("*SOLID SECTION, ELSET=chestwall, MATERIAL=chestwall\n")
        f.write("*NSET, NSET=posterior\n" + ids([n + 1 for n in posterior_nodes]) + "\n")
        f.write(f"*Nset, nset=nipple\n{nipple[0] + 1}\n")
        for k in range(1, 5):
            if by_face[k]:
                f.write(f"*ELSET, ELSET=_posterior_S{k}\n" + ids(by_face[k]) + "\n")
        f.write("*SURFACE, TYPE=ELEMENT, NAME=posterior\n")
        for k in range(1, 5):
            if by_face[k]:
                f.write(f"_posterior_S{k}, S{k}\n")
    n_tris = len(tris)
    print(
        f"wrote box.inp: {os.path.getsize(path)} bytes; {len(m.points)} nodes, "
        f"{len(tets)} C3D4, {n_tris} R3D3, posterior nodes {len(posterior_nodes)}, "
        f"faces per S-number {[len(by_face[k]) for k in range(1, 5)]}, "
        f"nipple node id {nipple[0] + 1}"
    )


def main():
    gmsh.initialize(sys.argv[:1])
    gmsh.option.setNumber("General.Terminal", 0)
    print(f"gmsh {gmsh.__version__}, meshio {meshio.__version__}")
    build()
    counts("first order")
    write("box.msh41.msh", 4.1, False)
    write("box.msh41bin.msh", 4.1, True)
    write("box.msh22.msh", 2.2, False)
    gmsh.model.mesh.setOrder(2)
    counts("second order")
    write("box_o2.msh41.msh", 4.1, False)
    gmsh.finalize()
    write_inp()


if __name__ == "__main__":
    main()
