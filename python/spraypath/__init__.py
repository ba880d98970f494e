"""spraypath: spray-painting robot paths from 3D scans of unknown workpieces.

Clouds go in and come out as numpy arrays; the planner, the tool-path document and the robot
programs are the library's own, so a plan made here is the one ``spraypath plan`` makes (the same
``spraypath.toolpath/1`` JSON). See docs/python.md.

    >>> import spraypath
    >>> cloud = spraypath.read("samples/door_scan.ply")
    >>> plan = spraypath.plan(cloud, standoff_mm=120)
    >>> files = spraypath.export(plan, "rapid")
"""

from __future__ import annotations

import json as _json
from typing import Any, Dict, List, NamedTuple, Optional, Sequence, Tuple

import numpy as _np

from . import _spraypath as _native
from ._spraypath import Error, InputError, OutputError, UnsafeError, UsageError

__all__ = [
    "Error", "UsageError", "InputError", "OutputError", "UnsafeError",
    "PointCloud", "Pass", "Diagnostic", "Plan",
    "Film", "Robot", "Truth", "read", "plan", "load_plan", "simulate", "export", "options", "synth", "part_names",
]


class PointCloud:
    """A point cloud in millimetres: points (N, 3), optional unit normals (N, 3) and triangles
    (F, 3) of vertex indices (a mesh, whose faces the planner samples).

    Any (N, 3) float32 or float64 array goes in, C or Fortran order (read in one copy); wrong
    shapes, NaN or infinite values raise ``ValueError``. ``.points``, ``.normals`` (float32) and
    ``.faces`` (uint32) are read-only views of the cloud's own storage (spraypath keeps points as
    float32, as its readers do).
    """

    def __init__(self, points: Any, normals: Any = None, faces: Any = None) -> None:
        arr = _np.asarray(points)
        if arr.ndim == 2 and arr.shape[0] == 0:  # an empty (0, 3) list comes in as float64
            arr = arr.astype(_np.float64)
        self._cloud = _native.Cloud(
            arr,
            None if normals is None else _np.asarray(normals),
            None if faces is None else _np.asarray(faces),
        )

    @classmethod
    def _wrap(cls, native: Any) -> "PointCloud":
        c = cls.__new__(cls)
        c._cloud = native
        return c

    def __len__(self) -> int:
        return len(self._cloud)

    def __repr__(self) -> str:
        what = f"{len(self)} points" + (", normals" if self.normals is not None else "")
        what += f", {len(self.faces)} faces" if self.faces is not None else ""
        return f"PointCloud({what}{', from ' + self.file if self.file else ''})"

    @property
    def points(self) -> _np.ndarray:
        """(N, 3) float32, mm (read-only)."""
        return self._cloud.points

    @property
    def normals(self) -> Optional[_np.ndarray]:
        """(N, 3) float32 unit normals, or None (read-only)."""
        return self._cloud.normals

    @property
    def faces(self) -> Optional[_np.ndarray]:
        """(F, 3) uint32 vertex indices, or None (read-only)."""
        return self._cloud.faces

    @property
    def file(self) -> str:
        """The file it was read from ("" for arrays): the tool path's ``source.file``."""
        return self._cloud.file

    @classmethod
    def from_open3d(cls, pcd: Any) -> "PointCloud":
        """From an ``open3d.geometry.PointCloud`` (points and normals) or ``TriangleMesh``
        (vertices, vertex normals and triangles), in mm."""
        _open3d()
        if hasattr(pcd, "triangles"):
            normals = _np.asarray(pcd.vertex_normals) if pcd.has_vertex_normals() else None
            return cls(_np.asarray(pcd.vertices), normals, _np.asarray(pcd.triangles))
        return cls(_np.asarray(pcd.points), _np.asarray(pcd.normals) if pcd.has_normals() else None)

    def to_open3d(self) -> Any:
        """An ``open3d.geometry.PointCloud`` of the points and normals, or a ``TriangleMesh``
        where the cloud has faces."""
        o3d = _open3d()
        if self.faces is not None:
            mesh = o3d.geometry.TriangleMesh(
                o3d.utility.Vector3dVector(self.points.astype(_np.float64)),
                o3d.utility.Vector3iVector(self.faces.astype(_np.int32)))
            return mesh
        pcd = o3d.geometry.PointCloud(o3d.utility.Vector3dVector(self.points.astype(_np.float64)))
        if self.normals is not None:
            pcd.normals = o3d.utility.Vector3dVector(self.normals.astype(_np.float64))
        return pcd


