"""The numba versions of :mod:`fluidrod.kernels` (imported by it only when numba is used).

Units and conventions are those of the NumPy versions in :mod:`fluidrod.kernels`. The
per-point helpers (``_nearest_vertex_of``, ``_project_one``, ``_bilinear_one``) are
shared by the loops over points, so that :func:`smallest_clearance`, which fuses the
table lookup, the choice of candidates and their exact distances, gives the values of
the separate kernels bit for bit.
"""

from __future__ import annotations

import math

import numba
import numpy as np

jit = numba.njit(cache=True, nogil=True)


@jit
def integrate_tangent_arcs(s, theta, x0, y0):  # pragma: no cover - compiled
    count, n = theta.shape
    x = np.empty((count, n))
    y = np.empty((count, n))
    for p in range(count):
        sum_x = 0.0
        sum_y = 0.0
        x[p, 0] = x0
        y[p, 0] = y0
        for k in range(n - 1):
            half = 0.5 * (theta[p, k + 1] - theta[p, k])
            factor = (s[k + 1] - s[k]) * (math.sin(half) / half if half != 0.0 else 1.0)
            mean = 0.5 * (theta[p, k] + theta[p, k + 1])
            sum_x += math.cos(mean) * factor
            sum_y += math.sin(mean) * factor
            x[p, k + 1] = x0 + sum_x
            y[p, k + 1] = y0 + sum_y
    return x, y


@jit
def rod_outline(x, y, theta, radius, fibre_offset, fibre_side, tip_points):  # pragma: no cover
    count, n = x.shape
    m = 2 * n + tip_points
    out = np.empty((count, m, 2))
    for p in range(count):
        for k in range(n):
            nx = -math.sin(theta[p, k])
            ny = math.cos(theta[p, k])
            dl = radius[k] - fibre_side * fibre_offset
            dr = radius[k] + fibre_side * fibre_offset
            out[p, k, 0] = x[p, k] + dl * nx
            out[p, k, 1] = y[p, k] + dl * ny
            out[p, m - 1 - k, 0] = x[p, k] - dr * nx
            out[p, m - 1 - k, 1] = y[p, k] - dr * ny
        for i in range(tip_points):
            u = (i + 1) / (tip_points + 1)
            for c in range(2):
                tip_left = out[p, n - 1, c]
                out[p, n + i, c] = tip_left + u * (out[p, n + tip_points, c] - tip_left)
    return out


@jit
def nearest_vertex_on_grid(vertices, origin, spacing, nx, ny, reach):  # pragma: no cover
    best = np.full((nx, ny), np.inf)
    index = np.full((nx, ny), -1, dtype=np.intp)
    reach2 = reach * reach
    for v in range(vertices.shape[0]):
        vx = vertices[v, 0]
        vy = vertices[v, 1]
        i0 = max(math.ceil((vx - reach - origin[0]) / spacing), 0)
        i1 = min(math.floor((vx + reach - origin[0]) / spacing), nx - 1)
        j0 = max(math.ceil((vy - reach - origin[1]) / spacing), 0)
        j1 = min(math.floor((vy + reach - origin[1]) / spacing), ny - 1)
        for i in range(i0, i1 + 1):
            dx = origin[0] + spacing * i - vx
            for j in range(j0, j1 + 1):
                dy = origin[1] + spacing * j - vy
                d2 = dx * dx + dy * dy
                if d2 < reach2 and d2 < best[i, j]:
                    best[i, j] = d2
                    index[i, j] = v
    return index


@jit
def _box_distance2(lower, upper, k, px, py):  # pragma: no cover - compiled
    ex = max(lower[k, 0] - px, 0.0, px - upper[k, 0])
    ey = max(lower[k, 1] - py, 0.0, py - upper[k, 1])
    return ex * ex + ey * ey


@jit
def _nearest_vertex_of(
    px, py, vertices, lower, upper, depth, leaf_size, stack, bound, within2
):  # pragma: no cover - compiled
    """Branch and bound over the box tree for the nearest vertex nearer than
    ``sqrt(within2)`` (-1 if none); ``stack``, ``bound``: work arrays of depth + 2."""
    nv = vertices.shape[0]
    first = (1 << depth) - 1
    best = within2
    found = -1
    top = 0
    stack[0] = 0
    bound[0] = 0.0
    while top >= 0:
        k = stack[top]
        d = bound[top]
        top -= 1
        if d >= best:
            continue
        if k >= first:
            j0 = (k - first) * leaf_size
            for v in range(j0, min(j0 + leaf_size, nv)):
                dx = vertices[v, 0] - px
                dy = vertices[v, 1] - py
                d2 = dx * dx + dy * dy
                if d2 < best:
                    best = d2
                    found = v
            continue
        a = 2 * k + 1
        da = _box_distance2(lower, upper, a, px, py)
        db = _box_distance2(lower, upper, a + 1, px, py)
        # the nearer child on top of the stack, searched first
        if da <= db:
            near, far, dn, df = a, a + 1, da, db
        else:
            near, far, dn, df = a + 1, a, db, da
        if df < best:
            top += 1
            stack[top] = far
            bound[top] = df
        if dn < best:
            top += 1
            stack[top] = near
            bound[top] = dn
    return found


