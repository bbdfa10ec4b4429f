"""The comparison with the thesis: per experiment, the search pose, grounded pose, region, c, R(L) and the time
to reach the region versus the exact pose, thesis beside the live run (sim profile) and the COB3 grounding."""

from __future__ import annotations

from rich.table import Table

from harness.experiments.mission import ExperimentRun
from harness.experiments.thesis import RegionBound
from shared.geometry import Pose2D
from shared.messages.grounding import GraspReply

MISSING = "—"


def pose_text(p: Pose2D | None) -> str:
    """A pose as (x, y, yaw°)."""
    return MISSING if p is None else f"({p.x:.2f}, {p.y:.2f}, {p.yaw:.0f}°)"


def region_bound(g: GraspReply, bound: RegionBound) -> float:
    """Where the region ends along the thesis bound's axis, on the side the bound names."""
    values = [pt[0 if bound.axis == "x" else 1] for polygon in g.region.coordinates() for pt in polygon[0]]
    return min(values) if bound.sense == "≥" else max(values)


def region_text(g: GraspReply | None, bound: RegionBound) -> str:
    """A region as the thesis writes it: its straight side and its band, e.g. x ≥ −2.14, 0.76 < d < 0.84."""
    if g is None:
        return MISSING
    return f"{bound.axis} {bound.sense} {region_bound(g, bound):.2f}, {g.band[0]:.2f} < d < {g.band[1]:.2f}"


def _grounding_rows(g: GraspReply | None, bound: RegionBound) -> list[str]:
    """Grounded pose, region, c and R(L) of one grounding."""
    if g is None:
        return [MISSING] * 4
    return [pose_text(g.pose), region_text(g, bound), f"{g.c:.2f}", f"{g.RL:.2f}"]


def comparison_table(run: ExperimentRun) -> Table:
    """One experiment beside the thesis's figures."""
    exp, region, pose = run.experiment, run.region.result, run.pose.result
    live_g = region.groundings[0] if region.groundings else None
    table = Table(title=f"experiment {exp.number}: {exp.obj} ({exp.scenario}), thesis Figs {' and '.join(exp.figures)}")
    for column in ("", "thesis (COB3)", "live run (sim profile)", "COB3 profile, same scene"):
        table.add_column(column)
    thesis_region = f"{exp.bound.axis} {exp.bound.sense} {exp.bound.value:.2f}, {exp.band[0]:.2f} < d < {exp.band[1]:.2f}"
    thesis = [pose_text(exp.search_pose), pose_text(exp.grounded_pose), thesis_region, f"{exp.c:.2f}", f"{exp.RL:.2f}",
              f"{exp.reach_region_s:.0f} s vs {exp.reach_pose_s:.0f} s", "yes"]
    live = [pose_text(region.found_from), *_grounding_rows(live_g, exp.bound),
            f"{region.reach_time_s:.1f} s vs {pose.reach_time_s:.1f} s",
            f"{'yes' if run.region.on_tray else 'no'} / {'yes' if run.pose.on_tray else 'no'}"]
    cob3 = [MISSING, *_grounding_rows(run.cob3, exp.bound), MISSING, MISSING]
    names = ("search pose", "grounded pose p*", "region R*", "c", "R(L)", "time to reach: region vs pose",
             "on the tray (region / pose run)")
    for row in zip(names, thesis, live, cob3, strict=True):
        table.add_row(*row)
    return table


def _num(v: float, digits: int) -> str:
    """A number as the README prints it: a real minus sign."""
    return f"{v:.{digits}f}".replace("-", "−")


def readme_row(run: ExperimentRun) -> str:
    """The experiment's row of the README's results table, from the run (tests/test_experiments.py keeps the README
    equal to it): thesis p*, ours with the COB3 profile, the COB3 band beside the thesis's, reach times."""
    exp, cob3 = run.experiment, run.cob3
    p = exp.grounded_pose
    thesis_pose = f"({_num(p.x, 2)}, {_num(p.y, 2)}, {_num(p.yaw, 0)}°)"
    ours = MISSING if cob3 is None else f"({_num(cob3.pose.x, 2)}, {_num(cob3.pose.y, 2)})"
    band = MISSING if cob3 is None else f"{cob3.band[0]:.3f}–{cob3.band[1]:.3f} m ({exp.band[0]:.2f}–{exp.band[1]:.2f})"
    reach = (f"{exp.reach_region_s:.0f} vs {exp.reach_pose_s:.0f} s → "
             f"{run.region.result.reach_time_s:.1f} vs {run.pose.result.reach_time_s:.1f} s")
    return f"| {exp.number} | {thesis_pose} | {ours} | {band} | {reach} |"
