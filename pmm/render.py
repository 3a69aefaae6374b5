"""Pictures of a run: ``python -m pmm.render OUTDIR`` writes PNGs into OUTDIR/images/.

- ``final.png``: the last state, deformed (the displacement scaled up to be seen), coloured
  by von Mises stress, with the crack faces coloured by contact state (open, stick, slip);
- ``evolution.png``: a strip of states from the first to the last (like Lin & Ku's figure 2),
  every frame with the same displacement scale and the same view (the bounds of every frame,
  deformed), so that what moves moves against what stands still; each frame says its step or
  time and the scale;
- ``crack_path.png``: the crack path, each event's start coloured by its tip's sigma_theta_max.

Needs the ``draw`` extra (pyvista); it renders off screen and is imported only here.
"""

from __future__ import annotations

import json
import sys
import textwrap
import tomllib
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np

STATE_COLOURS = {0: "royalblue", 1: "black", 2: "red"}     # open, stick, slip
STATE_NAMES = {0: "open", 1: "stick", 2: "slip"}


def series(pvd: Path) -> list[Path]:
    """The step files of a .pvd collection, in time order."""
    return [path for _, path in timed_series(pvd)]


def timed_series(pvd: Path) -> list[tuple[float, Path]]:
    """(time, step file) of a .pvd collection, in time order."""
    if not pvd.exists():
        return []
    root = ET.parse(pvd).getroot()
    sets = sorted(root.iter("DataSet"), key=lambda d: float(d.get("timestep", 0)))
    return [(float(d.get("timestep", 0)), pvd.parent / d.get("file")) for d in sets]


def _outlines(out_dir: Path) -> list[np.ndarray]:
    """The bodies' outer boundaries, from the resolved scene of the run."""
    doc = tomllib.loads((out_dir / "scene.toml").read_text())
    bodies = [doc["domain"]] if "domain" in doc else doc.get("bodies", [])
    return [np.asarray(b["boundary"], float) for b in bodies]


def _read(pv, path: Path):
    mesh = pv.read(str(path))
    return mesh.cast_to_unstructured_grid() if not isinstance(mesh, pv.UnstructuredGrid) else mesh


def _scale(meshes) -> float:
    """One displacement magnification for all frames: the largest displacement shows as 2% of
    the model's size (never less than the true displacement)."""
    size = max(np.ptp(m.points[:, :2], axis=0).max() for m in meshes if m.n_points)
    umax = max((np.abs(m.point_data["displacement"]).max() for m in meshes
                if m.n_points and "displacement" in m.point_data), default=0.0)
    return max(1.0, 0.02 * size / umax) if umax > 0 else 0.0


def view_bounds(meshes, scale: float) -> np.ndarray:
    """(xmin, xmax, ymin, ymax) over every frame deformed with ``scale`` and undeformed: one
    view that holds each of them, so that frames drawn with it line up."""
    pts = [m.points[:, :2] for m in meshes if m.n_points]
    pts += [_warp(m, scale).points[:, :2] for m in meshes if m.n_points]
    xy = np.concatenate(pts)
    lo, hi = xy.min(axis=0), xy.max(axis=0)
    return np.array([lo[0], hi[0], lo[1], hi[1]])


def _frame(plotter, bounds: np.ndarray, aspect: float, free: float = 0.2) -> None:
    """Look at ``bounds`` (view_bounds) along -z in parallel projection, fitted to a viewport
    of width / height ``aspect`` with the fraction ``free`` of its height left free (half at
    the top, for a label): the same bounds give the same picture of a point."""
    cx, cy = 0.5 * (bounds[0] + bounds[1]), 0.5 * (bounds[2] + bounds[3])
    w, h = bounds[1] - bounds[0], bounds[3] - bounds[2]
    half = 1.04 * max(0.5 * h / (1.0 - free), 0.5 * w / aspect, 1e-12)
    plotter.camera.parallel_projection = True
    plotter.camera.focal_point = (cx, cy, 0.0)
    plotter.camera.position = (cx, cy, 10.0 * max(w, h, 1e-12))
    plotter.camera.up = (0.0, 1.0, 0.0)
    plotter.camera.parallel_scale = half


def frame_label(time: float, offset: float | None) -> str:
    """'static step 3' for a static step (the series' time is its number), 't = 0.24 s' in the
    dynamic stage (``offset``: summary.json dynamic.offset, None without a dynamic stage)."""
    if offset is None or time < offset - 1e-9:
        return f"static step {int(round(time))}"
    return f"t = {time - offset:.3g} s"


def _scale_words(scale: float) -> str:
    return ("displacement x 1 (true scale)" if scale == 1.0 else
            "displacement not drawn" if scale == 0.0 else f"displacement x {scale:.3g}")


def _warp(mesh, scale: float):
    out = mesh.copy()
    if "displacement" in out.point_data and scale > 0:
        out.points = out.points + scale * np.asarray(out.point_data["displacement"])
    return out


def _add_state(pv, plotter, pieces, cracks, scale: float, clim, bar: bool = True,
               bar_args: dict | None = None) -> None:
    plotter.add_mesh(_warp(pieces, scale), scalars="von_mises", cmap="viridis", clim=clim,
                     show_scalar_bar=bar,
                     scalar_bar_args={"title": "von Mises (Pa)", "vertical": True,
                                      **(bar_args or {})})
    if cracks is not None and cracks.n_cells:
        warped = _warp(cracks, scale)
        state = np.asarray(warped.cell_data.get("state", np.zeros(warped.n_cells)), int)
        for k, colour in STATE_COLOURS.items():
            sel = np.flatnonzero(state == k)
            if len(sel):
                plotter.add_mesh(warped.extract_cells(sel), color=colour, line_width=4,
                                 label=STATE_NAMES[k])


