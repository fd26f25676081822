#!/usr/bin/env python3
"""Writes the fuzzers' starting inputs, fuzz/seeds/<target>/: small valid files of each format
and variant a reader accepts (ASCII and binary, each VTK encoding, Gmsh 2.2 and 4.1), so the
fuzzer starts from inputs that reach deep into each reader. Standard library only.

    python3 fuzz/make_seeds.py
"""
import base64
import json
import pathlib
import shutil
import struct
import zlib

ROOT = pathlib.Path(__file__).resolve().parent
SEEDS = ROOT / "seeds"

# Five nodes, two positively oriented tets sharing the face (1, 2, 3); regions 1 and 2.
NODES = [(0, 0, 0), (1, 0, 0), (0, 1, 0), (0, 0, 1), (1, 1, 1)]
TETS = [(0, 1, 2, 3), (4, 1, 3, 2)]
REGION = [1, 2]
# A boundary face of tet 0 (outward: its normal points to -z) and the posterior node set.
FACE = (0, 2, 1)


def put(target, name, data):
    d = SEEDS / target
    d.mkdir(parents=True, exist_ok=True)
    (d / name).write_bytes(data if isinstance(data, bytes) else data.encode())


def msh22():
    s = "$MeshFormat\n2.2 0 8\n$EndMeshFormat\n"
    s += '$PhysicalNames\n3\n2 7 "posterior"\n3 1 "fat"\n3 2 "gland"\n$EndPhysicalNames\n'
    s += f"$Nodes\n{len(NODES)}\n"
    s += "".join(f"{i + 1} {x} {y} {z}\n" for i, (x, y, z) in enumerate(NODES))
    s += "$EndNodes\n$Elements\n4\n"
    s += "1 2 2 7 1 " + " ".join(str(v + 1) for v in FACE) + "\n"
    for e, (t, r) in enumerate(zip(TETS, REGION)):
        s += f"{e + 2} 4 2 {r} {r} " + " ".join(str(v + 1) for v in t) + "\n"
    s += "5 15 2 9 9 5\n$EndElements\n"
    return s


def msh41_ascii():
    s = "$MeshFormat\n4.1 0 8\n$EndMeshFormat\n"
    s += '$PhysicalNames\n3\n2 7 "posterior"\n3 1 "fat"\n3 2 "gland"\n$EndPhysicalNames\n'
    s += "$Entities\n0 0 1 2\n"
    s += "1 0 0 0 1 1 1 1 7 0\n"
    s += "1 0 0 0 1 1 1 1 1 0\n2 0 0 0 1 1 1 1 2 0\n$EndEntities\n"
    s += f"$Nodes\n1 {len(NODES)} 1 {len(NODES)}\n3 1 0 {len(NODES)}\n"
    s += "".join(f"{i + 1}\n" for i in range(len(NODES)))
    s += "".join(f"{x} {y} {z}\n" for x, y, z in NODES)
    s += "$EndNodes\n$Elements\n3 3 1 3\n"
    s += "2 1 2 1\n1 " + " ".join(str(v + 1) for v in FACE) + "\n"
    s += "3 1 4 1\n2 " + " ".join(str(v + 1) for v in TETS[0]) + "\n"
    s += "3 2 4 1\n3 " + " ".join(str(v + 1) for v in TETS[1]) + "\n"
    s += "$EndElements\n"
    return s


def msh41_binary():
    size_t = lambda v: struct.pack("<Q", v)
    i32 = lambda v: struct.pack("<i", v)
    b = b"$MeshFormat\n4.1 1 8\n" + i32(1) + b"\n$EndMeshFormat\n"
    b += b'$PhysicalNames\n2\n3 1 "fat"\n3 2 "gland"\n$EndPhysicalNames\n'
    b += b"$Entities\n" + size_t(0) + size_t(0) + size_t(0) + size_t(2)
    for tag in (1, 2):
        b += i32(tag) + struct.pack("<6d", 0, 0, 0, 1, 1, 1) + size_t(1) + i32(tag) + size_t(0)
    b += b"\n$EndEntities\n$Nodes\n" + size_t(1) + size_t(5) + size_t(1) + size_t(5)
    b += i32(3) + i32(1) + i32(0) + size_t(5)
    b += b"".join(size_t(i + 1) for i in range(5))
    b += b"".join(struct.pack("<3d", *p) for p in NODES)
    b += b"\n$EndNodes\n$Elements\n" + size_t(2) + size_t(2) + size_t(1) + size_t(2)
    for e, (t, r) in enumerate(zip(TETS, REGION)):
        b += i32(3) + i32(r) + i32(4) + size_t(1)
        b += size_t(e + 1) + b"".join(size_t(v + 1) for v in t)
    b += b"\n$EndElements\n"
    return b


