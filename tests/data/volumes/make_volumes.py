#!/usr/bin/python3
"""Makes the small label volumes that tests/io/volume_io_test.cpp reads, with VTK's own writers
(so that tetlod is tested against files written by another tool).  Run with the Debian python
that has vtk 9:  /usr/bin/python3 tests/data/volumes/make_volumes.py  (writes next to itself).

Every volume is 7 x 5 x 3 voxels; voxel (i, j, k) holds  value(i, j, k) = i + 7*j + 35*k  (so
0..104), stored as the type named in the file name.  Geometry:
  spacing (0.5, 0.75, 1.25), origin (-3.0, 2.0, 10.5).
"""
import os
import vtk
from vtk.util import numpy_support
import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
NX, NY, NZ = 7, 5, 3
SPACING = (0.5, 0.75, 1.25)
ORIGIN = (-3.0, 2.0, 10.5)


def image(np_type, vtk_type):
    values = np.arange(NX * NY * NZ).astype(np_type)  # index i + NX*(j + NY*k), x fastest
    img = vtk.vtkImageData()
    img.SetDimensions(NX, NY, NZ)
    img.SetSpacing(*SPACING)
    img.SetOrigin(*ORIGIN)
    arr = numpy_support.numpy_to_vtk(values, deep=True, array_type=vtk_type)
    arr.SetName("labels")
    img.GetPointData().SetScalars(arr)
    return img


def nifti(name, img, qform=None, sform=None):
    w = vtk.vtkNIFTIImageWriter()
    w.SetFileName(os.path.join(HERE, name))
    w.SetInputData(img)
    if qform is not None:
        w.SetQFormMatrix(qform)
    if sform is not None:
        w.SetSFormMatrix(sform)
    w.Write()


def matrix(rows):
    m = vtk.vtkMatrix4x4()
    for r in range(4):
        for c in range(4):
            m.SetElement(r, c, rows[r][c])
    return m


def metaimage(name, img, compressed):
    w = vtk.vtkMetaImageWriter()
    w.SetFileName(os.path.join(HERE, name))
    if name.endswith(".mhd"):
        w.SetRAWFileName(os.path.join(HERE, name[:-4] + (".zraw" if compressed else ".raw")))
    w.SetCompression(compressed)
    w.SetInputData(img)
    w.Write()


if __name__ == "__main__":
    # Plain NIfTI, uint8 and int16, no transform matrices given to the writer.
    nifti("vtk_uint8.nii", image(np.uint8, vtk.VTK_UNSIGNED_CHAR))
    nifti("vtk_int16.nii.gz", image(np.int16, vtk.VTK_SHORT))
    # float32 with an sform that flips the x axis (a radiological, LAS-like file): the reader must
    # flip i in memory so that spacing is positive and the origin is the lowest x.
    flip_x = matrix([[-1, 0, 0, 4.0], [0, 1, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1]])
    nifti("vtk_float32_flipx.nii", image(np.float32, vtk.VTK_FLOAT), qform=flip_x, sform=flip_x)
    # MetaImage: .mhd + .raw (uint16) and a compressed single-file .mha (int32).
    metaimage("vtk_uint16.mhd", image(np.uint16, vtk.VTK_UNSIGNED_SHORT), False)
    metaimage("vtk_int32_compressed.mha", image(np.int32, vtk.VTK_INT), True)
