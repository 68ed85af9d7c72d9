#!/bin/sh
# Regenerates the VTK XML (.vtu), MEDIT (.mesh) and TetGen (.node/.ele) test meshes of
# tests/data/meshes/ (used by tests/io/vtu_io_test.cpp, medit_io_test.cpp, tetgen_io_test.cpp).
#
# Source mesh: Debian's tetgen 1.5 meshing box.poly below (the box [0,2]x[0,1]x[0,1] split at
# x = 1 into region 1 (x < 1) and region 2 (x > 1); `tetgen -pq1.4Aa0.05`), written as
# tetgen_box.1.node/.ele (1-based, boundary markers, one region attribute) and, through
# tetgen's -g, tetgen_box.1.mesh.
# That mesh is then written by /usr/bin/python3 with meshio 5 (vtu ascii / binary / binary+zlib
# / binary+lzma, medit, tetgen) and with VTK 9 (vtkXMLUnstructuredGridWriter in ascii, binary
# and appended modes, raw or base64 appended data, no compression or zlib with 1 KiB blocks,
# header type UInt32 and UInt64, one and two pieces). meshio and VTK files use the coordinates
# (0.1 x + 0.3, 0.2 y - 0.7, 0.05 z + 1.1), so the volumes become 0.001 per region.
# Files whose name contains "tri" also carry boundary triangles (VTK type 5 / MEDIT Triangles)
# that readers must skip. The tests check exact counts, so rerun them after regenerating: a
# different tetgen may mesh differently.
set -eu
cd "$(dirname "$0")"
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT

cat > "$tmp/box.poly" <<'POLY'
# box [0,2]x[0,1]x[0,1], internal facet at x = 1, two regions
12 3 0 1
1 0 0 0 1
2 1 0 0 1
3 2 0 0 1
4 0 1 0 1
5 1 1 0 1
6 2 1 0 1
7 0 0 1 1
8 1 0 1 1
9 2 0 1 1
10 0 1 1 1
11 1 1 1 1
12 2 1 1 1
11 1
1 0 1
4 1 2 5 4
1 0 1
4 2 3 6 5
1 0 1
4 7 8 11 10
1 0 1
4 8 9 12 11
1 0 1
4 1 2 8 7
1 0 1
4 2 3 9 8
1 0 1
4 4 5 11 10
1 0 1
4 5 6 12 11
1 0 1
4 1 4 10 7
1 0 1
4 3 6 12 9
1 0 2
4 2 5 11 8
0
2
1 0.5 0.5 0.5 1 -1
2 1.5 0.5 0.5 2 -1
POLY
# -g also writes the mesh as MEDIT .mesh (Triangles, Corners, Edges sections, "Dimension\n3").
tetgen -pq1.4Aa0.05g "$tmp/box.poly" > "$tmp/tetgen.log"
cp "$tmp/box.1.node" tetgen_box.1.node
cp "$tmp/box.1.ele" tetgen_box.1.ele
cp "$tmp/box.1.mesh" tetgen_box.1.mesh

TMPDIR_GEN="$tmp" /usr/bin/python3 - <<'PY'
import os
import numpy as np
import meshio
import vtk

tmp = os.environ["TMPDIR_GEN"]

def read_tetgen(base):
    with open(base + ".node") as f:
        rows = [l.split("#")[0].split() for l in f]
    rows = [r for r in rows if r]
    n = int(rows[0][0])
    pts = np.array([[float(v) for v in r[1:4]] for r in rows[1:1 + n]])
    with open(base + ".ele") as f:
        rows = [l.split("#")[0].split() for l in f]
    rows = [r for r in rows if r]
    m = int(rows[0][0])
    tets = np.array([[int(v) - 1 for v in r[1:5]] for r in rows[1:1 + m]])
    labels = np.array([int(float(r[5])) for r in rows[1:1 + m]], dtype=np.int32)
    with open(base + ".face") as f:
        rows = [l.split("#")[0].split() for l in f]
    rows = [r for r in rows if r]
    k = int(rows[0][0])
    tris = np.array([[int(v) - 1 for v in r[1:4]] for r in rows[1:1 + k]])
    return pts, tets, labels, tris

pts, tets, labels, tris = read_tetgen(os.path.join(tmp, "box.1"))
pts = pts * np.array([0.1, 0.2, 0.05]) + np.array([0.3, -0.7, 1.1])

tet_mesh = meshio.Mesh(pts, [("tetra", tets)], cell_data={"label": [labels]})
tri_mesh = meshio.Mesh(pts, [("triangle", tris[:20]), ("tetra", tets)],
                       cell_data={"label": [np.full(20, 7, dtype=np.int32), labels]})

meshio.write("meshio_box_ascii.vtu", tet_mesh, file_format="vtu", binary=False)
meshio.write("meshio_box_binary.vtu", tet_mesh, file_format="vtu", binary=True, compression=None)
meshio.write("meshio_box_zlib_tri.vtu", tri_mesh, file_format="vtu", binary=True, compression="zlib")
meshio.write("meshio_box_lzma.vtu", tet_mesh, file_format="vtu", binary=True, compression="lzma")

