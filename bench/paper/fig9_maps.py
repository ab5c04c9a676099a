#!/usr/bin/python3
"""The paper's Fig. 9 from a needle-dem run: blade-frame maps of the local mean aspect ratio and of
the breakage events per unit time per unit volume, in two horizontal slabs, after three
revolutions of the breakage phase.

    /usr/bin/python3 bench/paper/fig9_maps.py --run run/pipeline --out /tmp/fig9 [--revolutions 1,2,3]

writes OUT/fig9.svg, OUT/fig9.png and OUT/fig9.json (the numbers behind every map) and prints one
summary line per map. numpy, h5py and matplotlib only.

What is mapped (paper section 5.1, caption of Fig. 9)
-----------------------------------------------------
* Two slabs, centred at --heights (default 20 D and 4 D: the paper's H_upper and H_lower) above
  the base (the floor plane of the scene, z = 0 in the shipped scenes), each --thickness thick
  (default 2 D, i.e. +-1 D). D = 2 x the particles' radius (the median radius of the first
  snapshot used).
* The grid is polar about the impeller's axis, (r, theta_blade): --r-bins rings from the shaft's
  radius to the container's, --theta-bins sectors from theta_blade = 0. Like the paper's
  "overlapping averaging spherical bins", each cell's value is averaged over a window
  (--theta-window degrees by --r-window D, default 30 deg x 5 D) centred on the cell, so
  neighbouring windows overlap; --theta-window 0 --r-window 0 gives plain, disjoint bins.
* (b) mean AR: the number mean of AR = length / (2 radius) over the particles whose centre lies
  in the window and the slab, from the snapshot (snapshots/snapshot_STEP.h5, /particles:
  position, length, radius) nearest in time to the end of the chosen revolution of the breakage
  phase. Windows with fewer than --min-count particles are blank (NaN), not zero.
  --ar-source frames reads the VTP frames instead (position, radius, shapez = L - 2R), which are
  usually written far more often than the snapshots.
* (c) breakage events per s per m^3: the /events of dem.h5 (x, y, z: the breakage plane's
  centre; time) in the window and slab, divided by the window's volume (its annulus sector
  clipped to the shaft and the container, times the slab thickness) and the duration of the
  time window. The time window is the revolution before the snapshot (--events-window snapshot,
  the default: from the time the impeller was one turn short of the snapshot's angle to the
  snapshot, clipped at the start of breakage) or the chosen revolution itself (--events-window
  revolution: from revolution k-1 to k of the breakage phase). A cell is blank when the snapshot
  has fewer than --min-count particles in its window and no event happened there (no material:
  not a measured zero).
* The chosen revolutions (--revolutions, counted from the start of the first breakage phase;
  default three spread over the breakage phases, e.g. 1,2,3 for a three-turn phase).

How the impeller's angle is known (needle-dem's C++, read for this script)
----------------------------------------------------------------------------
* The rate: a phase's wall action {"rotate": {"rpm": N}} or {"rad_s": w}, rpm converted as
  w = N 2 pi / 60 (dem/scene/Scene.cpp:225). At the start of each phase, for each wall the
  phase names, "stop" first sets the rate to 0, then "rotate" sets it (dem/run/Runner.cpp, SceneRun::beginPhase);
  a wall the phase does not name keeps its rate: the rotation carries across phases.
* The angle: MeshWall starts at angle_ = 0 (dem/walls/MeshWall.hpp:62) and every step adds
  omega_ dt (dem/walls/MeshWall.cpp:261, MeshWall::advance), walls advancing in the same step as
  the clock (dem/sim/Simulation.cpp:342-343); it is never reset (a checkpoint saves and restores
  it, MeshWall.cpp:349-360). So angle(t) = integral_0^t omega dt, exactly the sum over phases of
  omega_phase x (time spent in the phase up to t), computed here from /phases start_time,
  end_time and the scene's phases (/scene/json) - no revolution rounding: the "agitate" phase of
  the shipped scenes, which ends on a revolution count tested every check_every steps, runs a
  little past one turn, and that overshoot is kept.
* The sense: body -> lab is a right-handed (Rodrigues) rotation by angle_ about the wall's unit
  axis (dem/walls/MeshWall.cpp:73-77), so a positive rate turns the impeller anticlockwise seen
  from above when the axis is +z (the scenes' [0, 0, 1]); an axis of -z reverses it. Only a
  vertical axis is supported here.
* The blades at angle 0: the mesh's vertices are scale x vertex + offset (dem/sim/Simulation.cpp:
  33-36) in the lab frame at t = 0 (the STL path relative to the scene file's folder,
  dem/scene/Scene.cpp:208; this script takes the folder from the provenance attribute
  scene_path). data/meshes/impeller-small.stl and impeller.stl are two flat rectangles in the
  plane y = 0: blades along +x and -x (theta_blade = 0 and 180 deg) from r = 5 to 48 mm and
  z = 1 to 13.5 mm (impeller.stl: 10 to 97 mm, z = 2 to 27 mm). The script reads the mesh and
  draws its edges: solid where the blade reaches into the slab, dashed where it does not.
* theta_blade = atan2(y - y_axis, x - x_axis) - angle(t), wrapped to [0, 360) deg, so the blades
  sit still in the maps. "In front of a blade" is the leading side: the blade moves towards
  increasing theta_blade for an anticlockwise impeller (the default run), so the front 30 deg of
  the blade at 0 deg is theta_blade in [0, 30) deg.

On the half-size default scene (data/scenes/agitation-cell-small.json, run/pipeline) the lid
settles at z = 31.5-33 mm (about 16 D) during breakage, so the paper's upper slab at 20 D lies
above the bed and its maps are blank (a warning says so); --heights 12,4 maps a slab between the
blade top (13.5 mm) and the lid instead. That run also has only two snapshots in its breakage
phase (t = 4.07 s and the end), so revolutions 1 and 2 share one; --ar-source frames uses the
frames, written every 0.3 revolutions.

Exit status 2, with a message, for a folder without dem.h5, without snapshots (or frames), with
no breakage events or no breakage phase, or with revolutions outside the breakage phases.
"""
import argparse
import base64
import datetime
import json
import math
import pathlib
import sys
import xml.etree.ElementTree as ET

