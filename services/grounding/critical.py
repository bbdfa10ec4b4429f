"""Critical points of the distance to a point on a set bounded by circles and lines.

The point of a closed set S nearest to r is r itself, a point of one boundary curve nearest to r (a
circle's near point, a line's foot) or a point where two boundary curves cross. So when every piece of
S's boundary lies on given circles (cx, cy, R) and lines (px, py, ux, uy with |u| = 1), these points
hold S's nearest point exactly; the caller keeps the nearest one that belongs to S.
"""

from __future__ import annotations

import functools

import numpy as np

TANGENT = 1e-12


@functools.lru_cache(maxsize=256)
def _pairs(n: int) -> tuple[np.ndarray, np.ndarray]:
    """The index pairs (i < j) of n things (cached: the same counts come back grounding after grounding)."""
    i, j = np.triu_indices(n, 1)
    i.flags.writeable = j.flags.writeable = False
    return i, j


def _circle_circle(c: np.ndarray) -> np.ndarray:
    """Crossings of every pair of circles."""
    i, j = _pairs(len(c))
    d_vec = c[j, :2] - c[i, :2]
    d = np.hypot(d_vec[:, 0], d_vec[:, 1])
    ok = d > TANGENT
    d_vec, d, r1, r2, p = d_vec[ok], d[ok], c[i[ok], 2], c[j[ok], 2], c[i[ok], :2]
    a = (r1 * r1 - r2 * r2 + d * d) / (2 * d)
    h2 = r1 * r1 - a * a
    ok = h2 >= -TANGENT
    h, unit = np.sqrt(np.maximum(h2[ok], 0.0)), d_vec[ok] / d[ok, None]
    mid = p[ok] + a[ok, None] * unit
    perp = np.column_stack([-unit[:, 1], unit[:, 0]]) * h[:, None]
    return np.concatenate([mid + perp, mid - perp])


def _circle_line(c: np.ndarray, lines: np.ndarray) -> np.ndarray:
    """Crossings of every circle with every line."""
    centre, radius = c[:, None, :2], c[:, None, 2]
    p, u = lines[None, :, :2], lines[None, :, 2:]
    along = ((centre - p) * u).sum(axis=2)
    foot = p + along[..., None] * u
    off = centre - foot
    k2 = radius * radius - (off * off).sum(axis=2)
    ok = k2 >= -TANGENT
    k = np.sqrt(np.maximum(k2[ok], 0.0))[:, None]
    step = np.broadcast_to(u, foot.shape)[ok] * k
    return np.concatenate([foot[ok] + step, foot[ok] - step])


def _line_line(lines: np.ndarray) -> np.ndarray:
    """Crossings of every pair of lines that are not parallel."""
    i, j = _pairs(len(lines))
    p1, u1, p2, u2 = lines[i, :2], lines[i, 2:], lines[j, :2], lines[j, 2:]
    cross = u1[:, 0] * u2[:, 1] - u1[:, 1] * u2[:, 0]
    ok = np.abs(cross) > TANGENT
    w = p2[ok] - p1[ok]
    s = (w[:, 0] * u2[ok, 1] - w[:, 1] * u2[ok, 0]) / cross[ok]
    return p1[ok] + s[:, None] * u1[ok]


def critical_points(circles: np.ndarray, lines: np.ndarray, rx: float, ry: float) -> np.ndarray:
    """(k, 2) candidates for the nearest point to (rx, ry) of a set bounded by `circles` and `lines`."""
    r = np.array([rx, ry])
    to_r = r - circles[:, :2]
    norm = np.hypot(to_r[:, 0], to_r[:, 1])
    ok = norm > 0
    near = circles[ok, :2] + to_r[ok] * (circles[ok, 2] / norm[ok])[:, None]
    p, u = lines[:, :2], lines[:, 2:]
    feet = p + ((r - p) * u).sum(axis=1)[:, None] * u
    parts = [r[None, :], near, feet, _circle_circle(circles), _circle_line(circles, lines), _line_line(lines)]
    return np.concatenate([part.reshape(-1, 2) for part in parts])
