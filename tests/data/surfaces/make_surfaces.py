#!/usr/bin/python3
"""Writes the small surface fixtures of tests/io/surface_io_test.cpp with meshio (7.x).

Run from this folder with /usr/bin/python3 make_surfaces.py. Each file holds the unit cube
[0,1]^3 as 12 outward triangles on 8 vertices, in one format written by an independent writer:
  cube_ascii.ply   meshio PLY ascii          cube_binary.ply  meshio PLY binary_little_endian
  cube_ascii.stl   meshio STL ascii          cube_binary.stl  meshio STL binary (36 corners)
  cube.off         meshio OFF                cube.obj         meshio OBJ
"""
import meshio
import numpy as np

points = np.array([[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0],
                   [0, 0, 1], [1, 0, 1], [1, 1, 1], [0, 1, 1]], dtype=np.float64)
quads = [[0, 3, 2, 1], [4, 5, 6, 7], [0, 1, 5, 4], [2, 3, 7, 6], [1, 2, 6, 5], [0, 4, 7, 3]]
triangles = []
for a, b, c, d in quads:
    triangles += [[a, b, c], [a, c, d]]
mesh = meshio.Mesh(points, [("triangle", np.array(triangles, dtype=np.int64))])

meshio.write("cube_ascii.ply", mesh, file_format="ply", binary=False)
meshio.write("cube_binary.ply", mesh, file_format="ply", binary=True)
meshio.write("cube_ascii.stl", mesh, file_format="stl", binary=False)
meshio.write("cube_binary.stl", mesh, file_format="stl", binary=True)
meshio.write("cube.off", mesh, file_format="off")
meshio.write("cube.obj", mesh, file_format="obj")