import h5py
import numpy as np

ROOT = pathlib.Path(__file__).resolve().parents[2]
TWO_PI = 2 * math.pi


class Refused(Exception):
    """A run this script cannot map: reported with exit status 2."""


def warn(msg):
    print(f"fig9_maps.py: warning: {msg}", file=sys.stderr)


# ----------------------------------------------------------------------------- reading the run

def read_stl(path):
    """Triangles (n x 3 x 3) of an ASCII or binary STL, told apart as dem/walls/Stl.cpp does."""
    data = pathlib.Path(path).read_bytes()
    if len(data) >= 84:
        n = int(np.frombuffer(data[80:84], "<u4")[0])
        if len(data) == 84 + 50 * n:
            rec = np.frombuffer(data[84:], dtype=np.dtype([("n", "<f4", 3), ("v", "<f4", (3, 3)), ("a", "<u2")]))
            return rec["v"].astype(float)
    words = data.decode("ascii", "replace").split()
    if not words or words[0] != "solid":
        raise Refused(f"{path}: neither a binary nor an ASCII STL")
    verts = [[float(words[i + 1]), float(words[i + 2]), float(words[i + 3])] for i, w in enumerate(words) if w == "vertex"]
    if not verts or len(verts) % 3:
        raise Refused(f"{path}: no facets of three vertices")
    return np.array(verts).reshape(-1, 3, 3)