def vtu(encoding):
    points = struct.pack("<15d", *[c for p in NODES for c in p])
    conn = struct.pack("<8q", *[v for t in TETS for v in t])
    offs = struct.pack("<2q", 4, 8)
    types = struct.pack("<2B", 10, 10)
    region = struct.pack("<2i", *REGION)
    arrays = [
        ("Points", "Float64", 3, points, " ".join(str(c) for p in NODES for c in p)),
        ("connectivity", "Int64", 1, conn, " ".join(str(v) for t in TETS for v in t)),
        ("offsets", "Int64", 1, offs, "4 8"),
        ("types", "UInt8", 1, types, "10 10"),
        ("region", "Int32", 1, region, "1 2"),
    ]
    appended = b""
    xml = {}
    for name, ty, nc, raw, text in arrays:
        head = f'<DataArray type="{ty}" Name="{name}" NumberOfComponents="{nc}"'
        if encoding == "ascii":
            xml[name] = f'{head} format="ascii">{text}</DataArray>'
        elif encoding == "binary":
            data = base64.b64encode(struct.pack("<I", len(raw)) + raw).decode()
            xml[name] = f'{head} format="binary">{data}</DataArray>'
        elif encoding == "zlib":
            z = zlib.compress(raw)
            hdr = struct.pack("<4I", 1, len(raw), len(raw), len(z))
            data = base64.b64encode(hdr).decode() + base64.b64encode(z).decode()
            xml[name] = f'{head} format="binary">{data}</DataArray>'
        else:  # appended raw
            xml[name] = f'{head} format="appended" offset="{len(appended)}"/>'
            appended += struct.pack("<I", len(raw)) + raw
    comp = ' compressor="vtkZLibDataCompressor"' if encoding == "zlib" else ""
    s = f'<?xml version="1.0"?>\n<VTKFile type="UnstructuredGrid" version="1.0" '
    s += f'byte_order="LittleEndian" header_type="UInt32"{comp}>\n<UnstructuredGrid>\n'
    s += '<Piece NumberOfPoints="5" NumberOfCells="2">\n'
    s += f"<Points>{xml['Points']}</Points>\n"
    s += f"<Cells>{xml['connectivity']}{xml['offsets']}{xml['types']}</Cells>\n"
    s += f"<CellData>{xml['region']}</CellData>\n</Piece>\n</UnstructuredGrid>\n"
    if encoding == "appended":
        return (s + '<AppendedData encoding="raw">\n_').encode() + appended + (
            b"\n</AppendedData>\n</VTKFile>\n"
        )
    return (s + "</VTKFile>\n").encode()


def vtk(binary, layout5):
    head = "# vtk DataFile Version 5.1\n" if layout5 else "# vtk DataFile Version 3.0\n"
    head += "two tets\n" + ("BINARY\n" if binary else "ASCII\n")
    head += "DATASET UNSTRUCTURED_GRID\nPOINTS 5 double\n"
    b = head.encode()
    if binary:
        b += struct.pack(">15d", *[c for p in NODES for c in p]) + b"\n"
    else:
        b += "".join(f"{x} {y} {z}\n" for x, y, z in NODES).encode()
    if layout5:
        b += b"CELLS 3 8\nOFFSETS vtktypeint64\n"
        b += struct.pack(">3q", 0, 4, 8) + b"\n" if binary else b"0 4 8\n"
        b += b"CONNECTIVITY vtktypeint64\n"
        flat = [v for t in TETS for v in t]
        b += struct.pack(">8q", *flat) + b"\n" if binary else (" ".join(map(str, flat)) + "\n").encode()
    else:
        b += b"CELLS 2 10\n"
        flat = [c for t in TETS for c in (4, *t)]
        b += struct.pack(">10i", *flat) + b"\n" if binary else (" ".join(map(str, flat)) + "\n").encode()
    b += b"CELL_TYPES 2\n"
    b += struct.pack(">2i", 10, 10) + b"\n" if binary else b"10\n10\n"
    b += b"CELL_DATA 2\nSCALARS material int 1\nLOOKUP_TABLE default\n"
    b += struct.pack(">2i", *REGION) + b"\n" if binary else b"1\n2\n"
    b += b"POINT_DATA 5\nVECTORS u double\n"
    b += struct.pack(">15d", *([0.5] * 15)) + b"\n" if binary else b"0 0 0\n" * 5
    return b


