#!/bin/sh
# Regenerates the Gmsh and VTK legacy test meshes of tests/data/meshes/ (owned by
# tests/io/gmsh_io_test.cpp, vtk_legacy_io_test.cpp and tet_mesh_io_test.cpp).
#
# Sources: Debian's gmsh 4.8 (meshing a .geo of two unit cubes side by side, physical volumes 5
# and 9, boundary triangles in physical surface 3), /usr/bin/python3 with meshio 5 (re-writing
# gmsh's mesh as MSH 2.2 / 4.1 and VTK 5.1 legacy) and with VTK 9 (VTK 4.2 legacy writer).
# The tests check exact counts (78 nodes, 200 tets: 100 labelled 5, 100 labelled 9), so rerun
# them after regenerating: a different gmsh may mesh differently.
set -eu
cd "$(dirname "$0")"
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT

cat > "$tmp/two_boxes.geo" <<'GEO'
SetFactory("OpenCASCADE");
Box(1) = {0, 0, 0, 1, 1, 1};
Box(2) = {1, 0, 0, 1, 1, 1};
BooleanFragments{ Volume{1}; Delete; }{ Volume{2}; Delete; }
Physical Volume("left", 5) = {1};
Physical Volume("right", 9) = {2};
Physical Surface("skin", 3) = {Surface{:}};
Mesh.CharacteristicLengthMax = 0.6;
Mesh.CharacteristicLengthMin = 0.6;
GEO

g() { gmsh -3 "$tmp/two_boxes.geo" "$@" > "$tmp/gmsh.log" 2>&1 || { cat "$tmp/gmsh.log"; exit 1; }; }
g -format msh22 -o two_boxes_gmsh22_ascii.msh
g -format msh22 -bin -o two_boxes_gmsh22_binary.msh
g -format msh41 -o two_boxes_gmsh41_ascii.msh
g -format msh41 -bin -o two_boxes_gmsh41_binary.msh
# Second-order mesh (10-node tets, 6-node triangles); coarser so the file stays small.
sed -i 's/0\.6;/1.0;/' "$tmp/two_boxes.geo"
g -order 2 -format msh41 -bin -o two_boxes_gmsh41_order2_binary.msh
g -order 2 -format msh22 -o two_boxes_gmsh22_order2_ascii.msh

/usr/bin/python3 - <<'PY'
import meshio
import vtk
from vtk.util import numpy_support  # noqa: F401  (ensures numpy support is present)

m = meshio.read("two_boxes_gmsh41_ascii.msh")
cells = [(c.type, c.data) for c in m.cells]
cd = {k: m.cell_data[k] for k in ("gmsh:physical", "gmsh:geometrical")}
full = meshio.Mesh(m.points, cells, cell_data=cd, point_data={"gmsh:dim_tags": m.point_data["gmsh:dim_tags"]})
for fmt, binary, name in [("gmsh22", False, "two_boxes_meshio_gmsh22_ascii.msh"),
                          ("gmsh22", True, "two_boxes_meshio_gmsh22_binary.msh"),
                          ("gmsh", False, "two_boxes_meshio_gmsh41_ascii.msh"),
                          ("gmsh", True, "two_boxes_meshio_gmsh41_binary.msh")]:
    meshio.write(name, full, file_format=fmt, binary=binary)
# VTK 5.1 legacy (OFFSETS/CONNECTIVITY), triangles and tets, labels as gmsh:physical field data.
plain = meshio.Mesh(m.points, cells, cell_data=cd)
meshio.write("two_boxes_meshio_ascii.vtk", plain, file_format="vtk", binary=False)
meshio.write("two_boxes_meshio_binary.vtk", plain, file_format="vtk", binary=True)
# Quadratic tets (VTK cell type 24) from the second-order gmsh mesh.
q = meshio.read("two_boxes_gmsh22_order2_ascii.msh")
meshio.write("two_boxes_meshio_order2_ascii.vtk",
             meshio.Mesh(q.points, [(c.type, c.data) for c in q.cells],
                         cell_data={"gmsh:physical": q.cell_data["gmsh:physical"]}),
             file_format="vtk", binary=False)

# VTK's own legacy writer: 4.2 (count + indices CELLS) and 5.1 (OFFSETS/CONNECTIVITY), with an
# int cell array "label".
r = vtk.vtkUnstructuredGridReader()
r.SetFileName("two_boxes_meshio_binary.vtk")
r.Update()
grid = r.GetOutput()
phys = grid.GetCellData().GetArray("gmsh:physical")
label = vtk.vtkIntArray()
label.SetName("label")
for i in range(grid.GetNumberOfCells()):
    label.InsertNextValue(int(phys.GetValue(i)))
grid.GetCellData().RemoveArray("gmsh:physical")
grid.GetCellData().RemoveArray("gmsh:geometrical")
grid.GetCellData().SetScalars(label)
for mode, version, name in [("ascii", 42, "two_boxes_vtk42_ascii.vtk"),
                            ("binary", 42, "two_boxes_vtk42_binary.vtk"),
                            ("binary", 51, "two_boxes_vtk51_binary.vtk")]:
    w = vtk.vtkUnstructuredGridWriter()
    w.SetFileName(name)
    w.SetInputData(grid)
    w.SetFileVersion(version)
    if mode == "ascii":
        w.SetFileTypeToASCII()
    else:
        w.SetFileTypeToBinary()
    w.Write()
PY
ls -l two_boxes_*