class Run:
    """What the maps need from a needle-dem output folder."""

    def __init__(self, folder, wall_name=None):
        self.folder = pathlib.Path(folder)
        dem = self.folder / "dem.h5"
        if not dem.is_file():
            raise Refused(f"{dem}: not found (is {folder} a needle-dem output folder?)")
        with h5py.File(dem, "r") as f:
            if "scene/json" not in f:
                raise Refused(f"{dem}: no /scene/json")
            raw = f["scene/json"][()]
            self.scene = json.loads(raw.decode() if isinstance(raw, bytes) else raw)
            if "phases" not in f:
                raise Refused(f"{dem}: no /phases")
            ph = f["phases"]
            self.phase_start = ph["start_time"][...].astype(float)
            self.phase_end = ph["end_time"][...].astype(float)
            self.phase_names = [n.decode() if isinstance(n, bytes) else str(n) for n in ph["name"][...]]
            self.dt = float(f.attrs.get("time_step", 0.0))
            self.scene_path = None
            if "provenance" in f and "scene_path" in f["provenance"].attrs:
                sp = f["provenance"].attrs["scene_path"]
                self.scene_path = pathlib.Path(sp.decode() if isinstance(sp, bytes) else str(sp))
            if "events" not in f or "time" not in f["events"] or f["events/time"].shape[0] == 0:
                raise Refused(f"{dem}: no breakage events (/events is missing or empty): nothing to map")
            ev = f["events"]
            self.ev_t = ev["time"][...].astype(float)
            self.ev_xyz = np.stack([ev["x"][...], ev["y"][...], ev["z"][...]], axis=1).astype(float)
            self.breakage_enabled_time = ev.attrs.get("breakage_enabled_time")
            self.series_t = f["series/time"][...] if "series/time" in f else np.zeros(0)
            self.lid_z = f["series/lid_z"][...] if "series/lid_z" in f else None
        self._walls()
        self._kinematics(wall_name)

    def _walls(self):
        walls = self.scene.get("walls", [])
        self.floor_z, self.r_container, self.r_shaft = None, None, 0.0
        for w in walls:
            if w["type"] == "plane" and np.allclose(np.array(w["normal"]) / np.linalg.norm(w["normal"]), [0, 0, 1]):
                z = float(w["point"][2])
                self.floor_z = z if self.floor_z is None else min(self.floor_z, z)
            if w["type"] == "cylinder":
                ax = np.array(w["axis"], float)
                if abs(abs(ax[2]) / np.linalg.norm(ax) - 1) < 1e-9:
                    if w.get("inside", True):
                        self.r_container = float(w["radius"]) if self.r_container is None else min(self.r_container, float(w["radius"]))
                    else:
                        self.r_shaft = max(self.r_shaft, float(w["radius"]))
        if self.floor_z is None:
            warn("the scene has no floor plane (normal +z): heights are measured from z = 0")
            self.floor_z = 0.0
        self.has_lid = any(w.get("role") == "lid" for w in walls)

    def _kinematics(self, wall_name):
        walls = {w["name"]: w for w in self.scene.get("walls", [])}
        phases = self.scene.get("phases", [])
        if wall_name is None:
            imp = [n for n, w in walls.items() if w.get("role") == "impeller"]
            if not imp:
                imp = [n for n, w in walls.items() if w["type"] == "mesh" and any(
                    "rotate" in p.get("walls", {}).get(n, {}) for p in phases)]
            if len(imp) != 1:
                raise Refused(f"cannot tell the impeller among the walls ({', '.join(walls) or 'none'}): give --wall NAME")
            wall_name = imp[0]
        if wall_name not in walls or walls[wall_name]["type"] != "mesh":
            raise Refused(f"wall {wall_name!r}: not a mesh wall of the scene")
        w = walls[wall_name]
        self.wall = wall_name
        axis = np.array(w.get("axis", [0, 0, 1]), float)
        axis /= np.linalg.norm(axis)
        if abs(abs(axis[2]) - 1) > 1e-9:
            raise Refused(f"wall {wall_name!r}: axis {axis.tolist()} is not vertical; only a vertical impeller axis is mapped")
        self.sense = 1.0 if axis[2] > 0 else -1.0  # lab angle (anticlockwise about +z) per unit wall angle
        self.axis_point = np.array(w.get("axis_point", [0, 0, 0]), float)
        # Per recorded phase, the rate the wall turns at (carried over until a phase changes it,
        # "stop" before "rotate"), as dem/run/Runner.cpp sets it at each phase start.
        n = min(len(phases), len(self.phase_start))
        if n == 0:
            raise Refused("dem.h5 /phases is empty")
        if len(phases) != len(self.phase_start):
            warn(f"the scene has {len(phases)} phases, /phases {len(self.phase_start)} rows: using {n}")
        omega, self.omega, self.breakage = 0.0, [], []
        for p in phases[:n]:
            act = p.get("walls", {}).get(wall_name, {})
            if act.get("stop"):
                omega = 0.0
            rot = act.get("rotate")
            if rot is not None:
                omega = rot["rpm"] * TWO_PI / 60 if "rpm" in rot else float(rot["rad_s"])
            if "velocity" in act:
                warn(f"phase {p.get('name')!r} translates {wall_name!r}: the translation is not followed in the maps")
            self.omega.append(omega)
            self.breakage.append(bool(p.get("breakage", False)))
        self.omega = np.array(self.omega)
        self.ps, self.pe = self.phase_start[:n], self.phase_end[:n]
        if not any(self.breakage):
            raise Refused("the scene has no phase with \"breakage\": true")
        ib = [i for i, b in enumerate(self.breakage) if b]
        self.t_break = float(self.ps[ib[0]])
        self.t_break_end = float(self.pe[ib[-1]])
        self.rev_total = self.revs(self.t_break_end)
        if self.rev_total <= 0:
            raise Refused(f"the impeller {wall_name!r} does not turn during the breakage phases")

    def angle(self, t):
        """The impeller's lab angle (rad, anticlockwise about +z) at times t: integral of omega dt."""
        t = np.asarray(t, float)[..., None]
        span = np.clip(t - self.ps, 0, self.pe - self.ps)
        return self.sense * (span * self.omega).sum(-1)

    def revs(self, t):
        """Revolutions turned since breakage began (as dem/run/Runner.cpp counts them: |omega|)."""
        t = np.asarray(t, float)[..., None]
        span = np.clip(t - np.maximum(self.ps, self.t_break), 0, np.maximum(self.pe - np.maximum(self.ps, self.t_break), 0))
        return (span * np.abs(self.omega)).sum(-1) / TWO_PI

    def time_at_rev(self, k):
        """The time when the impeller has turned k revolutions since breakage began."""
        knots = np.unique(np.concatenate([[self.t_break], np.clip(np.concatenate([self.ps, self.pe]), self.t_break, None)]))
        return float(np.interp(k, self.revs(knots), knots))

    def lid_height(self, t0, t1):
        if self.lid_z is None or not self.has_lid or len(self.series_t) == 0:
            return None
        m = (self.series_t >= t0) & (self.series_t <= t1)
        if not m.any():
            m = np.argmin(np.abs(self.series_t - t1))
            return float(self.lid_z[m])
        return float(np.mean(self.lid_z[m]))

    def mesh(self):
        """The impeller's triangles (lab frame at t = 0, i.e. its body frame), or None."""
        w = next(w for w in self.scene["walls"] if w["name"] == self.wall)
        stl = pathlib.Path(w["stl"])
        tries = [stl] if stl.is_absolute() else []
        if not stl.is_absolute():
            if self.scene_path is not None:
                tries.append(self.scene_path.parent / stl)
            tries += [self.folder / stl, ROOT / "data/scenes" / stl, ROOT / "data/meshes" / stl.name]
        for p in tries:
            if p.is_file():
                tris = read_stl(p)
                self.mesh_path = p
                return float(w.get("scale", 1.0)) * tris + np.array(w.get("offset", [0, 0, 0]), float)
        warn(f"the impeller's STL {w['stl']!r} was not found (tried {', '.join(map(str, tries))}): blades not drawn")
        self.mesh_path = None
        return None


def snapshot_list(run):
    files = sorted((run.folder / "snapshots").glob("snapshot_*.h5"))
    out = []
    for p in files:
        try:
            with h5py.File(p, "r") as f:
                out.append((float(f["particles"].attrs["time"]), p))
        except (OSError, KeyError) as e:
            warn(f"{p}: unreadable ({e}); skipped")
    if not out:
        raise Refused(f"{run.folder / 'snapshots'}: no snapshots (snapshot_STEP.h5): the aspect-ratio maps need them "
                      "(set output.snapshot_every in the scene, or try --ar-source frames)")
    return out


def read_snapshot(path):
    with h5py.File(path, "r") as f:
        p = f["particles"]
        return p["position"][...].astype(float), p["length"][...].astype(float), p["radius"][...].astype(float)


def frame_list(run):
    pvd = run.folder / "frames.pvd"
    out = []
    if pvd.is_file():
        for ds in ET.parse(pvd).getroot().iter("DataSet"):
            out.append((float(ds.get("timestep")), run.folder / ds.get("file")))
    if not out:
        raise Refused(f"{run.folder}: no frames (frames.pvd listing frames/*.vtp) for --ar-source frames")
    return out


def _vtk_array(el, header):
    if el.get("format") != "binary" or el.get("compressor") is not None:
        raise Refused("only uncompressed inline binary VTP frames are read")
    text = "".join(el.text.split())
    dtype = {"Float64": "<f8", "Float32": "<f4", "Int64": "<i8", "Int32": "<i4"}[el.get("type")]
    hsize = np.dtype(header).itemsize
    hchars = 4 * math.ceil(hsize / 3)
    head = base64.b64decode(text[:hchars])
    if "=" in text[:hchars]:  # header and data encoded apart
        data = base64.b64decode(text[hchars:])
    else:
        data = base64.b64decode(text)[hsize:]
    nbytes = int(np.frombuffer(head[:hsize], header)[0])
    arr = np.frombuffer(data[:nbytes], dtype).astype(float)
    return arr.reshape(-1, int(el.get("NumberOfComponents", 1)))


