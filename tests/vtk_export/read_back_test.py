#!/usr/bin/python3
"""`granular-worker export --vtk` read back by VTK's own readers.

Runs a real short study with `granular-worker run --archive`, exports its archive, and reads
the .pvd, .vtm and .vtp files with vtkXMLMultiBlockDataReader and vtkXMLPolyDataReader
(Debian's python3-vtk9: run with /usr/bin/python3, whose site-packages hold it). What they read
is compared with a dump of the archive that this test writes with h5dump (hdf5-tools), so the
reference goes through neither the exporter nor the archive library, and with the counts of
`granular-worker analyze` (the analysis library's floating grains and contacts).

Exit 0: every check passed; 1: a check failed (each is printed); 77: VTK's Python bindings or
h5dump are missing (ctest reports the test as skipped, SKIP_RETURN_CODE).
"""

import argparse
import glob
import json
import math
import os
import shutil
import signal
import subprocess
import sys
import tempfile
import time
import xml.etree.ElementTree as ET

SKIP = 77

try:
    from vtkmodules.vtkCommonDataModel import vtkCompositeDataSet
    from vtkmodules.vtkIOXML import vtkXMLMultiBlockDataReader, vtkXMLPolyDataReader
except ImportError as e:
    print(f"SKIP: VTK's Python bindings are not importable ({e}); install python3-vtk9 and run "
          "with /usr/bin/python3")
    sys.exit(SKIP)

failures = []


def check(ok, what):
    if not ok:
        failures.append(what)
        print("FAIL:", what)


def run(cmd, **kw):
    r = subprocess.run(cmd, capture_output=True, text=True, **kw)
    if r.returncode != 0:
        print("command failed:", " ".join(cmd), "\n", r.stdout[-3000:], r.stderr[-3000:])
        sys.exit(1)
    return r.stdout


def h5dump(archive, dataset, out):
    """The values of one dataset as a flat list, via a text file written by h5dump."""
    path = os.path.join(out, dataset.strip("/").replace("/", "_") + ".txt")
    run(["h5dump", "-m", "%.17g", "-y", "-w", "0", "-o", path, "-d", dataset, archive])
    with open(path) as f:
        text = f.read().replace(",", " ").split()
    return [float(v) for v in text]


def array(data, name, cells=True):
    attrs = data.GetCellData() if cells else data.GetPointData()
    a = attrs.GetArray(name)
    if a is None:
        raise KeyError(f"no {'cell' if cells else 'point'} array {name}")
    n = a.GetNumberOfTuples() * a.GetNumberOfComponents()
    return [a.GetValue(k) for k in range(n)], a.GetNumberOfComponents()


def read_vtp(path):
    r = vtkXMLPolyDataReader()
    r.SetFileName(path)
    r.Update()
    return r.GetOutput()


def frame_steps(archive, out):
    return [int(v) for v in h5dump(archive, "/particles/grains/box/edges/step", out)]