@jit
def nearest_vertex(points, vertices, lower, upper, depth, leaf_size):  # pragma: no cover
    n = points.shape[0]
    index = np.empty(n, dtype=np.intp)
    stack = np.empty(depth + 2, dtype=np.intp)
    bound = np.empty(depth + 2)
    for i in range(n):
        index[i] = _nearest_vertex_of(
            points[i, 0],
            points[i, 1],
            vertices,
            lower,
            upper,
            depth,
            leaf_size,
            stack,
            bound,
            math.inf,
        )
    return index


@jit
def _project_one(
    px, py, vertex, vertices, segments, segment_length2, vertex_s, free_side
):  # pragma: no cover - compiled
    nseg = segments.shape[0]
    best = math.inf
    best_signed = 0.0
    best_s = 0.0
    for j in (vertex - 1, vertex):
        j = min(max(j, 0), nseg - 1)
        dx = segments[j, 0]
        dy = segments[j, 1]
        rx = px - vertices[j, 0]
        ry = py - vertices[j, 1]
        t = min(max((rx * dx + ry * dy) / segment_length2[j], 0.0), 1.0)
        dist = math.hypot(rx - t * dx, ry - t * dy)
        if dist < best:
            side = 1.0 if dx * ry - dy * rx >= 0.0 else -1.0
            best = dist
            best_signed = side * dist * free_side
            best_s = vertex_s[j] + t * math.sqrt(segment_length2[j])
    return best_signed, best_s


@jit
def project_on_segments(
    points, nearest_vertex, vertices, segments, segment_length2, vertex_s, free_side
):  # pragma: no cover - compiled
    n = points.shape[0]
    signed = np.empty(n)
    foot_s = np.empty(n)
    for i in range(n):
        signed[i], foot_s[i] = _project_one(
            points[i, 0],
            points[i, 1],
            nearest_vertex[i],
            vertices,
            segments,
            segment_length2,
            vertex_s,
            free_side,
        )
    return signed, foot_s


@jit
def _bilinear_one(values, origin, spacing, px, py):  # pragma: no cover - compiled
    nx = values.shape[0] - 2
    ny = values.shape[1] - 2
    fx = (px - origin[0]) / spacing
    fy = (py - origin[1]) / spacing
    i = int(fx)
    j = int(fy)
    inside = fx >= 0 and fy >= 0 and i <= nx and j <= ny
    i = min(max(i, 0), nx)
    j = min(max(j, 0), ny)
    ux = fx - i
    uy = fy - j
    f00 = values[i, j]
    f01 = values[i, j + 1]
    f10 = values[i + 1, j]
    f11 = values[i + 1, j + 1]
    bottom = f00 + (f10 - f00) * ux
    top = f01 + (f11 - f01) * ux
    return bottom + (top - bottom) * uy, inside


@jit
def bilinear(values, origin, spacing, points):  # pragma: no cover - compiled
    n = points.shape[0]
    out = np.empty(n)
    inside = np.empty(n, dtype=np.bool_)
    for q in range(n):
        out[q], inside[q] = _bilinear_one(values, origin, spacing, points[q, 0], points[q, 1])
    return out, inside


@jit
def smallest_clearance(
    points,
    fine_values,
    fine_origin,
    fine_spacing,
    coarse_values,
    coarse_origin,
    coarse_spacing,
    table_error,
    band,
    vertices,
    lower,
    upper,
    depth,
    leaf_size,
    segments,
    segment_length2,
    vertex_s,
    free_side,
    longest_segment,
):  # pragma: no cover - compiled
    rows, n = points.shape[0], points.shape[1]
    distance = np.empty(rows)
    index = np.empty(rows, dtype=np.intp)
    foot = np.empty(rows)
    tabulated = np.empty(n)
    stack = np.empty(depth + 2, dtype=np.intp)
    bound = np.empty(depth + 2)
    for r in range(rows):
        low = math.inf
        for j in range(n):
            px = points[r, j, 0]
            py = points[r, j, 1]
            value, inside = _bilinear_one(fine_values, fine_origin, fine_spacing, px, py)
            if not inside:
                value, inside = _bilinear_one(coarse_values, coarse_origin, coarse_spacing, px, py)
            if not inside:
                v = _nearest_vertex_of(
                    px, py, vertices, lower, upper, depth, leaf_size, stack, bound, math.inf
                )
                value, _ = _project_one(
                    px, py, v, vertices, segments, segment_length2, vertex_s, free_side
                )
            tabulated[j] = value
            low = min(low, value)
        # only the points tabulated within twice the table's error of the smallest value
        # can be the nearest; beyond half the band that error is not bounded: all exact
        everyone = abs(low) > 0.5 * band
        # a row more than half the band clear of the wall is clear everywhere (see
        # WallDistance.smallest): its smallest distance is the smallest unsigned one,
        # and a point whose vertices are all farther than the best so far plus a
        # segment cannot improve on it
        clear = low > 0.5 * band
        best = math.inf
        best_k = 0
        best_foot = 0.0
        for j in range(n):
            if not (everyone or tabulated[j] <= low + 2.0 * table_error):
                continue
            px = points[r, j, 0]
            py = points[r, j, 1]
            within2 = (
                (best + longest_segment) ** 2 if clear and 0.0 <= best < math.inf else math.inf
            )
            v = _nearest_vertex_of(
                px, py, vertices, lower, upper, depth, leaf_size, stack, bound, within2
            )
            if v < 0:
                continue
            value, s = _project_one(
                px, py, v, vertices, segments, segment_length2, vertex_s, free_side
            )
            if value < best:
                best = value
                best_k = j
                best_foot = s
        distance[r] = best
        index[r] = best_k
        foot[r] = best_foot
    return distance, index, foot