def read_frame(path):
    root = ET.parse(path).getroot()
    header = {"UInt64": "<u8", "UInt32": "<u4"}[root.get("header_type", "UInt32")]
    arrays = {el.get("Name"): el for el in root.iter("DataArray")}
    pos = _vtk_array(arrays["Points"], header)
    radius = _vtk_array(arrays["radius"], header)[:, 0]
    length = _vtk_array(arrays["shapez"], header)[:, 0] + 2 * radius
    return pos, length, radius


# ----------------------------------------------------------------------------- the maps

class Grid:
    def __init__(self, r_in, r_out, r_bins, theta_bins, r_window, theta_window_deg):
        self.r_edges = np.linspace(r_in, r_out, r_bins + 1)
        self.t_edges = np.linspace(0, TWO_PI, theta_bins + 1)
        self.rc = 0.5 * (self.r_edges[1:] + self.r_edges[:-1])
        self.tc = 0.5 * (self.t_edges[1:] + self.t_edges[:-1])
        self.hr = 0.5 * max(r_window, self.r_edges[1] - self.r_edges[0])
        self.ht = 0.5 * max(math.radians(theta_window_deg), self.t_edges[1] - self.t_edges[0])
        self.r_in, self.r_out = r_in, r_out
        lo = np.clip(self.rc - self.hr, r_in, r_out)
        hi = np.clip(self.rc + self.hr, r_in, r_out)
        self.area = 0.5 * (hi ** 2 - lo ** 2) * (2 * self.ht)  # per ring (the same in every sector), m^2

    def windows(self, r, th):
        """Boolean (theta_bins, r_bins, n): point in the window of each cell (half-open)."""
        dt = (th[None, :] - self.tc[:, None] + math.pi) % TWO_PI - math.pi
        in_t = (dt >= -self.ht) & (dt < self.ht)
        dr = r[None, :] - self.rc[:, None]
        in_r = (dr >= -self.hr) & (dr < self.hr)
        return in_t[:, None, :] & in_r[None, :, :]


def to_blade_frame(run, xyz, t):
    d = xyz[:, :2] - run.axis_point[None, :2]
    r = np.hypot(d[:, 0], d[:, 1])
    th = (np.arctan2(d[:, 1], d[:, 0]) - run.angle(t)) % TWO_PI
    return r, th


def in_front(th, blades, sense, width):
    """Within `width` rad ahead of any blade for a blade turning with `sense` (+1 anticlockwise)."""
    m = np.zeros(th.shape, bool)
    for b in blades:
        m |= ((sense * (th - b)) % TWO_PI) < width
    return m


def blade_angles(tris, axis_point):
    """Angular positions (rad) of the blades: clusters of the mesh's edge points (outer 70 % of r)."""
    if tris is None:
        return []
    s = np.linspace(0, 1, 21)
    pts = np.concatenate([tris[:, i, None, :2] * (1 - s[:, None]) + tris[:, (i + 1) % 3, None, :2] * s[:, None]
                          for i in range(3)], axis=1).reshape(-1, 2) - axis_point[:2]
    r = np.hypot(pts[:, 0], pts[:, 1])
    th = np.arctan2(pts[:, 1], pts[:, 0])[r > 0.3 * r.max()] % TWO_PI
    hist = np.histogram(th, bins=360, range=(0, TWO_PI))[0] > 0
    if hist.all():
        return []
    start = int(np.argmin(hist))  # an empty degree: walk the circle from there
    out, cur = [], []
    for k in range(360):
        i = (start + k) % 360
        if hist[i]:
            cur.append(i)
        elif cur:
            out.append(cur)
            cur = []
    if cur:
        out.append(cur)
    res = []
    for c in out:
        lo, hi = math.radians(c[0]), math.radians(c[-1] + 1)
        sel = th[((th - lo) % TWO_PI) <= ((hi - lo) % TWO_PI)]
        res.append(float(np.angle(np.mean(np.exp(1j * sel))) % TWO_PI))
    return sorted(res)


def choose_revolutions(run, arg):
    if arg:
        ks = [float(x) for x in arg.split(",") if x.strip()]
    elif math.floor(run.rev_total + 1e-6) >= 3:
        ks = sorted(set(int(round(x)) for x in np.linspace(1, math.floor(run.rev_total + 1e-6), 3)))
    else:
        ks = [round(x, 2) for x in np.linspace(run.rev_total / 3, run.rev_total, 3)]
    for k in ks:
        if not 0 < k <= run.rev_total + 1e-3:
            raise Refused(f"revolution {k:g} is outside the breakage phases (0 to {run.rev_total:.3f} revolutions)")
    return ks


def breaks_per_revolution(run, heights, thick, D):
    """Breaks in each whole revolution of the breakage phases (counted by the impeller's turns
    since breakage began), over the whole cell and in each slab (the slabs have the same volume,
    so their counts compare as rates per unit volume)."""
    turns = int(math.floor(run.rev_total + 1e-6))
    k = np.ceil(run.revs(run.ev_t) - 1e-9).astype(int)  # revolution (1, 2, ...) each break falls in
    z = run.ev_xyz[:, 2] - run.floor_z
    count = lambda sel: [int(np.sum(sel & (k == r))) for r in range(1, turns + 1)]
    all_ = count(np.ones_like(z, dtype=bool))
    slabs = [count(np.abs(z - h * D) <= 0.5 * thick) for h in heights]
    return dict(all=all_, slabs=slabs, heights_D=heights, first_share=all_[0] / max(1, len(run.ev_t)) if all_ else None,
                note="revolution r holds the breaks with r - 1 < revolutions since breakage began <= r")