def render(out_dir: str | Path) -> list[Path]:
    """Write the PNGs of the run in ``out_dir``; returns their paths."""
    import pyvista as pv

    pv.OFF_SCREEN = True
    out_dir = Path(out_dir)
    summary = json.loads((out_dir / "summary.json").read_text())
    name = summary["scene"]
    timed = timed_series(out_dir / f"{name}.pvd")
    steps = [path for _, path in timed]
    if not steps:
        raise SystemExit(f"pmm.render: no {name}.pvd series in {out_dir}")
    crack_steps = series(out_dir / f"{name}_cracks.pvd")
    images = out_dir / "images"
    images.mkdir(exist_ok=True)
    pieces = [_read(pv, p) for p in steps]
    cracks = [_read(pv, p) for p in crack_steps] if crack_steps else [None] * len(pieces)
    scale = _scale(pieces)
    vm = np.concatenate([np.asarray(m.cell_data["von_mises"]) for m in pieces if m.n_cells])
    clim = (0.0, float(np.percentile(vm, 99.5)) or 1.0)
    dyn = summary.get("dynamic") or {}
    offset = dyn.get("offset") if dyn.get("steps") else None
    written = []

    p = pv.Plotter(off_screen=True, window_size=(1400, 700))
    _add_state(pv, p, pieces[-1], cracks[-1], scale, clim)
    static = summary.get("static", {})
    outcome, why = static.get("outcome") or "", static.get("reason") or ""
    reason = textwrap.fill(why if why.startswith(outcome) else f"{outcome}: {why}", 110)
    p.add_text(f"{name}: last state ({frame_label(timed[-1][0], offset)}), "
               f"{_scale_words(scale)} (as in every frame of evolution.png)\n{reason}",
               font_size=9)
    if cracks[-1] is not None and cracks[-1].n_cells:
        p.add_legend(bcolor="white", size=(0.1, 0.12))
    p.view_xy()
    p.camera.zoom(1.6)
    written.append(images / "final.png")
    p.screenshot(str(written[-1]))
    p.close()

    picks = sorted(set(np.linspace(0, len(pieces) - 1, min(4, len(pieces))).round().astype(int)))
    # one scale and one view for every frame: what moves moves against what stands still
    width, height = 450, 380
    bounds = view_bounds([pieces[k] for k in picks], scale)
    p = pv.Plotter(off_screen=True, shape=(1, len(picks)),
                   window_size=(width * len(picks), height), border=False)
    for j, k in enumerate(picks):
        p.subplot(0, j)
        _add_state(pv, p, pieces[k], cracks[k], scale, clim, bar=j == len(picks) - 1,
                   bar_args={"position_x": 0.8, "position_y": 0.1, "height": 0.6,
                             "title": "von Mises"})
        p.add_text(f"{frame_label(timed[k][0], offset)}\n{_scale_words(scale)}"
                   + (", the same in every frame" if j == 0 else ""), font_size=9)
        _frame(p, bounds, width / height)
    written.append(images / "evolution.png")
    p.screenshot(str(written[-1]))
    p.close()

    p = pv.Plotter(off_screen=True, window_size=(1000, 800))
    for ring in _outlines(out_dir):
        closed = np.vstack([ring, ring[:1]])
        p.add_mesh(pv.lines_from_points(np.column_stack([closed, np.zeros(len(closed))])),
                   color="grey", line_width=2)
    for c in summary.get("cracks", []):
        xy = np.asarray(c["points"], float)
        line = pv.lines_from_points(np.column_stack([xy, np.zeros(len(xy))]))
        p.add_mesh(line, color="black", line_width=3)
    events = summary.get("events", [])
    if events:
        start = np.array([e["from"] for e in events], float)
        sig = np.array([e.get("sigma_theta_max") or 0.0 for e in events], float) / 1e3
        cloud = pv.PolyData(np.column_stack([start, np.zeros(len(start))]))
        cloud["sigma_theta_max (kPa)"] = sig
        p.add_mesh(cloud, scalars="sigma_theta_max (kPa)", point_size=14,
                   render_points_as_spheres=True, cmap="plasma",
                   scalar_bar_args={"vertical": True, "position_x": 0.85, "position_y": 0.2})
    p.add_text(f"{name}: crack path, {len(events)} event(s); critical water level "
               f"{static.get('critical_water_level')}", font_size=10)
    p.view_xy()
    if events:
        box = np.concatenate([start, np.concatenate([np.asarray(c["points"]) for c in
                                                     summary["cracks"]])])
        lo, hi = box.min(axis=0) - 3, box.max(axis=0) + 3
        p.camera.focal_point = (*(0.5 * (lo + hi)), 0.0)
        p.camera.position = (*(0.5 * (lo + hi)), 10 * float(np.max(hi - lo)))
        p.camera.parallel_projection = True
        p.camera.parallel_scale = 0.55 * float(np.max(hi - lo))
    written.append(images / "crack_path.png")
    p.screenshot(str(written[-1]))
    p.close()
    return written


def main(argv: list[str] | None = None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    if len(argv) != 1 or argv[0].startswith("-"):
        print("usage: python -m pmm.render OUTDIR   (writes OUTDIR/images/*.png)", file=sys.stderr)
        return 2
    for path in render(argv[0]):
        print(path)
    return 0


if __name__ == "__main__":
    sys.exit(main())