def inp():
    s = "*HEADING\ntwo tets\n*NODE\n"
    s += "".join(f"{i + 1}, {x}, {y}, {z}\n" for i, (x, y, z) in enumerate(NODES))
    for e, (t, r) in enumerate(zip(TETS, REGION)):
        s += f"*ELEMENT, TYPE=C3D4, ELSET={'fat' if r == 1 else 'gland'}\n"
        s += f"{e + 1}, " + ", ".join(str(v + 1) for v in t) + "\n"
    s += "*NSET, NSET=posterior\n1, 2, 3\n*NSET, NSET=NIPPLE\n5\n"
    s += "*ELSET, ELSET=all, GENERATE\n1, 2, 1\n*SURFACE, NAME=back, TYPE=ELEMENT\nfat, S1\n"
    return s


def json_mesh():
    return json.dumps(
        {
            "nodes": NODES,
            "tets": TETS,
            "regions": ["fat", "gland"],
            "tet_region": [0, 1],
            "node_sets": {"posterior": [0, 1, 2], "nipple_left": [4]},
            "facet_sets": {"back": [FACE]},
            "landmarks": {"sternum": [0.5, 0.5, 0.5]},
        }
    )


TRIS = [((0, 0, 0), (0, 1, 0), (1, 0, 0)), ((0, 0, 0), (1, 0, 0), (0, 0, 1)),
        ((0, 0, 0), (0, 0, 1), (0, 1, 0)), ((1, 0, 0), (0, 1, 0), (0, 0, 1))]


def stl_ascii():
    s = "solid tet\n"
    for t in TRIS:
        s += " facet normal 0 0 0\n  outer loop\n"
        s += "".join(f"   vertex {x} {y} {z}\n" for x, y, z in t)
        s += "  endloop\n endfacet\n"
    return s + "endsolid tet\n"


def stl_binary():
    b = b"binary tet".ljust(80, b" ") + struct.pack("<I", len(TRIS))
    for t in TRIS:
        b += struct.pack("<12fH", 0, 0, 0, *[c for p in t for c in p], 0)
    return b


def obj():
    s = "# a tetrahedron in two groups\nmtllib none.mtl\n"
    s += "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\nvt 0 0\nvn 0 0 1\n"
    s += "o cup\ng cup_left\nusemtl a\nf 1 3 2\nf 1/1 2/1 4/1\n"
    s += "g strap\nf 1//1 4//1 3//1\nf -3/1/1 -2/1/1 -1/1/1\n"
    return s


def trc():
    rows = [
        "PathFileType\t4\t(X/Y/Z)\tlean.trc",
        "DataRate\tCameraRate\tNumFrames\tNumMarkers\tUnits\tOrigDataRate\tOrigDataStartFrame\tOrigNumFrames",
        "100\t100\t3\t2\tmm\t100\t1\t3",
        "Frame#\tTime\tnipple_left\t\t\tsternum\t\t",
        "\t\tX1\tY1\tZ1\tX2\tY2\tZ2",
        "",
        "1\t0.00\t1.5\t2.5\t3.5\t0\t0\t0",
        "2\t0.01\t1.6\t2.4\t3.4\t\t\t",
        "3\t0.02\t1.7\t2.3\t3.3\t0.1\t0\t0",
    ]
    return "\n".join(rows) + "\n"


def csv():
    return (
        'frame,time,"nipple_left_x",nipple_left_y,nipple_left_z,sternum_x,sternum_y,sternum_z\n'
        "1,0,1.5,2.5,3.5,0,0,0\n2,0.01,1.6,2.4,3.4,,,\n3,0.02,1.7,2.3,3.3,NaN,0,0\n"
    )