medit_mesh = meshio.Mesh(pts, [("triangle", tris[:20]), ("tetra", tets)],
                         cell_data={"medit:ref": [np.full(20, 7, dtype=np.int32), labels]})
meshio.write("meshio_box_tri.mesh", medit_mesh, file_format="medit")
meshio.write(os.path.join(tmp, "meshio_box.node"), tet_mesh, file_format="tetgen")
for ext in (".node", ".ele"):
    os.replace(os.path.join(tmp, "meshio_box" + ext), "meshio_box" + ext)

# Quadratic tets (VTK type 24): one unit cube split into 6 tets, with edge midpoints.
cube = np.array([[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0],
                 [0, 0, 1], [1, 0, 1], [1, 1, 1], [0, 1, 1]], dtype=float)
ctets = [[0, 1, 2, 6], [0, 2, 3, 6], [0, 3, 7, 6], [0, 7, 4, 6], [0, 4, 5, 6], [0, 5, 1, 6]]
qpts = [list(p) for p in cube]
mid = {}
def midpoint(a, b):
    key = (min(a, b), max(a, b))
    if key not in mid:
        mid[key] = len(qpts)
        qpts.append(list((cube[a] + cube[b]) / 2))
    return mid[key]
qtets = []
for a, b, c, d in ctets:
    qtets.append([a, b, c, d, midpoint(a, b), midpoint(b, c), midpoint(a, c),
                  midpoint(a, d), midpoint(b, d), midpoint(c, d)])
qmesh = meshio.Mesh(np.array(qpts), [("tetra10", np.array(qtets))],
                    cell_data={"label": [np.arange(1, 7, dtype=np.int32)]})
meshio.write("meshio_cube_tetra10.vtu", qmesh, file_format="vtu", binary=False)

# VTK's own writer.
grid = vtk.vtkUnstructuredGrid()
points = vtk.vtkPoints()
points.SetDataTypeToFloat()
for p in pts:
    points.InsertNextPoint(*p)
grid.SetPoints(points)
grid.Allocate(len(tets) + 20)
for t in tris[:20]:
    grid.InsertNextCell(vtk.VTK_TRIANGLE, 3, [int(v) for v in t])
for t in tets:
    grid.InsertNextCell(vtk.VTK_TETRA, 4, [int(v) for v in t])
label = vtk.vtkIntArray()
label.SetName("label")
for v in [7] * 20 + list(labels):
    label.InsertNextValue(int(v))
grid.GetCellData().AddArray(label)

def write_vtk(name, mode, header64, zlib, encode=False, pieces=1, big_endian=False):
    w = vtk.vtkXMLUnstructuredGridWriter()
    if big_endian:
        w.SetByteOrderToBigEndian()
    w.SetFileName(name)
    w.SetInputData(grid)
    {"ascii": w.SetDataModeToAscii, "binary": w.SetDataModeToBinary,
     "appended": w.SetDataModeToAppended}[mode]()
    if header64:
        w.SetHeaderTypeToUInt64()
    else:
        w.SetHeaderTypeToUInt32()
    if zlib:
        w.SetCompressorTypeToZLib()
        w.SetBlockSize(1024)
    else:
        w.SetCompressorTypeToNone()
    w.SetEncodeAppendedData(1 if encode else 0)
    w.SetNumberOfPieces(pieces)
    assert w.Write() == 1, name

write_vtk("vtk_box_tri_ascii.vtu", "ascii", True, False)
write_vtk("vtk_box_tri_binary_u32.vtu", "binary", False, False)
write_vtk("vtk_box_tri_binary_u64.vtu", "binary", True, False)
write_vtk("vtk_box_tri_binary_u32_zlib.vtu", "binary", False, True)
write_vtk("vtk_box_tri_binary_u64_zlib.vtu", "binary", True, True)
write_vtk("vtk_box_tri_appended_u32.vtu", "appended", False, False)
write_vtk("vtk_box_tri_appended_u64.vtu", "appended", True, False)
write_vtk("vtk_box_tri_appended_u32_zlib.vtu", "appended", False, True)
write_vtk("vtk_box_tri_appended_u64_zlib.vtu", "appended", True, True)
write_vtk("vtk_box_tri_appended_base64_zlib.vtu", "appended", True, True, encode=True)
write_vtk("vtk_box_tri_appended_base64.vtu", "appended", False, False, encode=True)
write_vtk("vtk_box_tri_pieces2_appended_zlib.vtu", "appended", True, True, pieces=2)
write_vtk("vtk_box_tri_bigendian_appended.vtu", "appended", False, False, big_endian=True)
write_vtk("vtk_box_tri_bigendian_binary_zlib.vtu", "binary", True, True, big_endian=True)
PY
ls -l meshio_* vtk_box_* tetgen_box.* 
