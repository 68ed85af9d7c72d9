#!/usr/bin/python3
"""VTK peer of the benchmark: quadric decimation of a tet mesh with VTK.

Reads an unstructured grid of tets (.vtu), runs vtkUnstructuredGridQuadricDecimation (Garland
and Zhou's quadric tet decimation as implemented in VTK 9) with the given target reduction and,
when given, boundary weight, writes the result as .vtu (tets only) and prints one JSON line:

  {"input_tets": N, "output_tets": M, "seconds": S, "rate": R, "boundary_weight": W}

`seconds` is the wall time of the decimation alone (not reading or writing). `boundary_weight`
is the value used (VTK's default, 100, when not given). Run with /usr/bin/python3 (it has vtk).
Exit status 0 on success, 2 with one line on stderr on bad input or failure.
"""

import argparse
import json
import os
import sys
import time


def fail(message):
    print("vtk_decimate: " + message, file=sys.stderr)
    sys.exit(2)


class Parser(argparse.ArgumentParser):
    def error(self, message):
        fail(message + " (usage: vtk_decimate.py INPUT.vtu OUTPUT.vtu --rate R "
             "[--boundary-weight W])")


def parse_args(argv):
    parser = Parser(
        description="Decimate a tet mesh with vtkUnstructuredGridQuadricDecimation.")
    parser.add_argument("input", help="input unstructured grid of tets (.vtu)")
    parser.add_argument("output", help="output unstructured grid (.vtu), tets only")
    parser.add_argument("--rate", type=float, required=True,
                        help="target reduction in [0, 1): the fraction of tets to remove")
    parser.add_argument("--boundary-weight", type=float, default=None,
                        help="weight of the boundary quadrics (VTK default: 100)")
    return parser.parse_args(argv)


def main(argv):
    args = parse_args(argv)
    if not (0.0 <= args.rate < 1.0):
        fail("--rate %g is outside [0, 1)" % args.rate)
    if args.boundary_weight is not None and not (args.boundary_weight >= 0.0):
        fail("--boundary-weight %g must be >= 0" % args.boundary_weight)
    if not os.path.isfile(args.input):
        fail("%s: no such file" % args.input)
    if not args.input.endswith(".vtu"):
        fail("%s: expected a .vtu file" % args.input)
    if not args.output.endswith(".vtu"):
        fail("%s: the output must be a .vtu file" % args.output)

    try:
        import numpy as np
        import vtk
        from vtk.util.numpy_support import numpy_to_vtk, numpy_to_vtkIdTypeArray, vtk_to_numpy
    except ImportError as error:
        fail("cannot import vtk (%s); run with /usr/bin/python3" % error)

    # VTK errors and warnings become events caught here, not log lines on stderr.
    vtk.vtkLogger.SetStderrVerbosity(vtk.vtkLogger.VERBOSITY_OFF)
    errors = []

    def watch(algorithm):
        def record(caller, event, message=None):
            # "ERROR: In file, line N" then "vtkClass (0x...): what went wrong": keep the latter.
            lines = [l.strip() for l in str(message or event).splitlines() if l.strip()]
            text = lines[-1] if lines else event
            errors.append(text.split("): ", 1)[1] if "): " in text else text)
        record.CallDataType = vtk.VTK_STRING
        algorithm.AddObserver(vtk.vtkCommand.ErrorEvent, record)
        algorithm.AddObserver(vtk.vtkCommand.WarningEvent, lambda *a: None)
        return algorithm

    reader = watch(vtk.vtkXMLUnstructuredGridReader())
    reader.SetFileName(args.input)
    reader.Update()
    grid = reader.GetOutput()
    if errors or grid is None or grid.GetNumberOfPoints() == 0:
        fail("%s: not a readable unstructured grid%s" %
             (args.input, (": " + errors[0]) if errors else " (no points)"))
    cells = grid.GetNumberOfCells()
    if cells == 0:
        fail("%s: the grid has no cells" % args.input)
    types = vtk_to_numpy(grid.GetCellTypesArray())
    other = int((types != vtk.VTK_TETRA).sum())
    if other:
        fail("%s: %d of %d cells are not tets (cell type %d first)" %
             (args.input, other, cells, int(types[types != vtk.VTK_TETRA][0])))

    # The filter needs point scalars (a fourth quadric coordinate besides x, y, z). Hand it a
    # clean copy of the tets with a constant field, so that only the geometry drives it.
    clean = vtk.vtkUnstructuredGrid()
    clean.SetPoints(grid.GetPoints())
    clean.SetCells(vtk.VTK_TETRA, grid.GetCells())
    zero = vtk.vtkFloatArray()
    zero.SetName("zero")
    zero.SetNumberOfTuples(grid.GetNumberOfPoints())
    zero.Fill(0.0)
    clean.GetPointData().SetScalars(zero)

    decimate = watch(vtk.vtkUnstructuredGridQuadricDecimation())
    decimate.SetInputData(clean)
    decimate.SetTargetReduction(args.rate)
    if args.boundary_weight is not None:
        decimate.SetBoundaryWeight(args.boundary_weight)
    start = time.perf_counter()
    decimate.Update()
    seconds = time.perf_counter() - start
    result = decimate.GetOutput()
    if errors or result is None:
        fail("decimation failed%s" % ((": " + errors[0]) if errors else ""))

    # Tets only, and only the points they use (the filter keeps the points of collapsed
    # vertices; they are not part of the mesh).
    final = vtk.vtkUnstructuredGrid()
    if result.GetNumberOfCells() > 0:
        out_types = vtk_to_numpy(result.GetCellTypesArray())
        conn = vtk_to_numpy(result.GetCells().GetConnectivityArray())
        offsets = vtk_to_numpy(result.GetCells().GetOffsetsArray())
        keep = np.nonzero((out_types == vtk.VTK_TETRA) & (np.diff(offsets) == 4))[0]
        tets = np.stack([conn[offsets[keep] + k] for k in range(4)], axis=1)
        used, remapped = np.unique(tets.reshape(-1), return_inverse=True)
        coords = vtk_to_numpy(result.GetPoints().GetData())[used]
        points = vtk.vtkPoints()
        points.SetData(numpy_to_vtk(np.ascontiguousarray(coords), deep=True))
        tet_cells = vtk.vtkCellArray()
        tet_cells.SetData(numpy_to_vtkIdTypeArray(np.arange(0, 4 * len(keep) + 1, 4), deep=True),
                      numpy_to_vtkIdTypeArray(remapped.astype(np.int64), deep=True))
        final.SetPoints(points)
        final.SetCells(vtk.VTK_TETRA, tet_cells)

    writer = watch(vtk.vtkXMLUnstructuredGridWriter())
    writer.SetFileName(args.output)
    writer.SetInputData(final)
    if writer.Write() != 1 or errors:
        fail("%s: cannot write%s" % (args.output, (": " + errors[0]) if errors else ""))

    print(json.dumps({
        "input_tets": int(cells),
        "output_tets": int(final.GetNumberOfCells()),
        "seconds": round(seconds, 4),
        "rate": args.rate,
        "boundary_weight": decimate.GetBoundaryWeight(),
    }))
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