def niftysim():
    system = (
        "<SystemParams><TimeStep>1e-5</TimeStep><TotalTime>1</TotalTime>"
        "<DampingCoeff>0.065</DampingCoeff><Density>1e-6</Density>"
        "<DoDeformableCollision>0</DoDeformableCollision><HGKappa> 0.075 </HGKappa></SystemParams>"
    )
    mesh = (
        '<Nodes DOF="3" NumNodes="5">\n 0 0 0\n 1 0 0\n 0 1 0\n 0 0 1\n 1 1 1\n</Nodes>\n'
        '<Elements Type="T4" NumEls="2">\n0 1 2 3\n4 1 3 2\n</Elements>\n'
    )
    sets = (
        '<ElementSet Size="1">0<Material Type="NH">'
        '<ElasticParams NumParams="2">1.5 750</ElasticParams></Material></ElementSet>'
        '<ElementSet Size="1"><Material Type="LE"><ElasticParams NumParams="2">3 0.49'
        "</ElasticParams><Density>2e-6</Density></Material>\n1\n</ElementSet>\n"
    )
    loads = (
        '<Constraint DOF="2" Type="Fix" NumNodes="2"><Nodes>0 3</Nodes></Constraint>\n'
        '<Constraint DOF="0" LoadShape="RAMP" NumNodes="3" Type="Disp"><Nodes>0\n2\n3'
        '</Nodes><Magnitudes Type="UNIFORM">0.3</Magnitudes></Constraint>\n'
        '<Constraint LoadShape="RAMP" NumNodes="all" Type="Gravity"><Nodes>0</Nodes>'
        "<AccelerationMagnitude>4905.0</AccelerationMagnitude>"
        "<AccelerationDirection>0 2 0</AccelerationDirection></Constraint>\n"
        '<Constraint Type="Pressure" NumFaces="1" FaceType="Tri" LoadShape="RAMP">'
        "<Faces>0 1 2</Faces><Magnitude>1</Magnitude></Constraint>\n"
        "<ContactPlate><a>-10 2 -10</a><b>10 2 -10</b><c>-10 2 10</c><Disp>0 -0.5 0</Disp>"
        '<SlvNodes NumNodes="5">0 1 2 3 4</SlvNodes></ContactPlate>\n'
        '<Output Freq="100"><Variable>U</Variable></Output>\n'
    )
    return f'<?xml version="1.0"?>\n<Model>\n<!-- seed -->\n{system}\n{mesh}{sets}{loads}</Model>\n'


def job_specs():
    inline = json.loads(json_mesh())
    inline["nodes"] = [[10 * c for c in p] for p in NODES]
    nh = {"model": "neo_hookean", "c10_kpa": 0.5, "nu": 0.49}
    yield "static_inline.json", {
        "kind": "static",
        "mesh": {"inline": inline},
        "element": "tet4",
        "materials": {"fat": nh, "gland": {"model": "mooney_rivlin", "c10_kpa": 1, "c01_kpa": 1, "nu": 0.49}},
        "gravity_m_s2": [0, -9.81, 0],
        "fixed": ["posterior"],
        "landmarks": ["nipple_left"],
        "steps": 1,
    }
    yield "static_phantom.json", {
        "kind": "static",
        "mesh": {"phantom": {"band_cm": 75, "cup": "B", "ptosis": 0.1, "edge_mm": 40}},
        "materials": {"breast": nh, "chestwall": nh},
        "fixed": ["posterior"],
    }
    for ex in sorted((ROOT.parent / "examples").glob("*.json")):
        if ex.stat().st_size <= 4096:
            yield ex.name, json.loads(ex.read_text())


def main():
    if SEEDS.exists():
        shutil.rmtree(SEEDS)
    put("msh", "v22.msh", msh22())
    put("msh", "v41.msh", msh41_ascii())
    put("msh", "v41bin.msh", msh41_binary())
    for enc in ("ascii", "binary", "zlib", "appended"):
        put("vtu", f"{enc}.vtu", vtu(enc))
    for binary in (False, True):
        for layout5 in (False, True):
            put("vtk", f"{'bin' if binary else 'ascii'}{5 if layout5 else 4}.vtk", vtk(binary, layout5))
    put("inp", "two_tets.inp", inp())
    put("json_mesh", "two_tets.json", json_mesh())
    put("stl", "ascii.stl", stl_ascii())
    put("stl", "binary.stl", stl_binary())
    put("obj", "groups.obj", obj())
    put("trc", "lean.trc", trc())
    put("csv", "lean.csv", csv())
    put("niftysim", "model.xml", niftysim())
    for name, spec in job_specs():
        put("job_spec", name, json.dumps(spec, separators=(",", ":")))


if __name__ == "__main__":
    main()
