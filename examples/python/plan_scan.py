#!/usr/bin/env python3
"""Read a scan, plan it, simulate the film, write a RAPID program and a picture of the film with
the passes over it: spraypath from Python, end to end (docs/python.md).

    PYTHONPATH=build/dev/python python3 examples/python/plan_scan.py samples/door_scan.ply out/
"""

import argparse
import pathlib

import matplotlib

matplotlib.use("Agg")  # files, no window
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

import spraypath  # noqa: E402


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("scan", help="point cloud or mesh (PLY, PCD, XYZ, OBJ, STL)")
    ap.add_argument("out", help="folder for door.toolpath.json, door.mod and film.png")
    ap.add_argument("--units", default="mm", choices=["mm", "m"], help="units of the scan")
    ap.add_argument("--robot", help="robot model (robots/*.json): reach, cycle time, configurations")
    a = ap.parse_args()
    out = pathlib.Path(a.out)
    out.mkdir(parents=True, exist_ok=True)

    cloud = spraypath.read(a.scan, units=a.units)
    plan = spraypath.plan(cloud, robot=a.robot, background="auto", simulate=True)
    for d in plan.diagnostics:
        print(f"{d.code}: {d.message}")
    if plan.verdict != "ok":
        raise SystemExit(f"no program: {plan.verdict_message}")
    plan.save(out / "door.toolpath.json")
    for name, text in spraypath.export(plan, "rapid", robot=a.robot, name="door").items():
        (out / name).write_text(text)

    film = plan.coating["surface"]
    print(f"{len(plan.passes)} passes; film mean {film['mean_um']:.1f} µm, CV {100 * film['cv']:.1f} %, "
          f"{100 * film['within_10pct']:.1f} % within ±10 % of the mean")

    points, thickness = plan.planned_points, plan.thickness_um
    fig, ax = plt.subplots(figsize=(8, 7))
    shown = ax.scatter(points[:, 0], points[:, 1], c=thickness, s=0.3, cmap="viridis",
                       vmin=np.percentile(thickness, 1), vmax=np.percentile(thickness, 99))
    for p in plan.passes:
        on = p.positions[p.spray]
        ax.plot(on[:, 0], on[:, 1], "-", color="red" if p.kind == "edge" else "white", lw=0.8)
    fig.colorbar(shown, ax=ax, label="film, µm")
    ax.set_aspect("equal")
    ax.set_xlabel("x, mm")
    ax.set_ylabel("y, mm")
    ax.set_title(f"{pathlib.Path(a.scan).name}: {len(plan.passes)} passes over the simulated film")
    fig.savefig(out / "film.png", dpi=120, bbox_inches="tight")
    print(f"wrote {out / 'door.toolpath.json'}, {out / 'door.mod'}, {out / 'film.png'}")


if __name__ == "__main__":
    main()