def _open3d() -> Any:
    try:
        import open3d  # noqa: PLC0415 (optional: only these two methods need it)
    except ImportError as e:
        raise ImportError(
            "PointCloud.from_open3d / to_open3d need Open3D, which is not installed "
            "(Debian: apt install python3-open3d); everything else works without it") from e
    return open3d


class Pass(NamedTuple):
    """One pass of the tool path: M waypoints, arrays in the base frame (mm, mm/s)."""

    kind: str                   #: "surface" or "edge"
    part: int                   #: 1-based part number
    region: int                 #: 0 the part's top, else its wall region
    closed: bool                #: an edge pass round a closed contour
    hole: bool                  #: an edge pass round a hole
    via_home: bool              #: the move into it goes by the home pose
    positions: _np.ndarray      #: (M, 3) gun tip
    orientations: _np.ndarray   #: (M, 4) quaternion w, x, y, z (z axis: the spray direction)
    surface_points: _np.ndarray  #: (M, 3) where the spray axis meets the surface
    normals: _np.ndarray        #: (M, 3) surface normal there
    spray: _np.ndarray          #: (M,) bool, gun on towards the next waypoint
    speeds: _np.ndarray         #: (M,) mm/s (0: the plan's gun speed)


class Diagnostic(NamedTuple):
    """A warning or finding, as the tool path's ``diagnostics`` holds it (docs/diagnostics.md)."""

    code: str
    message: str
    figures: Dict[str, Optional[float]]
    part: int  #: 1-based part, 0 the whole scan


def _diagnostics(items: List[dict]) -> List[Diagnostic]:
    return [Diagnostic(d["code"], d.get("message", ""), d.get("figures", {}), d.get("part", 0)) for d in items]


class Plan:
    """A tool path: made by :func:`plan` or read by :func:`load_plan`.

    ``.passes``, ``.stages``, ``.diagnostics``, ``.verdict`` (``"ok"`` where it may be run),
    ``.safe``, ``.coating`` and ``.robot`` (the document's blocks, or None), ``.to_json()`` (the
    ``spraypath.toolpath/1`` text ``spraypath plan`` writes) and ``.save(path)``.
    """

    def __init__(self, handle: Any) -> None:
        self._handle = handle
        self._document: Optional[dict] = None
        self._passes: Optional[List[Pass]] = None

    @property
    def document(self) -> dict:
        """The tool-path document as a dict (``json.loads(plan.to_json())``)."""
        if self._document is None:
            self._document = _json.loads(self._handle.json)
        return self._document

    @property
    def passes(self) -> List[Pass]:
        if self._passes is None:
            self._passes = [Pass(**p) for p in self._handle.passes]
        return self._passes

    @property
    def stages(self) -> List[dict]:
        """The stage table: dicts with name, ms, in, out, note."""
        return [{k: s.get(k) for k in ("name", "ms", "in", "out", "note")} for s in self.document.get("stages", [])]

    @property
    def diagnostics(self) -> List[Diagnostic]:
        return _diagnostics(self.document.get("diagnostics", []))

    @property
    def verdict(self) -> str:
        """``ok``, or why it may not be run (``unsafe``, ``unreachable``, ...); see verdict_message."""
        return self.document.get("verdict", {}).get("status", "ok")

    @property
    def verdict_message(self) -> str:
        return self.document.get("verdict", {}).get("message", "")

    @property
    def safe(self) -> bool:
        return bool(self.document.get("safe", True))

    @property
    def coating(self) -> Optional[dict]:
        """The simulated film's figures (with ``simulate=True``), or None."""
        return self.document.get("coating")

    @property
    def robot(self) -> Optional[dict]:
        """Reach, cycle time and checked joint values (with ``robot=``), or None."""
        return self.document.get("robot")

    @property
    def thickness_um(self) -> Optional[_np.ndarray]:
        """With ``simulate=True``: the film per point of :attr:`planned_points`, µm."""
        return self._handle.thickness_um

    @property
    def planned_points(self) -> Optional[_np.ndarray]:
        """The points the plan planned on (after its preprocessing), (N, 3) float32 mm."""
        return self._handle.planned_points

    def to_json(self) -> str:
        return self._handle.json

    def save(self, path: str) -> None:
        with open(path, "w", encoding="utf-8") as f:
            f.write(self._handle.json)

    def __repr__(self) -> str:
        return f"Plan({len(self.passes)} passes, verdict {self.verdict})"


