#!/usr/bin/env python3
"""Renders one bench scene with a VTK 9.1 volume mapper and times only the render.

Called by `volflow bench` for points with a "peer" setting (bench/README.md "Peers"); also usable
by hand:

    vtk_peer.py probe                 exit 0 when vtk imports, printing its version
    vtk_peer.py run IN.json OUT.json  render as IN.json says, write timings and the image

IN.json (written by the harness):
    mapper      zsweep | ug-raycast | projected-tetrahedra | fixed-point
    data        {"kind": "mesh", "vtu": path, "field": name}
                {"kind": "volume", "raw": path (float32, x fastest), "dims", "spacing", "origin"}
    transfer_function  {"color": [[s, r, g, b]...], "opacity": [[s, a]...], "unit_distance": d}
    camera      position, focal_point, view_up, view_angle, parallel_projection, parallel_scale
    width, height, threads, warmup, repeats
    sample_distance    fixed-point: world distance between samples along a ray
    integrator  unstructured ray integrator: default | linear | partial | preintegration |
                homogeneous
    image       path of the output: float32 RGBA, premultiplied, row 0 at the top
OUT.json: frame_seconds (list), vtk_version, mapper_class, integrator, pixel_shift, image.

Semantics kept equal to volflow's (docs/design.md):
- Camera fields are vtkCamera's already. volflow's rays go through pixel centres; VTK's Bunyk
  ray caster (ug-raycast) shoots them through pixel corners, so its view is shifted by half a
  pixel with vtkCamera::SetWindowCenter. PIXEL_SHIFT below holds, per mapper, the shift of
  {0, +-1/2} x {0, +-1/2} with the least error against volflow's exact reference (real SPX at
  96x80: ug-raycast RMSE 0.0059 shifted vs 0.0136 not; zsweep 0.0098 vs >= 0.011, projected
  tetrahedra 0.0026 vs >= 0.015; ironProt: fixed-point 0.0156 vs >= 0.016 for quarter pixels).
  bench_harness_test (VtkPeersMatchTheReferenceWhenInstalled) rechecks them.
- Transfer functions: the same nodes, clamped, linear, unshaded. The opacity unit distance is
  vtkVolumeProperty's ScalarOpacityUnitDistance, which VTK's unstructured integrators read as
  extinction per unit distance (tau = a / d, volflow's mesh convention) and the fixed-point mapper
  as the opacity of a slab of thickness d (volflow's volume convention).
- ImageSampleDistance 1 and no automatic adjustment: every pixel is a ray.
- Read back: the float RGBA of the back buffer, over a transparent black background, which the
  mappers blend premultiplied (GL_ONE, GL_ONE_MINUS_SRC_ALPHA); the buffer has 8 bits per channel,
  so the image is quantized to 1/255.
"""
import json
import struct
import sys
import time

# Half-pixel shifts (in pixels, x right, y up in VTK's window) that put each mapper's rays through
# volflow's pixel centres.
PIXEL_SHIFT = {
    "zsweep": (0.0, 0.0),
    "ug-raycast": (0.5, 0.5),
    "projected-tetrahedra": (0.0, 0.0),
    "fixed-point": (0.0, 0.0),
}


def probe():
    try:
        import vtkmodules.vtkCommonCore as core
    except ImportError as e:
        print("vtk not importable: %s" % e)
        return 1
    print(core.vtkVersion.GetVTKVersion())
    return 0


def load_data(data):
    if data["kind"] == "mesh":
        from vtkmodules.vtkIOXML import vtkXMLUnstructuredGridReader
        reader = vtkXMLUnstructuredGridReader()
        reader.SetFileName(data["vtu"])
        reader.Update()
        grid = reader.GetOutput()
        field = data.get("field") or grid.GetPointData().GetArrayName(0)
        grid.GetPointData().SetActiveScalars(field)
        return grid
    from vtkmodules.vtkIOImage import vtkImageReader2
    reader = vtkImageReader2()
    reader.SetFileName(data["raw"])
    reader.SetFileDimensionality(3)
    dims = data["dims"]
    reader.SetDataExtent(0, dims[0] - 1, 0, dims[1] - 1, 0, dims[2] - 1)
    reader.SetDataSpacing(*data["spacing"])
    reader.SetDataOrigin(*data["origin"])
    reader.SetDataScalarTypeToFloat()
    reader.SetDataByteOrderToLittleEndian()
    reader.SetNumberOfScalarComponents(1)
    reader.FileLowerLeftOn()  # slice rows in file order: y grows with the row index
    reader.Update()
    return reader.GetOutput()


def make_property(tf):
    from vtkmodules.vtkCommonDataModel import vtkPiecewiseFunction
    from vtkmodules.vtkRenderingCore import vtkColorTransferFunction, vtkVolumeProperty
    color = vtkColorTransferFunction()
    color.SetColorSpaceToRGB()
    color.SetClamping(1)
    for s, r, g, b in tf["color"]:
        color.AddRGBPoint(s, r, g, b)
    opacity = vtkPiecewiseFunction()
    opacity.SetClamping(1)
    for s, a in tf["opacity"]:
        opacity.AddPoint(s, a)
    prop = vtkVolumeProperty()
    prop.SetColor(color)
    prop.SetScalarOpacity(opacity)
    prop.SetScalarOpacityUnitDistance(tf["unit_distance"])
    prop.SetInterpolationTypeToLinear()
    prop.ShadeOff()
    return prop


