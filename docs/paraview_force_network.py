"""The force network of an exported run, rendered by ParaView: docs/images/paraview-force-network.png.

    granular-worker export --vtk VTK RUN.h5
    xvfb-run -a pvpython docs/paraview_force_network.py VTK docs/images/paraview-force-network.png

(or `pvpython --force-offscreen-rendering ...` where ParaView is built for it). The same
pipeline is the one docs/paraview.md describes by hand: grain outlines in grey (floating grains
dark), the contacts as tubes whose radius and colour follow fn, the wall lines and the period's
edges in black. The last frame is drawn, or the one nearest --strain.
"""

import argparse

from paraview.simple import (
    ColorBy, CreateView, ExtractSurface, GetAnimationScene, GetColorTransferFunction, GetScalarBar,
    PVDReader, Render, SaveScreenshot, Show, Threshold, Tube, UpdatePipeline)

p = argparse.ArgumentParser()
p.add_argument("vtk", help="the folder `granular-worker export --vtk` wrote")
p.add_argument("png", help="the picture to write")
p.add_argument("--strain", type=float, help="the frame nearest this strain (default: the last)")
p.add_argument("--width", type=int, default=1600)
a = p.parse_args()

grains = PVDReader(FileName=a.vtk + "/grains.pvd")
contacts = PVDReader(FileName=a.vtk + "/contacts.pvd")
walls = PVDReader(FileName=a.vtk + "/walls.pvd")

times = list(contacts.TimestepValues) if contacts.TimestepValues else [0.0]
t = times[-1] if a.strain is None else min(times, key=lambda s: abs(s - a.strain))
scene = GetAnimationScene()
scene.UpdateAnimationUsingDataTimeSteps()
scene.AnimationTime = t

view = CreateView("RenderView")
view.OrientationAxesVisibility = 0
view.Background = [1.0, 1.0, 1.0]
# ParaView 5.10 and later keep the background in a palette unless told otherwise.
if hasattr(view, "UseColorPaletteForBackground"):
    view.UseColorPaletteForBackground = 0
view.ViewTime = t

g = Show(grains, view)
ColorBy(g, ("CELLS", "floating"))
floating = GetColorTransferFunction("floating")
floating.RGBPoints = [0.0, 0.86, 0.86, 0.86, 1.0, 0.35, 0.35, 0.35]
floating.Discretize = 0
g.EdgeColor = [0.45, 0.45, 0.45]

# The force-bearing contacts only (fn > 0), as tubes: radius from 0.03 to 0.3 mean grain sizes
# between the smallest and the largest fn of the frame.
UpdatePipeline(time=t, proxy=contacts)
fn_range = contacts.PointData["fn"].GetRange()
carrying = Threshold(Input=contacts, Scalars=["CELLS", "fn"])
if hasattr(carrying, "LowerThreshold"):
    carrying.LowerThreshold = 1e-12
    carrying.UpperThreshold = max(fn_range[1], 1e-12)
else:
    carrying.ThresholdRange = [1e-12, max(fn_range[1], 1e-12)]
# Threshold makes an unstructured grid; Tube takes polydata.
tubes = Tube(Input=ExtractSurface(Input=carrying))
tubes.Scalars = ["POINTS", "fn"]
tubes.VaryRadius = "By Scalar"
tubes.Radius = 0.03
tubes.RadiusFactor = 10.0
tubes.NumberofSides = 12
c = Show(tubes, view)
ColorBy(c, ("POINTS", "fn"))
fn_lut = GetColorTransferFunction("fn")
fn_lut.RGBPoints = [0.0, 1.0, 0.75, 0.45, fn_range[1], 0.55, 0.0, 0.0]
fn_lut.AutomaticRescaleRangeMode = "Never"
bar = GetScalarBar(fn_lut, view)
bar.Title = "fn"
bar.ComponentTitle = ""
bar.TitleColor = [0.0, 0.0, 0.0]
bar.LabelColor = [0.0, 0.0, 0.0]
bar.WindowLocation = "Any Location"
bar.Orientation = "Vertical"
bar.Position = [0.9, 0.05]
bar.ScalarBarLength = 0.3
c.SetScalarBarVisibility(view, True)

w = Show(walls, view)
w.ColorArrayName = ["POINTS", ""]
w.AmbientColor = w.DiffuseColor = [0.0, 0.0, 0.0]
w.LineWidth = 2.0

# Straight down on the xy plane, the grains filling the picture with a margin and room for the
# colour bar on the right.
UpdatePipeline(time=t, proxy=grains)
x0, x1, y0, y1, _, _ = grains.GetDataInformation().GetBounds()
width, height = 1.25 * (x1 - x0), 1.06 * (y1 - y0)
view.ViewSize = [a.width, int(a.width * height / width)]
view.InteractionMode = "2D"
Render(view)  # the first render resets the camera: placed after it
view.CameraParallelProjection = 1
view.CameraFocalPoint = [x0 + 0.5 * width - 0.03 * (x1 - x0), 0.5 * (y0 + y1), 0.0]
view.CameraPosition = [view.CameraFocalPoint[0], view.CameraFocalPoint[1], 100.0]
view.CameraViewUp = [0.0, 1.0, 0.0]
view.CameraParallelScale = 0.5 * height
Render(view)
SaveScreenshot(a.png, view, ImageResolution=view.ViewSize, TransparentBackground=0)
print(f"wrote {a.png}: strain {t:.4f}, fn up to {fn_range[1]:.3g}")