def read(path: str, units: str = "mm") -> PointCloud:
    """Reads a cloud or mesh file (PLY, PCD, XYZ/CSV/PTS, OBJ, STL; formats as ``spraypath info``
    lists), its coordinates in ``units`` ("mm" or "m"), converted to mm."""
    return PointCloud._wrap(_native.read(str(path), units))


def _option_value(v: Any) -> Any:
    if isinstance(v, _np.generic):
        return v.item()
    if isinstance(v, _np.ndarray):
        return v.tolist()
    raise TypeError(f"an option value must be a number, string, bool, list or dict, got {type(v).__name__}")


def plan(cloud: PointCloud, *, robot: Optional[str] = None, threads: int = 0, **options: Any) -> Plan:
    """Plans the tool path for ``cloud`` (mm, base frame), as ``spraypath plan`` does.

    ``robot``: a robot model file (robots/*.json) to check reach and time the program on;
    ``threads``: 0 for all cores. Every other keyword is a planner option, named and checked as
    in a configuration file (the same ranges and messages; a wrong one raises UsageError).
    The GIL is released while it plans. The options:

"""
    if not isinstance(cloud, PointCloud):
        raise TypeError(f"plan() takes a spraypath.PointCloud, got {type(cloud).__name__}")
    text = _json.dumps(options, default=_option_value)
    return Plan(_native.plan(cloud._cloud, text, "" if robot is None else str(robot), int(threads)))


def load_plan(path: str) -> Plan:
    """Reads a ``spraypath.toolpath/1`` file (as ``spraypath plan`` or :meth:`Plan.save` wrote it)."""
    return Plan(_native.load_plan(str(path)))


class Film(NamedTuple):
    """The film a tool path lays on a scan (:func:`simulate`)."""

    points: _np.ndarray        #: (N, 3) float32 mm: the scan as the plan saw it (or as given)
    thickness_um: _np.ndarray  #: (N,) float32, µm
    figures: dict              #: as the tool path's ``coating`` block: ``surface``, ``interior``, ``volumes``, ...
    diagnostics: List[Diagnostic]