def make_integrator(name):
    import vtkmodules.vtkRenderingVolume as rv
    classes = {
        "linear": rv.vtkUnstructuredGridLinearRayIntegrator,
        "partial": rv.vtkUnstructuredGridPartialPreIntegration,
        "preintegration": rv.vtkUnstructuredGridPreIntegration,
        "homogeneous": rv.vtkUnstructuredGridHomogeneousRayIntegrator,
    }
    if name in (None, "", "default"):
        return None
    if name not in classes:
        raise SystemExit("vtk_peer: unknown integrator '%s'" % name)
    return classes[name]()


def make_mapper(spec, data):
    import vtkmodules.vtkRenderingVolume as rv
    import vtkmodules.vtkRenderingVolumeOpenGL2  # noqa: F401  (registers the OpenGL overrides)
    kind = spec["mapper"]
    threads = int(spec.get("threads", 1))
    integrator = make_integrator(spec.get("integrator"))
    if kind == "zsweep":
        m = rv.vtkUnstructuredGridVolumeZSweepMapper()
    elif kind == "ug-raycast":
        m = rv.vtkUnstructuredGridVolumeRayCastMapper()
        m.SetNumberOfThreads(threads)
    elif kind == "projected-tetrahedra":
        m = rv.vtkProjectedTetrahedraMapper()
    elif kind == "fixed-point":
        m = rv.vtkFixedPointVolumeRayCastMapper()
        m.SetNumberOfThreads(threads)
        m.LockSampleDistanceToInputSpacingOff()
        m.SetSampleDistance(spec["sample_distance"])
        m.SetInteractiveSampleDistance(spec["sample_distance"])
        m.SetFinalColorWindow(1.0)
        m.SetFinalColorLevel(0.5)
    else:
        raise SystemExit("vtk_peer: unknown mapper '%s'" % kind)
    if hasattr(m, "SetImageSampleDistance"):
        m.SetImageSampleDistance(1.0)
        m.SetMinimumImageSampleDistance(1.0)
        m.SetMaximumImageSampleDistance(1.0)
        m.AutoAdjustSampleDistancesOff()
    if integrator is not None and hasattr(m, "SetRayIntegrator"):
        m.SetRayIntegrator(integrator)
    m.SetInputData(data)
    return m


def set_camera(cam, c, width, height, shift):
    cam.SetPosition(*c["position"])
    cam.SetFocalPoint(*c["focal_point"])
    cam.SetViewUp(*c["view_up"])
    cam.SetViewAngle(c["view_angle"])
    cam.SetParallelProjection(1 if c["parallel_projection"] else 0)
    cam.SetParallelScale(c["parallel_scale"])
    # SetWindowCenter is in normalized viewport units: a pixel is 2 / size of them.
    cam.SetWindowCenter(2.0 * shift[0] / width, 2.0 * shift[1] / height)


def run(in_path, out_path):
    with open(in_path) as f:
        spec = json.load(f)
    import vtkmodules.vtkCommonCore as core
    from vtkmodules.vtkRenderingCore import vtkRenderer, vtkRenderWindow, vtkVolume
    import vtkmodules.vtkRenderingOpenGL2  # noqa: F401

    threads = int(spec.get("threads", 1))
    core.vtkMultiThreader.SetGlobalMaximumNumberOfThreads(threads)
    width, height = int(spec["width"]), int(spec["height"])
    data = load_data(spec["data"])
    mapper = make_mapper(spec, data)
    volume = vtkVolume()
    volume.SetMapper(mapper)
    volume.SetProperty(make_property(spec["transfer_function"]))

    renderer = vtkRenderer()
    renderer.SetBackground(0.0, 0.0, 0.0)
    renderer.SetBackgroundAlpha(0.0)
    renderer.AddVolume(volume)
    window = vtkRenderWindow()
    window.SetOffScreenRendering(1)
    window.SetAlphaBitPlanes(1)
    window.SetMultiSamples(0)
    window.SetSize(width, height)
    window.AddRenderer(renderer)
    shift = spec.get("pixel_shift", PIXEL_SHIFT[spec["mapper"]])
    camera = renderer.GetActiveCamera()
    set_camera(camera, spec["camera"], width, height, shift)
    renderer.ResetCameraClippingRange()

    # The first frames build the mappers' view-independent structures; they are not timed.
    for _ in range(int(spec.get("warmup", 1))):
        window.Render()
    seconds = []
    for _ in range(max(1, int(spec.get("repeats", 1)))):
        camera.Modified()  # a changed view, so that no mapper reuses its previous image
        t0 = time.perf_counter()
        window.Render()
        seconds.append(time.perf_counter() - t0)

    pixels = core.vtkFloatArray()
    window.GetRGBAPixelData(0, 0, width - 1, height - 1, 0, pixels)
    values = [pixels.GetValue(i) for i in range(width * height * 4)]
    with open(spec["image"], "wb") as f:
        for row in range(height - 1, -1, -1):  # OpenGL row 0 is the bottom one
            start = row * width * 4
            f.write(struct.pack("<%df" % (width * 4), *values[start:start + width * 4]))
    out = {
        "frame_seconds": seconds,
        "vtk_version": core.vtkVersion.GetVTKVersion(),
        "mapper_class": mapper.GetClassName(),
        "integrator": spec.get("integrator") or "default",
        "pixel_shift": list(shift),
        "threads": threads,
        "image": spec["image"],
        "width": width,
        "height": height,
    }
    with open(out_path, "w") as f:
        json.dump(out, f, indent=1)
    return 0


def main(argv):
    if len(argv) == 2 and argv[1] == "probe":
        return probe()
    if len(argv) == 4 and argv[1] == "run":
        return run(argv[2], argv[3])
    sys.stderr.write(__doc__)
    return 2


if __name__ == "__main__":
    sys.exit(main(sys.argv))