def check_stopped_and_resumed(worker, study, work):
    """`run --archive` stopped in its shear and run again: the archive keeps one frame per step
    and its copy beside the checkpoint goes at the end; a copy that cannot be read fails the run
    naming it, with the checkpoint and the archive left as they were."""
    out = os.path.join(work, "resumed")
    first = subprocess.Popen([worker, "run", study, "--out", out, "--archive"],
                             stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    csv = glob.glob(os.path.join(out, "*.csv"))
    while first.poll() is None and not csv:  # written at the end of the compression
        csv = glob.glob(os.path.join(out, "*.csv"))
        time.sleep(0.01)
    first.send_signal(signal.SIGINT)
    _, err = first.communicate(timeout=60)
    if first.returncode == 0:
        print("note: the run ended before it could be stopped; its resume is not checked")
        return
    check(first.returncode == 130, f"a stopped run exits 130, got {first.returncode}: {err[-2000:]}")
    name = os.path.basename(csv[0])[:-len(".csv")]
    kept = os.path.join(out, name + ".checkpoint.h5")
    check(os.path.exists(kept), "the archive's copy lies beside the checkpoint")

    # A copy HDF5 cannot read: refused, naming it, and nothing replaced.
    broken = os.path.join(work, "broken")
    shutil.copytree(out, broken)
    with open(os.path.join(broken, name + ".checkpoint.h5"), "wb") as f:
        f.write(b"not HDF5")
    with open(os.path.join(broken, name + ".h5"), "rb") as f:
        archive_before = f.read()
    r = subprocess.run([worker, "run", study, "--out", broken, "--archive"], capture_output=True,
                       text=True, timeout=120)
    check(r.returncode == 1, f"a run whose archive cannot be continued exits 1, got {r.returncode}")
    check(os.path.join(broken, name + ".checkpoint.h5") in r.stderr,
          f"the refusal names the copy: {r.stderr[-2000:]}")
    check("ignoring checkpoint" not in r.stderr, "an archive failure is not a bad checkpoint")
    check(os.path.exists(os.path.join(broken, name + ".checkpoint")), "the checkpoint is kept")
    with open(os.path.join(broken, name + ".h5"), "rb") as f:
        check(f.read() == archive_before, "the archive is left as it was")

    r = subprocess.run([worker, "run", study, "--out", out, "--archive"], capture_output=True,
                       text=True, timeout=120)
    check(r.returncode == 0, f"the resumed run succeeds: {r.stderr[-2000:]}")
    check("resuming from" in r.stderr, "the second command resumes the run")
    check(not os.path.exists(kept), "the archive's copy is gone once the run is finished")
    dump = os.path.join(work, "resumed-dump")
    os.makedirs(dump, exist_ok=True)
    steps = frame_steps(os.path.join(out, name + ".h5"), dump)
    check(all(b > a for a, b in zip(steps, steps[1:])),
          f"the resumed archive's frame steps increase: {steps}")


def main():
    p = argparse.ArgumentParser()
    p.add_argument("--worker", required=True, help="the granular-worker program")
    p.add_argument("--study", required=True, help="a tiny study file")
    p.add_argument("--keep", help="a folder to keep the files in (default: a temporary one)")
    a = p.parse_args()
    if shutil.which("h5dump") is None:
        print("SKIP: h5dump (hdf5-tools) is not on PATH; it writes the reference dump")
        sys.exit(SKIP)

    work = a.keep or tempfile.mkdtemp(prefix="granular_vtk_read_back_")
    os.makedirs(work, exist_ok=True)
    try:
        run([a.worker, "run", a.study, "--out", os.path.join(work, "run"), "--archive"])
        archives = glob.glob(os.path.join(work, "run", "*.h5"))
        check(len(archives) == 1, f"one archive from the run, found {archives}")
        archive = archives[0]
        vtk_dir = os.path.join(work, "vtk")
        report = json.loads(run([a.worker, "export", "--vtk", vtk_dir, archive]))
        ascii_dir = os.path.join(work, "vtk-ascii")
        run([a.worker, "export", "--vtk", ascii_dir, "--ascii", "--frames", "last", archive])
        analysis = json.loads(run([a.worker, "analyze", archive, "--from-strain", "0",
                                   "--what", "stress"]))["frames"]

        dump = os.path.join(work, "dump")
        os.makedirs(dump, exist_ok=True)
        d = {name: h5dump(archive, path, dump) for name, path in {
            "diameter": "/particles/grains/diameter",
            "lambda": "/particles/grains/lambda",
            "position": "/particles/grains/position/value",
            "angle": "/particles/grains/angle/value",
            "velocity": "/particles/grains/velocity/value",
            "omega": "/particles/grains/angular_velocity/value",
            "glued": "/particles/grains/glued/value",
            "offset": "/contacts/frame_offset",
            "a": "/contacts/a",
            "b": "/contacts/b",
            "fn": "/contacts/fn",
            "ft": "/contacts/ft",
            "gap": "/contacts/gap",
            "normal": "/contacts/normal",
            "branch": "/contacts/branch",
            "strain": "/observables/frames/strain/value",
            "origin": "/observables/frames/period_origin/value",
            "length": "/observables/frames/period_length/value",
            "bottom": "/observables/frames/bottom_level/value",
            "top": "/observables/frames/top_level/value",
        }.items()}
        n = len(d["diameter"])
        frames = len(d["strain"])
        steps = frame_steps(archive, dump)
        check(all(b > a for a, b in zip(steps, steps[1:])),
              f"one frame per step, the compressed sample once: {steps}")
        check(frames >= 3, f"the run left {frames} frames, at least 3 expected")
        check(len(report["frames"]) == frames, "the export names every frame")
        check(len(analysis) == frames, "analyze reads every frame")

        # The time index: one multiblock file per frame, the time value its strain.
        entries = ET.parse(os.path.join(vtk_dir, "run.pvd")).getroot().find("Collection")
        entries = entries.findall("DataSet")
        check(len(entries) == frames, f"run.pvd has {len(entries)} entries, {frames} frames")
        crossing = 0
        for k, e in enumerate(entries):
            check(float(e.get("timestep")) == d["strain"][k], f"frame {k}: timestep is its strain")
            mb = vtkXMLMultiBlockDataReader()
            mb.SetFileName(os.path.join(vtk_dir, e.get("file")))
            mb.Update()
            out = mb.GetOutput()
            names = [out.GetMetaData(i).Get(vtkCompositeDataSet.NAME())
                     for i in range(out.GetNumberOfBlocks())]
            check(names == ["grains", "centres", "contacts", "walls"], f"frame {k}: blocks {names}")
            grains, centres, contacts, walls = (out.GetBlock(i) for i in range(4))

            # Grains: one polygon and one vertex each, their values bit for bit.
            check(grains.GetNumberOfPolys() == n, f"frame {k}: {grains.GetNumberOfPolys()} outlines")
            check(centres.GetNumberOfVerts() == n, f"frame {k}: {centres.GetNumberOfVerts()} centres")
            for name, key in (("diameter", "diameter"), ("lambda", "lambda")):
                check(array(grains, name)[0] == d[key], f"frame {k}: grains {name}")
                check(array(centres, name, False)[0] == d[key], f"frame {k}: centres {name}")
            for name, key in (("angle", "angle"), ("angular_velocity", "omega"), ("glued", "glued")):
                check(array(grains, name)[0] == d[key][k * n:(k + 1) * n], f"frame {k}: {name}")
            vel, comps = array(centres, "velocity", False)
            check(comps == 3, f"frame {k}: velocity has {comps} components")
            check(vel[0::3] == d["velocity"][2 * k * n:2 * (k + 1) * n:2]
                  and vel[1::3] == d["velocity"][2 * k * n + 1:2 * (k + 1) * n:2]
                  and all(z == 0.0 for z in vel[2::3]), f"frame {k}: velocity")
            pos = [centres.GetPoint(i) for i in range(n)]
            check([q[0] for q in pos] == d["position"][2 * k * n:2 * (k + 1) * n:2]
                  and [q[1] for q in pos] == d["position"][2 * k * n + 1:2 * (k + 1) * n:2],
                  f"frame {k}: centres at the archive's positions")
            check(array(grains, "grain")[0] == list(range(n)), f"frame {k}: grain index")
            floating = sum(array(grains, "floating")[0])
            conn = analysis[k]["analysis"]["connectivity"]
            check(floating == conn["floating"],
                  f"frame {k}: {floating} floating grains, analyze says {conn['floating']}")
            classes = set(array(grains, "shape_class")[0])
            check(classes <= {0, 1} and 0 in classes, f"frame {k}: shape classes {classes}")

            # Contacts: one line each, from centre(a) along the stored branch.
            lo, hi = int(d["offset"][k]), int(d["offset"][k + 1])
            m = hi - lo
            check(contacts.GetNumberOfLines() == m == conn["contact_points"],
                  f"frame {k}: {contacts.GetNumberOfLines()} lines, {m} contacts in the archive")
            for name in ("a", "b", "fn", "ft", "gap"):
                check(array(contacts, name)[0] == d[name][lo:hi], f"frame {k}: contacts {name}")
            normal, _ = array(contacts, "normal")
            check(normal[0::3] == d["normal"][2 * lo:2 * hi:2], f"frame {k}: normal x")
            fn_points, _ = array(contacts, "fn", False)
            check(fn_points[0::2] == d["fn"][lo:hi], f"frame {k}: fn on the lines' points")
            force, _ = array(contacts, "force")
            origin, length = d["origin"][k], d["length"][k]
            for c in range(m):
                p0 = contacts.GetPoint(2 * c)
                p1 = contacts.GetPoint(2 * c + 1)
                bx, by = d["branch"][2 * (lo + c)], d["branch"][2 * (lo + c) + 1]
                seg = math.hypot(p1[0] - p0[0], p1[1] - p0[1])
                if abs(seg - math.hypot(bx, by)) > 1e-9 or seg > 0.5 * length:
                    check(False, f"frame {k} contact {c}: line {seg} long, branch "
                                 f"{math.hypot(bx, by)}, period {length}")
                a_ = int(d["a"][lo + c])
                check(p0[0] == d["position"][2 * (k * n + a_)], f"frame {k} contact {c}: from a")
                if not (origin <= p1[0] < origin + length):
                    crossing += 1
                fx = d["fn"][lo + c] * normal[3 * c] - d["ft"][lo + c] * normal[3 * c + 1]
                if abs(force[3 * c] - fx) > 1e-12 * max(1.0, abs(fx)):
                    check(False, f"frame {k} contact {c}: force x {force[3 * c]} vs {fx}")

            # Walls: the two wall lines over the period, and the period's edges.
            check(walls.GetNumberOfLines() == 4, f"frame {k}: {walls.GetNumberOfLines()} wall lines")
            check(walls.GetPoint(0)[1] == d["bottom"][k] and walls.GetPoint(2)[1] == d["top"][k],
                  f"frame {k}: wall levels")
            check(contacts.GetFieldData().GetArray("strain").GetValue(0) == d["strain"][k],
                  f"frame {k}: field data strain")
        check(crossing > 0, "some contact crosses the periodic boundary (a short line leaving "
                            "the cell)")

        # Each kind's own time index reads too.
        for kind, count in (("grains", n), ("contacts", None)):
            es = ET.parse(os.path.join(vtk_dir, kind + ".pvd")).getroot().find("Collection")
            es = es.findall("DataSet")
            check(len(es) == frames, f"{kind}.pvd has {len(es)} entries")
            last = read_vtp(os.path.join(vtk_dir, es[-1].get("file")))
            if count is not None:
                check(last.GetNumberOfCells() == count, f"{kind}.pvd: last frame's cells")

        # ASCII holds the same values as binary.
        es = ET.parse(os.path.join(ascii_dir, "contacts.pvd")).getroot().find("Collection")
        es = es.findall("DataSet")
        check(len(es) == 1, "--frames last exports one frame")
        text = read_vtp(os.path.join(ascii_dir, es[0].get("file")))
        binary = read_vtp(os.path.join(vtk_dir, "frames", f"{frames - 1:06d}_contacts.vtp"))
        for name in ("fn", "ft", "gap", "normal", "a", "b"):
            check(array(text, name)[0] == array(binary, name)[0], f"ascii and binary {name}")

        check_stopped_and_resumed(a.worker, a.study, work)

        print(f"{frames} frames of {n} grains, {int(d['offset'][-1])} contacts, {crossing} "
              f"across the period: {len(failures)} failures")
    finally:
        if not a.keep:
            shutil.rmtree(work, ignore_errors=True)
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