def clean(x):
    """JSON-ready: NaN and infinities as null, numpy scalars as Python numbers, paths as text."""
    if isinstance(x, dict):
        return {str(k): clean(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [clean(v) for v in x]
    if isinstance(x, (bool, np.bool_)):
        return bool(x)
    if isinstance(x, (int, np.integer)):
        return int(x)
    if isinstance(x, (float, np.floating)):
        return float(x) if math.isfinite(x) else None
    if x is None or isinstance(x, str):
        return x
    return str(x)


def fmt_rev(k):
    return f"{k:g}"


def json_safe(a):
    a = np.asarray(a, float)
    return [[None if not np.isfinite(v) else float(v) for v in row] for row in a] if a.ndim == 2 else \
        [None if not np.isfinite(v) else float(v) for v in a]


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--run", required=True, help="needle-dem output folder (dem.h5, snapshots/)")
    ap.add_argument("--out", required=True, help="folder for fig9.svg, fig9.png, fig9.json")
    ap.add_argument("--revolutions", help="revolutions of the breakage phase, comma-separated (default: three spread over it)")
    ap.add_argument("--heights", default="20,4", help="slab centres above the base, in D, upper first (default 20,4)")
    ap.add_argument("--thickness", type=float, default=2.0, help="slab thickness in D (default 2)")
    ap.add_argument("--r-bins", type=int, default=9, help="rings from the shaft to the container (default 9)")
    ap.add_argument("--theta-bins", type=int, default=36, help="sectors (default 36: 10 deg)")
    ap.add_argument("--r-window", type=float, default=5.0, help="radial width of the averaging window, D (default 5; 0: the bin)")
    ap.add_argument("--theta-window", type=float, default=30.0, help="angular width of the averaging window, deg (default 30; 0: the bin)")
    ap.add_argument("--min-count", type=int, default=5, help="fewest particles in a window for a value (default 5)")
    ap.add_argument("--front", type=float, default=30.0, help="the sector in front of a blade of the summaries, deg (default 30)")
    ap.add_argument("--events-window", choices=["snapshot", "revolution"], default="snapshot",
                    help="events of the revolution before the snapshot (default) or of the chosen revolution itself")
    ap.add_argument("--ar-source", choices=["snapshots", "frames"], default="snapshots",
                    help="particle states for the AR maps: snapshots/*.h5 (default) or the VTP frames")
    ap.add_argument("--wall", help="the impeller's wall name (default: the wall with role impeller)")
    ap.add_argument("--dpi", type=int, default=130)
    a = ap.parse_args(argv)
    try:
        return run_maps(a)
    except Refused as e:
        print(f"fig9_maps.py: error: {e}", file=sys.stderr)
        return 2


def run_maps(a):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import matplotlib.patheffects as pe

    run = Run(a.run, a.wall)
    sources = snapshot_list(run) if a.ar_source == "snapshots" else frame_list(run)
    reader = read_snapshot if a.ar_source == "snapshots" else read_frame
    eps = 0.5 * run.dt if run.dt else 1e-9
    usable = [(t, p) for t, p in sources if t >= run.t_break - eps]
    if not usable:
        raise Refused(f"no {a.ar_source} at or after the start of breakage (t = {run.t_break:.4g} s); "
                      f"the {len(sources)} there are at t = {', '.join(f'{t:.4g}' for t, _ in sources)} s")
    revs = choose_revolutions(run, a.revolutions)

    # Selections: per revolution, the particle state nearest to its end and the events' time window.
    sel = []
    for k in revs:
        t_k = run.time_at_rev(k)
        t_s, path = min(usable, key=lambda s: abs(s[0] - t_k))
        k_s = float(run.revs(t_s))
        if a.events_window == "snapshot":
            hi, lo = t_s, run.time_at_rev(max(k_s - 1, 0.0))
        else:
            hi, lo = t_k, run.time_at_rev(max(k - 1, 0.0))
        sel.append(dict(revolution=k, target_time=t_k, source=str(path), source_time=t_s, source_revolution=k_s,
                        events_from=lo, events_to=hi, events_from_rev=float(run.revs(lo)), events_to_rev=float(run.revs(hi))))
        if abs(k_s - k) > 0.25:
            warn(f"revolution {fmt_rev(k)} ends at t = {t_k:.4g} s; the nearest {a.ar_source[:-1]} is at t = {t_s:.4g} s "
                 f"(revolution {k_s:.2f} of the breakage phase)")
    seen = {}
    for s in sel:
        seen.setdefault(s["source"], []).append(fmt_rev(s["revolution"]))
    for src, ks in seen.items():
        if len(ks) > 1:
            warn(f"revolutions {', '.join(ks)} all use {pathlib.Path(src).name}: the run has too few "
                 f"{a.ar_source} in the breakage phase" + (" (--ar-source frames may have more)" if a.ar_source == "snapshots" else ""))

    states = {s["source"]: reader(s["source"]) for s in sel}
    first = states[sel[0]["source"]]
    D = 2 * float(np.median(first[2]))
    r_out = run.r_container if run.r_container else max(float(np.hypot(*(st[0][:, :2] - run.axis_point[:2]).T).max())
                                                         for st in states.values())
    grid = Grid(run.r_shaft, r_out, a.r_bins, a.theta_bins, a.r_window * D, a.theta_window)
    heights = [float(h) for h in a.heights.split(",")]
    thick = a.thickness * D
    tris = run.mesh()
    blades = blade_angles(tris, run.axis_point)
    front = math.radians(a.front)
    front_share = min(1.0, len(blades) * a.front / 360)
    r_wall = r_out - 0.2 * (r_out - run.r_shaft)  # the outer fifth of the radius, for the summaries
    wall_share = (r_out ** 2 - r_wall ** 2) / (r_out ** 2 - run.r_shaft ** 2)

    maps, lines = [], []
    for h in heights:
        zc = run.floor_z + h * D
        z0, z1 = zc - thick / 2, zc + thick / 2
        for s in sel:
            pos, length, radius = states[s["source"]]
            m = (pos[:, 2] >= z0) & (pos[:, 2] < z1)
            r, th = to_blade_frame(run, pos[m], s["source_time"])
            ar = (length / (2 * radius))[m]
            w = grid.windows(r, th)
            n_p = w.sum(-1)
            with np.errstate(invalid="ignore", divide="ignore"):
                mean_ar = np.where(n_p >= a.min_count, (w * ar).sum(-1) / np.maximum(n_p, 1), np.nan)
            sense = float(np.sign(run.angle(s["source_time"]) - run.angle(s["source_time"] - 1e-3))) or 1.0
            lid = run.lid_height(s["events_from"], s["source_time"])
            # events
            te = run.ev_t
            after = (te >= s["events_from"]) if s["events_from"] <= run.t_break + eps else (te > s["events_from"])
            me = after & (te <= s["events_to"]) & (run.ev_xyz[:, 2] >= z0) & (run.ev_xyz[:, 2] < z1)
            re, the = to_blade_frame(run, run.ev_xyz[me], te[me])
            we = grid.windows(re, the)
            n_e = we.sum(-1)
            dur = s["events_to"] - s["events_from"]
            vol = grid.area[None, :] * thick
            with np.errstate(invalid="ignore", divide="ignore"):
                rate = np.where((n_p >= a.min_count) | (n_e > 0), n_e / (vol * dur), np.nan) if dur > 0 else np.full(n_e.shape, np.nan)
            slab = dict(height_D=h, centre_z_m=zc, z_min_m=z0, z_max_m=z1, thickness_m=thick)
            common = dict(slab=slab, revolution=s["revolution"], r_edges_m=grid.r_edges.tolist(),
                          theta_edges_deg=np.degrees(grid.t_edges).tolist(), value_layout="[theta_bin][r_bin]",
                          window=dict(r_width_m=2 * grid.hr, theta_width_deg=math.degrees(2 * grid.ht),
                                      note="each cell averages over a window centred on it; windows overlap"),
                          lid_z_m=lid, particles_in_slab=int(m.sum()))
            # summaries
            fr_p, wl_p = in_front(th, blades, sense, front), r >= r_wall
            fr_e, wl_e = in_front(the, blades, sense, front), re >= r_wall
            tag = f"z = {zc * 1e3:.1f} mm ({h:g} D) +- {thick / 2 * 1e3:.1f} mm, rev {fmt_rev(s['revolution'])}"
            above = lid is not None and z0 >= lid
            if m.sum() == 0:
                why = f" (slab above the lid at z = {lid * 1e3:.1f} mm)" if above else ""
                ar_sum = dict(particles=0)
                lines.append(f"mean AR  {tag} [t = {s['source_time']:.3f} s]: no particles in the slab{why}")
            else:
                mean_in = lambda msk: float(ar[msk].mean()) if msk.any() else float("nan")
                ar_sum = dict(particles=int(m.sum()), mean_ar=float(ar.mean()), mean_ar_front=mean_in(fr_p),
                              mean_ar_not_front=mean_in(~fr_p), mean_ar_wall=mean_in(wl_p), mean_ar_inner=mean_in(~wl_p),
                              particles_front=int(fr_p.sum()), particles_wall=int(wl_p.sum()))
                lines.append(f"mean AR  {tag} [t = {s['source_time']:.3f} s, {m.sum()} particles]: {ar.mean():.2f}; "
                             f"{ar_sum['mean_ar_front']:.2f} within {a.front:g} deg in front of a blade ({fr_p.sum()}) vs "
                             f"{ar_sum['mean_ar_not_front']:.2f} elsewhere; {ar_sum['mean_ar_wall']:.2f} at r >= {r_wall * 1e3:.0f} mm "
                             f"vs {ar_sum['mean_ar_inner']:.2f} inside")
            ne = int(me.sum())
            slab_vol = math.pi * (r_out ** 2 - run.r_shaft ** 2) * thick
            ev_sum = dict(events=ne, duration_s=dur, rate_per_s_m3=ne / (dur * slab_vol) if dur > 0 else None,
                          front_fraction=float(fr_e.mean()) if ne else None, front_fraction_uniform=front_share,
                          wall_fraction=float(wl_e.mean()) if ne else None, wall_fraction_uniform=wall_share,
                          r_wall_m=r_wall)
            head = (f"events   {tag} [t = {s['events_from']:.3f}-{s['events_to']:.3f} s, "
                    f"rev {s['events_from_rev']:.2f}-{s['events_to_rev']:.2f}]: {ne} events")
            if ne:
                p = front_share
                zscore = (fr_e.sum() - ne * p) / math.sqrt(ne * p * (1 - p)) if 0 < p < 1 else float("nan")
                ev_sum["front_z_score"] = zscore
                lines.append(f"{head}, {ev_sum['rate_per_s_m3']:.3g} /(s m^3) over the slab; {fr_e.mean():.0%} within "
                             f"{a.front:g} deg in front of a blade (uniform {p:.0%}, binomial z = {zscore:+.1f}); "
                             f"{wl_e.mean():.0%} at r >= {r_wall * 1e3:.0f} mm (uniform {wall_share:.0%})")
            else:
                why = f" (slab above the lid at z = {lid * 1e3:.1f} mm)" if above else ""
                lines.append(f"{head}{why}")
            maps.append(dict(quantity="mean_aspect_ratio", units="1", source=s["source"], time_s=s["source_time"],
                             values=json_safe(mean_ar), counts=n_p.tolist(), summary=ar_sum, **common))
            maps.append(dict(quantity="breakage_events_per_time_per_volume", units="1/(s m^3)", values=json_safe(rate),
                             counts=n_e.tolist(), particle_counts=n_p.tolist(), window_volume_m3_per_ring=(grid.area * thick).tolist(),
                             time_from_s=s["events_from"], time_to_s=s["events_to"], duration_s=dur, summary=ev_sum, **common))

    for h in heights:
        here = [mp for mp in maps if mp["slab"]["height_D"] == h and mp["quantity"] == "mean_aspect_ratio"]
        lids = [mp["lid_z_m"] for mp in here if mp["lid_z_m"] is not None]
        if all(mp["particles_in_slab"] == 0 for mp in here) and lids and here[0]["slab"]["z_min_m"] >= min(lids):
            warn(f"the slab at {h:g} D (z = {here[0]['slab']['z_min_m'] * 1e3:.1f}-{here[0]['slab']['z_max_m'] * 1e3:.1f} mm) "
                 f"lies above the lid (z = {min(lids) * 1e3:.1f}-{max(lids) * 1e3:.1f} mm, "
                 f"{(min(lids) - run.floor_z) / D:.1f}-{(max(lids) - run.floor_z) / D:.1f} D): its maps are blank; "
                 "choose lower --heights for this bed")

    # ------------------------------------------------------------------ figure
    ncol, nh = len(sel), len(heights)
    ar_maps = [mp for mp in maps if mp["quantity"] == "mean_aspect_ratio"]
    ev_maps = [mp for mp in maps if mp["quantity"] != "mean_aspect_ratio"]
    ar_vals = np.array([v for mp in ar_maps for row in mp["values"] for v in row if v is not None])
    ev_vals = np.array([v for mp in ev_maps for row in mp["values"] for v in row if v is not None])
    ar0 = float(np.median(first[1] / (2 * first[2])))
    ar_lo = math.floor(ar_vals.min() + 1e-6) if ar_vals.size else 1.0
    ar_hi = max(math.ceil(ar_vals.max() - 1e-6) if ar_vals.size else ar0, ar_lo + 1)
    ev_hi = float(ev_vals.max()) if ev_vals.size and ev_vals.max() > 0 else 1.0
    ev_exp = int(math.floor(math.log10(ev_hi))) if ev_hi > 0 else 0
    ev_scale = 10.0 ** ev_exp

    fig, axes = plt.subplots(2 * nh, ncol, figsize=(3.6 * ncol + 1.6, 3.7 * 2 * nh + 1.2),
                             subplot_kw=dict(projection="polar"), squeeze=False, layout="constrained")
    T, R = np.meshgrid(grid.t_edges, grid.r_edges * 1e3, indexing="ij")
    mesh_ar = mesh_ev = None
    for qi, (qmaps, cmap, vmin, vmax, scale) in enumerate([(ar_maps, "viridis", ar_lo, ar_hi, 1.0),
                                                          (ev_maps, "magma_r", 0.0, ev_hi / ev_scale, ev_scale)]):
        for hi_, h in enumerate(heights):
            for ci, s in enumerate(sel):
                mp = qmaps[hi_ * ncol + ci]
                ax = axes[qi * nh + hi_, ci]
                vals = np.array([[np.nan if v is None else v for v in row] for row in mp["values"]]) / scale
                cm = plt.get_cmap(cmap).copy()
                cm.set_bad((0, 0, 0, 0))  # blank cells show the grey background: no data
                ax.set_facecolor("0.8")
                ax.grid(False)
                pm = ax.pcolormesh(T, R, np.ma.masked_invalid(vals), cmap=cm, vmin=vmin, vmax=vmax, shading="flat")
                if qi == 0:
                    mesh_ar = pm
                else:
                    mesh_ev = pm
                ax.set_ylim(0, r_out * 1e3)
                ax.set_rorigin(0)
                ax.set_rlabel_position(100)
                ax.tick_params(labelsize=7)
                ax.set_yticks([t for t in ax.get_yticks() if 0 < t < r_out * 1e3 * 0.999])
                yt = ax.get_yticks()
                ax.set_yticklabels([f"{t:g}" + (" mm" if i == len(yt) - 1 else "") for i, t in enumerate(yt)], fontsize=6, color="0.2")
                ax.grid(color="0.6", lw=0.4, alpha=0.6)
                z0, z1 = mp["slab"]["z_min_m"], mp["slab"]["z_max_m"]
                sense = float(np.sign(run.angle(s["source_time"]) - run.angle(s["source_time"] - 1e-3))) or 1.0
                if tris is not None:
                    ss = np.linspace(0, 1, 30)
                    for tri in tris:
                        inside = tri[:, 2].max() >= z0 and tri[:, 2].min() <= z1
                        for i in range(3):
                            p = tri[i, None, :2] * (1 - ss[:, None]) + tri[(i + 1) % 3, None, :2] * ss[:, None] - run.axis_point[:2]
                            th_, r_ = np.arctan2(p[:, 1], p[:, 0]) % TWO_PI, np.hypot(p[:, 0], p[:, 1]) * 1e3
                            if inside:
                                ax.plot(th_, r_, color="deepskyblue", lw=3.0, solid_capstyle="butt",
                                        path_effects=[pe.Stroke(linewidth=4.6, foreground="black"), pe.Normal()])
                            else:
                                ax.plot(th_, r_, color="0.15", lw=1.5, ls=(0, (4, 3)))
                for b in blades:
                    ax.plot([b + sense * front] * 2, [run.r_shaft * 1e3, r_out * 1e3], color="0.85", lw=0.8, ls=":")
                    ax.annotate("", xy=(b + sense * math.radians(25), r_out * 1e3 * 0.9),
                                xytext=(b + sense * math.radians(5), r_out * 1e3 * 0.9),
                                arrowprops=dict(arrowstyle="->", color="deepskyblue", lw=1.4,
                                                connectionstyle=f"arc3,rad={0.15 * sense}"))
                same = [fmt_rev(o["revolution"]) for o in sel[:ci] if o["source"] == s["source"]]
                same = f"; same as rev {same[0]}" if same else ""
                if qi == 0:
                    sub = (f"rev {fmt_rev(s['revolution'])}: {a.ar_source[:-1]} t = {s['source_time']:.2f} s\n"
                           f"(rev {s['source_revolution']:.2f} of breakage{same})")
                else:
                    sub = (f"rev {fmt_rev(s['revolution'])}: events t = {s['events_from']:.2f}-{s['events_to']:.2f} s\n"
                           f"(rev {s['events_from_rev']:.2f}-{s['events_to_rev']:.2f}; {mp['summary']['events']} events{same})")
                ax.set_title(sub, fontsize=8, pad=10)
                if np.all(~np.isfinite(vals)):
                    lid = mp["lid_z_m"]
                    msg = "no particles in this slab"
                    if lid is not None and z0 >= lid:
                        msg += f"\n(above the lid, z = {lid * 1e3:.1f} mm)"
                    ax.text(0.5, 0.5, msg, transform=ax.transAxes, ha="center", va="center", fontsize=8,
                            bbox=dict(fc="white", ec="0.5", alpha=0.9))
                if ci == 0:
                    qn = "(b) mean aspect ratio" if qi == 0 else "(c) breakage events"
                    ax.text(-0.32, 0.5, f"{qn}\n{'upper' if hi_ == 0 and nh == 2 else 'lower' if nh == 2 else 'slab'}: "
                            f"z = {mp['slab']['centre_z_m'] * 1e3:.0f} mm = {h:g} D\n(slab {thick * 1e3:.0f} mm = {a.thickness:g} D thick)",
                            transform=ax.transAxes, rotation=90, ha="center", va="center", fontsize=9)
    cb = fig.colorbar(mesh_ar, ax=axes[:nh, :].ravel().tolist(), shrink=0.7, pad=0.02)
    cb.set_label("local mean aspect ratio AR = L/D (dimensionless)")
    cb2 = fig.colorbar(mesh_ev, ax=axes[nh:, :].ravel().tolist(), shrink=0.7, pad=0.02)
    cb2.set_label(f"breakage events per s per m$^3$ (x 10$^{{{ev_exp}}}$)")
    rot = "anticlockwise" if np.sign(run.omega[run.breakage].mean() * run.sense) > 0 else "clockwise"
    rpm = ", ".join(sorted({f"{abs(o) * 60 / TWO_PI:g} rpm" for o, b in zip(run.omega, run.breakage) if b}))
    fig.suptitle(
        f"Fig. 9 maps in the blade frame (r in mm, theta_blade in deg, seen from above) - {run.folder}\n"
        f"D = {D * 1e3:g} mm; impeller {rpm}, {rot} (arrows); blades: blue, solid where they reach into the slab, "
        f"dashed below/above it; dotted: {a.front:g} deg in front\n"
        f"windows {math.degrees(2 * grid.ht):.0f} deg x {2 * grid.hr * 1e3:.0f} mm (overlapping), cells of fewer than "
        f"{a.min_count} particles grey (no data); breakage began at t = {run.t_break:.3f} s", fontsize=9)
    out = pathlib.Path(a.out)
    out.mkdir(parents=True, exist_ok=True)
    fig.savefig(out / "fig9.svg")
    fig.savefig(out / "fig9.png", dpi=a.dpi)
    plt.close(fig)

    per_rev = breaks_per_revolution(run, heights, thick, D)
    lines.append("breaks per revolution of the breakage phase: " + ", ".join(str(n) for n in per_rev["all"])
                 + f"; the first {100 * per_rev['first_share']:.0f} % of all")
    for h, counts in zip(heights, per_rev["slabs"]):
        lines.append(f"breaks per revolution in the slab at {h:g} D: " + ", ".join(str(n) for n in counts))
    doc = dict(
        breaks_per_revolution=per_rev,
        figure="needle-breakage-dem-pbm-2019 Fig. 9 (b) mean AR, (c) breakage events per s per m^3, blade frame",
        created_utc=datetime.datetime.now(datetime.timezone.utc).strftime("%Y-%m-%dT%H:%M:%SZ"),
        command_line=" ".join(sys.argv), run=str(run.folder), parameters=vars(a),
        geometry=dict(D_m=D, floor_z_m=run.floor_z, r_shaft_m=run.r_shaft, r_container_m=r_out,
                      axis_point_m=run.axis_point.tolist(), impeller_wall=run.wall,
                      mesh=str(run.mesh_path) if run.mesh_path else None,
                      blade_angles_deg=[math.degrees(b) for b in blades], rotation=rot),
        kinematics=dict(note="lab angle (anticlockwise about +z) = sense x sum over phases of omega x time in the phase; "
                             "theta_blade = atan2(y - y_axis, x - x_axis) - angle(t)",
                        sense=run.sense, phases=[dict(name=n, start_time_s=float(s_), end_time_s=float(e_), omega_rad_s=float(o),
                                                      breakage=b) for n, s_, e_, o, b in
                                                 zip(run.phase_names, run.ps, run.pe, run.omega, run.breakage)],
                        breakage_start_s=run.t_break, breakage_end_s=run.t_break_end, breakage_revolutions=run.rev_total,
                        impeller_angle_at_breakage_start_deg=math.degrees(float(run.angle(run.t_break)))),
        selections=sel, maps=maps, summary_lines=lines)
    (out / "fig9.json").write_text(json.dumps(clean(doc), indent=1, allow_nan=False))
    for ln in lines:
        print(ln)
    print(f"wrote {out / 'fig9.svg'}, {out / 'fig9.png'}, {out / 'fig9.json'}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