def simulate(cloud: PointCloud, plan: Plan, **options: Any) -> Film:
    """The film ``plan``'s tool path lays on ``cloud``, as ``spraypath simulate SCAN TOOLPATH`` gives
    it: on the scan as the plan saw it (its preprocessing, isolated points, debris and hidden
    surface left out), so its figures are those of ``plan(..., simulate=True)``.

    Keywords: the spray model's options (``spray_*``, ``deposition_rate_ml_min``, as in
    :func:`options`); ``gun_speed_mm_s`` (everywhere, every waypoint's own speed ignored),
    ``standoff_mm``, ``target_thickness_um`` (the reference of the shares), ``step_mm``,
    ``depth_mm``, ``interior_distance_mm``, ``wall_angle_deg``, ``occlusion`` (bool) and
    ``as_planned`` (False: on the cloud as it is). The GIL is released while it simulates."""
    spray = {k: v for k, v in options.items() if k.startswith("spray_") or k == "deposition_rate_ml_min"}
    rest = {k: v for k, v in options.items() if k not in spray}
    r = _native.simulate(cloud._cloud, plan._handle, _json.dumps(spray, default=_option_value), rest)
    return Film(r["points"], r["thickness_um"], _json.loads(r["figures"]), _diagnostics(_json.loads(r["diagnostics"])))


def export(plan: Plan, format: str, robot: Optional[str] = None, **options: Any) -> Dict[str, str]:
    """The robot program for ``plan``: {file name: text}, main file first, as ``spraypath plan
    --format FORMAT --program ...`` writes it.

    ``format``: rapid, krl, urscript, fanuc-ls, poses-yaml or csv. ``robot``: a robot model file;
    with the robot the plan was checked on, the program carries exactly the joint values checked.
    Keywords: ``name`` (program name), ``work_frame`` and ``tool_frame`` (X, Y, Z, RX, RY, RZ in mm
    and degrees; not with a robot), ``gun_output``, ``max_targets``. The moves (approach, travel,
    home) are the plan's own, the ones its clearance check passed. A plan that may not be run
    raises UnsafeError."""
    files = _native.export(plan._handle, format, "" if robot is None else str(robot), options)
    return dict(files)


class Robot:
    """A robot model (robots/*.json, schema spraypath.robot/1): the arm that runs the program.

    Joint values are radians, poses (4, 4) arrays in mm: ``fk(q)`` is the gun's TCP in
    spraypath's base frame (x across the belt, y along it, z up), ``ik(pose)`` every solution
    for it within the joint limits."""

    def __init__(self, native: Any) -> None:
        self._robot = native

    @classmethod
    def load(cls, path: str) -> "Robot":
        return cls(_native.RobotModel.load(str(path)))

    @property
    def name(self) -> str:
        return self._robot.name

    @property
    def fingerprint(self) -> str:
        """The identity the tool path's ``robot`` block carries (docs/robots.md)."""
        return self._robot.fingerprint

    @property
    def base(self) -> _np.ndarray:
        """The arm's base frame in spraypath's base frame, (4, 4) mm."""
        return self._robot.base

    @property
    def tool(self) -> _np.ndarray:
        """The gun's TCP (z: the spray direction) in the flange frame, (4, 4) mm."""
        return self._robot.tool

    @property
    def joint_limits(self) -> _np.ndarray:
        """(6, 2): each joint's least and most value, radians."""
        return self._robot.joint_limits

    def fk(self, q: Any) -> _np.ndarray:
        """The TCP pose at joint values ``q`` (6 radians), (4, 4) in spraypath's base frame."""
        return self._robot.fk(_np.asarray(q, dtype=_np.float64))

    def ik(self, pose: Any) -> Tuple[_np.ndarray, _np.ndarray]:
        """Every solution for the TCP pose ``pose`` ((4, 4), spraypath's base frame) within the
        joint limits: joint values (K, 6) radians and each one's configuration (K,) (the one the
        tool path's ``robot.program.configuration`` names); K = 0 where it is out of reach."""
        return self._robot.ik(_np.asarray(pose, dtype=_np.float64))

    def within_limits(self, q: Any) -> bool:
        return self._robot.within_limits(_np.asarray(q, dtype=_np.float64))

    def place(self, plans: Sequence["Plan"] = (), envelope: Optional[Tuple[float, float, float]] = None,
              envelope_y: float = 0, side: str = "both", across: Tuple[float, float] = (400, 2000),
              heights: Sequence[float] = (0, 250, 500), step: float = 100, standoff: float = 110) -> dict:
        """Where to stand this robot beside the belt (``spraypath robot place``, docs/robots.md):
        the base, facing the belt, from which it runs every pass of ``plans`` and of the part
        ``envelope`` (L, W, H mm: a top raster over that box from ``envelope_y`` along the belt,
        the gun ``standoff`` mm above it)
        with the most margin to its joint limits and wrist singularity. Returns ``base`` ((4, 4)
        mm), ``joint_margin_deg``, ``wrist_deg``, ``margin_deg``, ``candidates`` and ``reaching``;
        raises :class:`UnsafeError` where no placement serves."""
        sides = {"left": -1, "right": 1, "both": 0}
        if side not in sides:
            raise ValueError(f"side must be left, right or both, got {side!r}")
        return self._robot.place([p._handle for p in plans], list(envelope or ()), float(envelope_y), sides[side],
                                 [float(a) for a in across], [float(h) for h in heights], float(step), float(standoff))

    def __repr__(self) -> str:
        return f"Robot({self.name!r}, {self.fingerprint})"


class Truth(NamedTuple):
    """What :func:`synth` knows of the part it scanned."""

    part: str
    size_mm: Tuple[float, float]  #: length and width of its footprint
    thickness_mm: float           #: its height
    part_to_base: _np.ndarray     #: (4, 4): the part's own frame on the belt
    labels: _np.ndarray           #: (N,) uint8 per point of the cloud: 0 part, 1 belt, 2 outlier
    rims: List[_np.ndarray]       #: its top's true rims, each (K, 3) mm, closed
    counts: dict                  #: points, part, belt, outlier, dropped
    mesh: PointCloud              #: the part's surface as a mesh, in the base frame


def part_names() -> List[str]:
    """The built-in synthetic parts (door, holes, box, tray, ...)."""
    return list(_native.part_names())


def synth(part: str, *, yaw_deg: float = 0, offset_mm: Optional[Tuple[float, float]] = None, pitch_mm: float = 1,
          sensor_height_mm: float = 600, noise_mm: float = 0, outliers: float = 0, range_outliers: float = 0,
          dropouts: float = 0, background: bool = False, margin_mm: float = 30, seed: int = 1,
          rig: str = "top") -> Tuple[PointCloud, Truth]:
    """A built-in part (:func:`part_names`) scanned as ``spraypath synth`` scans it, with its
    ground truth: the same flags by their names (``outliers``: the realistic ones round the part,
    ``range_outliers``: samples displaced in range; ``pitch_mm`` across and along the belt;
    ``rig``: "top", "top+sides" or a rig file)."""
    o = _native.ScannerOptions()
    o.yaw_deg, o.offset_mm, o.sensor_height_mm, o.noise_mm = yaw_deg, offset_mm, sensor_height_mm, noise_mm
    o.x_pitch_mm = o.frame_pitch_mm = pitch_mm
    o.outliers, o.range_outliers, o.dropouts, o.background = outliers, range_outliers, dropouts, background
    o.margin_mm, o.seed = margin_mm, seed
    o.validate()
    cloud, t = _native.synth(part, o, str(rig))
    truth = Truth(t["part"], tuple(t["size_mm"]), t["thickness_mm"], t["part_to_base"], t["labels"], list(t["rims"]),
                  dict(t["counts"]), PointCloud._wrap(t["mesh"]))
    return PointCloud._wrap(cloud), truth


def options() -> List[dict]:
    """The planner options: dicts with name, default, range, help, flag (the command line's, ""
    where a configuration key only) and switch."""
    return _native.options()


def _option_help() -> str:
    lines = []
    for o in _native.options():
        rng = f"; {o['range']}" if o["range"] not in ("", "finite") else ""
        lines.append(f"    {o['name']} = {_json.dumps(o['default'])}\n        {o['help']}{rng}")
    return "\n".join(lines) + "\n"


plan.__doc__ = (plan.__doc__ or "") + _option_help()
