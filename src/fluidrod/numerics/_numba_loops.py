"""The numba versions of :mod:`fluidrod.numerics.kernels` (imported by it only when numba is used).

Units and conventions are those of the NumPy versions in :mod:`fluidrod.numerics.kernels`. The
per-point helpers (``_nearest_vertex_of``, ``_project_one``, ``_bilinear_one``) are
shared by the loops over points, so that the fused kernels (a row's table lookup, the
choice of candidates and their exact distances, ``_smallest_row``) give the values of
the separate kernels bit for bit.
"""

from __future__ import annotations

import math

import numba
import numpy as np

jit = numba.njit(cache=True, nogil=True)

#: consecutive vertices per run of the grid's nearest-vertex search
_GRID_RUN = 16

# positions in the wall tuple the fused kernels take: the fields of
# fluidrod.numerics.kernels.WallTable in order (a test keeps them so), then the box-tree search's
# work arrays, which the kernels append
(
    _FINE_VALUES,
    _FINE_ORIGIN,
    _FINE_SPACING,
    _COARSE_VALUES,
    _COARSE_ORIGIN,
    _COARSE_SPACING,
    _TABLE_ERROR,
    _BAND,
    _VERTICES,
    _LOWER,
    _UPPER,
    _DEPTH,
    _LEAF_SIZE,
    _SEGMENTS,
    _SEGMENT_LENGTH2,
    _VERTEX_S,
    _FREE_SIDE,
    _LONGEST_SEGMENT,
    _STACK,
    _BOUND,
) = range(20)
#: fields of a wall tuple (those of WallTable)
_WALL_FIELDS = _STACK
if _WALL_FIELDS != 18:  # pragma: no cover - the literal slices of _walls_of
    raise ImportError("the wall tuple changed: update _walls_of's slices")


@jit
def _integrate_row(s, theta, x0, y0, x, y):  # pragma: no cover - compiled
    """One curve's coordinates ``x, y`` (N,) from its tangent angle ``theta`` (N,)."""
    sum_x = 0.0
    sum_y = 0.0
    x[0] = x0
    y[0] = y0
    for k in range(s.shape[0] - 1):
        half = 0.5 * (theta[k + 1] - theta[k])
        factor = (s[k + 1] - s[k]) * (math.sin(half) / half if half != 0.0 else 1.0)
        mean = 0.5 * (theta[k] + theta[k + 1])
        sum_x += math.cos(mean) * factor
        sum_y += math.sin(mean) * factor
        x[k + 1] = x0 + sum_x
        y[k + 1] = y0 + sum_y


@jit
def integrate_tangent_arcs(s, theta, x0, y0):  # pragma: no cover - compiled
    count, n = theta.shape
    x = np.empty((count, n))
    y = np.empty((count, n))
    for p in range(count):
        _integrate_row(s, theta[p], x0, y0, x[p], y[p])
    return x, y


@jit
def _outline_row(
    x, y, theta, radius, fibre_offset, fibre_side, tip_points, out
):  # pragma: no cover
    """One rod's closed outline ``out`` (2N + tip_points, 2) from its fibre (N,)."""
    n = x.shape[0]
    m = 2 * n + tip_points
    for k in range(n):
        nx = -math.sin(theta[k])
        ny = math.cos(theta[k])
        dl = radius[k] - fibre_side * fibre_offset
        dr = radius[k] + fibre_side * fibre_offset
        out[k, 0] = x[k] + dl * nx
        out[k, 1] = y[k] + dl * ny
        out[m - 1 - k, 0] = x[k] - dr * nx
        out[m - 1 - k, 1] = y[k] - dr * ny
    for i in range(tip_points):
        u = (i + 1) / (tip_points + 1)
        for c in range(2):
            tip_left = out[n - 1, c]
            out[n + i, c] = tip_left + u * (out[n + tip_points, c] - tip_left)


@jit
def rod_outline(x, y, theta, radius, fibre_offset, fibre_side, tip_points):  # pragma: no cover
    count, n = x.shape
    out = np.empty((count, 2 * n + tip_points, 2))
    for p in range(count):
        _outline_row(x[p], y[p], theta[p], radius, fibre_offset, fibre_side, tip_points, out[p])
    return out


@jit
def _node_range(low, high, reach, origin, spacing, count):  # pragma: no cover - compiled
    """The nodes ``origin + spacing · i`` (0 <= i < count) within ``[low - reach, high + reach]``."""
    first = max(math.ceil((low - reach - origin) / spacing), 0)
    last = min(math.floor((high + reach - origin) / spacing), count - 1)
    return first, last


@jit
def nearest_vertex_on_grid(vertices, origin, spacing, nx, ny, reach):  # pragma: no cover
    """Per node, the first of the nearest vertices within ``reach`` (-1 if none), by runs of
    ``_GRID_RUN`` consecutive vertices: a first pass bounds each node's nearest distance
    by the first vertex of every run; the second takes the runs in order and skips,
    for a node, a run whose bounding box is farther than that bound or than ``reach``
    (none of its vertices can be the nearest); the other runs' vertices are compared
    in order, so the result is that of comparing every vertex."""
    nv = vertices.shape[0]
    reach2 = reach * reach
    bound = np.full((nx, ny), np.inf)
    # 1. the bound: the nearest first vertex of a run, over every node within reach of
    # any vertex of that run
    for start in range(0, nv, _GRID_RUN):
        fx = vertices[start, 0]
        fy = vertices[start, 1]
        spread2 = 0.0
        for v in range(start + 1, min(start + _GRID_RUN, nv)):
            dx = vertices[v, 0] - fx
            dy = vertices[v, 1] - fy
            spread2 = max(spread2, dx * dx + dy * dy)
        wide = reach + math.sqrt(spread2)
        i0, i1 = _node_range(fx, fx, wide, origin[0], spacing, nx)
        j0, j1 = _node_range(fy, fy, wide, origin[1], spacing, ny)
        for i in range(i0, i1 + 1):
            dx = origin[0] + spacing * i - fx
            for j in range(j0, j1 + 1):
                dy = origin[1] + spacing * j - fy
                bound[i, j] = min(bound[i, j], dx * dx + dy * dy)
    # 2. every run in order, skipped where its box cannot hold the nearest vertex
    best = np.full((nx, ny), np.inf)
    index = np.full((nx, ny), -1, dtype=np.intp)
    for start in range(0, nv, _GRID_RUN):
        stop = min(start + _GRID_RUN, nv)
        lx = hx = vertices[start, 0]
        ly = hy = vertices[start, 1]
        for v in range(start + 1, stop):
            lx = min(lx, vertices[v, 0])
            hx = max(hx, vertices[v, 0])
            ly = min(ly, vertices[v, 1])
            hy = max(hy, vertices[v, 1])
        i0, i1 = _node_range(lx, hx, reach, origin[0], spacing, nx)
        j0, j1 = _node_range(ly, hy, reach, origin[1], spacing, ny)
        for i in range(i0, i1 + 1):
            px = origin[0] + spacing * i
            ex = max(lx - px, 0.0, px - hx)
            for j in range(j0, j1 + 1):
                py = origin[1] + spacing * j
                ey = max(ly - py, 0.0, py - hy)
                box2 = ex * ex + ey * ey
                if box2 >= reach2 or box2 > bound[i, j] or box2 >= best[i, j]:
                    continue
                for v in range(start, stop):
                    dx = px - vertices[v, 0]
                    dy = py - vertices[v, 1]
                    d2 = dx * dx + dy * dy
                    if d2 < reach2 and d2 < best[i, j]:
                        best[i, j] = d2
                        index[i, j] = v
    return index


@jit
def vertex_boxes(vertices, depth, leaf_size):  # pragma: no cover - compiled
    first = (1 << depth) - 1
    lower = np.full((2 * first + 1, 2), np.inf)
    upper = np.full((2 * first + 1, 2), -np.inf)
    for v in range(vertices.shape[0]):
        k = first + v // leaf_size
        for c in range(2):
            lower[k, c] = min(lower[k, c], vertices[v, c])
            upper[k, c] = max(upper[k, c], vertices[v, c])
    for k in range(first - 1, -1, -1):
        for c in range(2):
            lower[k, c] = min(lower[2 * k + 1, c], lower[2 * k + 2, c])
            upper[k, c] = max(upper[2 * k + 1, c], upper[2 * k + 2, c])
    return lower, upper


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
def _nearest_vertices(
    points, vertices, lower, upper, depth, leaf_size, stack, bound, index
):  # pragma: no cover - compiled
    """The nearest vertex of each of ``points`` into ``index``, each search bounded by
    the previous point's nearest vertex: points in a row along a curve (a fibre, an
    outline, a grid line) have theirs close together."""
    previous = -1
    for i in range(points.shape[0]):
        px = points[i, 0]
        py = points[i, 1]
        within2 = math.inf
        if previous >= 0:
            dx = vertices[previous, 0] - px
            dy = vertices[previous, 1] - py
            within2 = dx * dx + dy * dy
        found = _nearest_vertex_of(
            px, py, vertices, lower, upper, depth, leaf_size, stack, bound, within2
        )
        previous = found if found >= 0 else previous
        index[i] = previous


@jit
def nearest_vertex(points, vertices, lower, upper, depth, leaf_size):  # pragma: no cover
    index = np.empty(points.shape[0], dtype=np.intp)
    stack = np.empty(depth + 2, dtype=np.intp)
    bound = np.empty(depth + 2)
    _nearest_vertices(points, vertices, lower, upper, depth, leaf_size, stack, bound, index)
    return index


@jit
def _polyline_distances(
    points,
    signed,
    foot_s,
    vertices,
    lower,
    upper,
    depth,
    leaf_size,
    segments,
    segment_length2,
    vertex_s,
    free_side,
    stack,
    bound,
):  # pragma: no cover - compiled
    """nearest_vertex and project_on_segments of ``points`` into ``signed``, ``foot_s``."""
    index = np.empty(points.shape[0], dtype=np.intp)
    _nearest_vertices(points, vertices, lower, upper, depth, leaf_size, stack, bound, index)
    distance, foot = project_on_segments(
        points, index, vertices, segments, segment_length2, vertex_s, free_side
    )
    signed[:] = distance
    foot_s[:] = foot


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
def _tabulated(points, table, values):  # pragma: no cover - compiled
    """Signed distances ``values`` (N,) of ``points`` (N, 2): the fine table's, else the
    coarse one's, else exact; returns their smallest."""
    fine, fine_origin, fine_spacing = table[_FINE_VALUES], table[_FINE_ORIGIN], table[_FINE_SPACING]
    coarse, coarse_origin = table[_COARSE_VALUES], table[_COARSE_ORIGIN]
    coarse_spacing = table[_COARSE_SPACING]
    low = math.inf
    for j in range(points.shape[0]):
        px = points[j, 0]
        py = points[j, 1]
        value, inside = _bilinear_one(fine, fine_origin, fine_spacing, px, py)
        if not inside:
            value, inside = _bilinear_one(coarse, coarse_origin, coarse_spacing, px, py)
        if not inside:
            value, _ = _exact_one(px, py, table, math.inf)
        values[j] = value
        low = min(low, value)
    return low


@jit
def _exact_one(px, py, table, within2):  # pragma: no cover - compiled
    """Exact signed distance and foot arc length of one point (``nan`` if no vertex is
    nearer than ``sqrt(within2)``)."""
    vertices = table[_VERTICES]
    v = _nearest_vertex_of(
        px,
        py,
        vertices,
        table[_LOWER],
        table[_UPPER],
        table[_DEPTH],
        table[_LEAF_SIZE],
        table[_STACK],
        table[_BOUND],
        within2,
    )
    if v < 0:
        return math.nan, math.nan
    return _project_one(
        px,
        py,
        v,
        vertices,
        table[_SEGMENTS],
        table[_SEGMENT_LENGTH2],
        table[_VERTEX_S],
        table[_FREE_SIDE],
    )


@jit
def _smallest_row(points, values, low, table):  # pragma: no cover - compiled
    """Exact smallest signed distance over ``points`` (N, 2) with tabulated ``values``
    and their smallest ``low``: the index of its point and its foot arc length."""
    table_error, band = table[_TABLE_ERROR], table[_BAND]
    longest_segment = table[_LONGEST_SEGMENT]
    # only the points tabulated within twice the table's error of the smallest value
    # can be the nearest; beyond half the band that error is not bounded: all exact
    everyone = abs(low) > 0.5 * band
    # a row more than half the band clear of the wall is clear everywhere (see
    # WallDistance.smallest): its smallest distance is the smallest unsigned one, and a
    # point whose vertices are all farther than the best so far plus a segment cannot
    # improve on it
    clear = low > 0.5 * band
    best = math.inf
    best_k = 0
    best_foot = 0.0
    for j in range(points.shape[0]):
        if not (everyone or values[j] <= low + 2.0 * table_error):
            continue
        within2 = (best + longest_segment) ** 2 if clear and 0.0 <= best < math.inf else math.inf
        value, s = _exact_one(points[j, 0], points[j, 1], table, within2)
        if value < best:  # (false for nan)
            best = value
            best_k = j
            best_foot = s
    return best, best_k, best_foot


@jit
def _with_work(wall):  # pragma: no cover - compiled
    """The wall tuple (a ``WallTable``'s fields) with the box-tree search's work arrays."""
    depth = wall[_DEPTH]
    return wall + (np.empty(depth + 2, dtype=np.intp), np.empty(depth + 2))


@jit
def _walls_of(walls):  # pragma: no cover - compiled
    """The wall tuples (with their work arrays) from the fields of one or two walls, one
    after the other, and how many walls they are (with one, both tuples are that wall)."""
    # numba slices a tuple by literal bounds only: 18 is _WALL_FIELDS (checked above)
    return (_with_work(walls[:18]), _with_work(walls[-18:])), len(walls) // _WALL_FIELDS


@jit
def _row_clearance(outline, values, required, exact_all, table):  # pragma: no cover
    """Tabulated smallest clearance of one outline, exact where ``exact_all`` or within
    the table's error of ``required``; whether it is exact, and its point (-1 if not)."""
    low = _tabulated(outline, table, values)
    if exact_all or abs(low - required) <= table[_TABLE_ERROR]:
        value, k, _ = _smallest_row(outline, values, low, table)
        return value, True, k
    return low, False, -1


@jit
def _side_reach(values, value, is_exact, nearest, required, table, point_rate):  # pragma: no cover
    """How far the load ratio can change (either way) before an outline's exact clearance
    can reach the other side of ``required`` (mm): its points' exact distances are
    bounded by their tabulated ``values`` and the table's error (within the band of the
    table; beyond it by the band), by the row's ``value`` where exact (the smallest, at
    point ``nearest``), and each point moves at most at ``point_rate`` (mm per unit
    ratio; a point that does not move, rate 0, keeps its side for ever)."""
    error = table[_TABLE_ERROR]
    band = table[_BAND]
    if value >= required:  # clear: while every point stays clear
        lower = value if is_exact else -math.inf
        reach = math.inf
        for j in range(values.shape[0]):
            room = max(lower, min(values[j] - error, band)) - required
            if point_rate[j] > 0.0:
                reach = min(reach, room / point_rate[j])
        return reach
    # not clear: while any one point stays within required
    reach = 0.0
    for j in range(-1, values.shape[0]):
        if j < 0:  # the nearest point, exact
            if not is_exact:
                continue
            room = required - value
            rate = point_rate[nearest]
        else:
            room = required - max(values[j] + error, -band)
            rate = point_rate[j]
        if room > 0.0:
            reach = max(reach, room / rate if rate > 0.0 else math.inf)
    return reach


@jit
def _outline_at(ratio, rod, theta, x, y, outline):  # pragma: no cover - compiled
    """The outline (2N + tip points, 2) of the rod ``rod`` (the fields of OutlineArrays)
    at the load ratio ``ratio``; ``theta, x, y`` (N,): work arrays."""
    s, angle0, angle_per_load, x0, y0, radius, fibre_offset, fibre_side, tip_points = rod
    for k in range(s.shape[0]):
        theta[k] = angle0[k] + ratio * angle_per_load[k]
    _integrate_row(s, theta, x0, y0, x, y)
    _outline_row(x, y, theta, radius, fibre_offset, fibre_side, tip_points, outline)


@jit
def _outline_point_rates(
    s, angle_per_load, radius, fibre_offset, fibre_side, tip_points
):  # pragma: no cover - compiled
    """FreePart.outline_point_rates (mm per unit load ratio), compiled."""
    n = s.shape[0]
    m = 2 * n + tip_points
    rates = np.empty(m)
    fibre = 0.0
    for k in range(n):
        if k > 0:
            a0 = angle_per_load[k - 1]
            a1 = angle_per_load[k]
            fibre += (s[k] - s[k - 1]) * (0.44 * 0.5 * abs(a1 - a0) + 0.5 * abs(a1 + a0))
        a = abs(angle_per_load[k])
        rates[k] = fibre + abs(radius[k] - fibre_side * fibre_offset) * a
        rates[m - 1 - k] = fibre + abs(radius[k] + fibre_side * fibre_offset) * a
    tip = max(rates[n - 1], rates[n + tip_points])
    for i in range(tip_points):
        rates[n + i] = tip
    return rates


@jit
def outline_clearances(
    ratio,
    s,
    angle0,
    angle_per_load,
    x0,
    y0,
    radius,
    fibre_offset,
    fibre_side,
    tip_points,
    required,
    exact_all,
    infer,
    side,
    below_only,
    *walls,
):  # pragma: no cover - compiled
    """Per load ratio, the rod's outline and its clearance to each of ``walls`` (the
    fields of one wall tuple or of two, one after the other): :func:`_scan`, inferring
    rows by their side of ``side`` (``required`` for a plan's scan; with ``below_only``,
    the centred rule's scan near the largest clearance)."""
    tables, count = _walls_of(walls)
    rod = (s, angle0, angle_per_load, x0, y0, radius, fibre_offset, fibre_side, tip_points)
    return _scan(ratio, rod, required, exact_all, infer, tables, count, side, below_only)


@jit
def _scan(
    ratio, rod, required, exact_all, infer, tables, count, side, below_only
):  # pragma: no cover - compiled
    """Per load ratio, the rod's outline and its clearance to each of the first ``count``
    of ``tables``, without storing the outlines, exact where ``exact_all`` or within the
    table's error of ``required``; with ``infer``, a wall's row is skipped (given the
    value it is inferred from) while the change of the ratio since its last computed row
    is below that row's reach (:func:`_side_reach` of ``side``, with the outline points'
    speeds); then every row next to a change of the walls' joint side of ``side`` is
    computed. With ``below_only``, a wall clear of ``side`` is computed at every row and
    a row where one wall is proved below ``side`` is skipped for all (their smallest is
    below it whatever the others'; they hold their last computed values). Returns the
    clearances, which are exact and which computed, (W, P)."""
    s, _, angle_per_load, _, _, radius, fibre_offset, fibre_side, tip_points = rod
    n = s.shape[0]
    rows = ratio.shape[0]
    theta = np.empty(n)
    x = np.empty(n)
    y = np.empty(n)
    outline = np.empty((2 * n + tip_points, 2))
    values = np.empty(2 * n + tip_points)
    clearance = np.empty((count, rows))
    exact = np.zeros((count, rows), dtype=np.bool_)
    computed = np.zeros((count, rows), dtype=np.bool_)
    last = np.full(count, -1, dtype=np.intp)
    reach = np.zeros(count)
    skip = np.zeros(count, dtype=np.bool_)
    point_rate = np.full(2 * n + tip_points, np.inf)  # (inf: every row computed)
    if infer:
        point_rate = _outline_point_rates(
            s, angle_per_load, radius, fibre_offset, fibre_side, tip_points
        )
    for p in range(rows):
        wanted = False
        below = False
        for w in range(count):
            # (false for the first row, and without infer: a reach of inf / inf is nan,
            # and so is one of a row's room with required = -inf)
            skip[w] = infer and last[w] >= 0 and abs(ratio[p] - ratio[last[w]]) < reach[w]
            wanted = wanted or not skip[w]
            below = below or (below_only and skip[w] and clearance[w, last[w]] < side)
        if below:
            for w in range(count):
                clearance[w, p] = clearance[w, last[w]]
            continue
        if wanted:
            _outline_at(ratio[p], rod, theta, x, y, outline)
        for w in range(count):
            if skip[w]:
                # the exact clearance cannot have crossed required: the same side as
                # the last computed row
                clearance[w, p] = clearance[w, last[w]]
                continue
            value, is_exact, k = _row_clearance(outline, values, required, exact_all, tables[w])
            clearance[w, p] = value
            exact[w, p] = is_exact
            computed[w, p] = True
            last[w] = p
            reach[w] = (
                0.0
                if below_only and value >= side
                else _side_reach(values, value, is_exact, k, side, tables[w], point_rate)
            )
    # the rows next to a change of the joint side (where a plan reads the values)
    for p in range(rows):
        edge = p == 0 or p == rows - 1
        for q in (p - 1, p + 1):
            if not edge and 0 <= q < rows:
                for w in range(count):
                    if (clearance[w, p] >= side) != (clearance[w, q] >= side):
                        edge = True
        if not edge:
            continue
        drawn = False
        for w in range(count):
            if computed[w, p]:
                continue
            if not drawn:
                _outline_at(ratio[p], rod, theta, x, y, outline)
                drawn = True
            value, is_exact, _ = _row_clearance(outline, values, required, exact_all, tables[w])
            clearance[w, p] = value
            exact[w, p] = is_exact
            computed[w, p] = True
    return clearance, exact, computed


@jit
def outline_distances(
    ratio,
    s,
    angle0,
    angle_per_load,
    x0,
    y0,
    radius,
    fibre_offset,
    fibre_side,
    tip_points,
    *walls,
):  # pragma: no cover - compiled
    """The rod's fibre and outline at one load ratio, and every outline point's exact
    signed distance and foot arc length to each of ``walls`` (W, M)."""
    tables, count = _walls_of(walls)
    rod = (s, angle0, angle_per_load, x0, y0, radius, fibre_offset, fibre_side, tip_points)
    n = s.shape[0]
    m = 2 * n + tip_points
    theta = np.empty(n)
    x = np.empty(n)
    y = np.empty(n)
    outline = np.empty((m, 2))
    _outline_at(ratio, rod, theta, x, y, outline)
    signed = np.empty((count, m))
    foot = np.empty((count, m))
    for w in range(count):
        t = tables[w]
        _polyline_distances(
            outline,
            signed[w],
            foot[w],
            t[_VERTICES],
            t[_LOWER],
            t[_UPPER],
            t[_DEPTH],
            t[_LEAF_SIZE],
            t[_SEGMENTS],
            t[_SEGMENT_LENGTH2],
            t[_VERTEX_S],
            t[_FREE_SIDE],
            t[_STACK],
            t[_BOUND],
        )
    return x, y, outline, signed, foot


@jit
def fine_table(
    vertex,
    centre_vertex,
    origin,
    spacing,
    coarse,
    coarse_origin,
    coarse_spacing,
    band,
    s_lo,
    s_hi,
    vertices,
    segments,
    segment_length2,
    vertex_s,
    free_side,
):  # pragma: no cover - compiled
    nx, ny = vertex.shape
    values = np.empty((nx, ny))
    for i in range(nx):
        px = origin[0] + spacing * i
        for j in range(ny):
            py = origin[1] + spacing * j
            if vertex[i, j] >= 0:
                values[i, j] = _project_one(
                    px, py, vertex[i, j], vertices, segments, segment_length2, vertex_s, free_side
                )[0]
            else:
                values[i, j] = _bilinear_one(coarse, coarse_origin, coarse_spacing, px, py)[0]
    # the error at the centres of the cells within the band (their nearest vertices,
    # where within the band and a segment, in centre_vertex; a centre with none lies
    # farther than the band)
    largest = 0.0
    for i in range(nx - 1):
        for j in range(ny - 1):
            v = centre_vertex[i, j]
            if vertex[i, j] < 0 or v < 0:
                continue
            if min(abs(values[i, j]), abs(values[i + 1, j + 1])) >= band:
                continue
            cx = (origin[0] + spacing * i) + 0.5 * spacing
            cy = (origin[1] + spacing * j) + 0.5 * spacing
            exact, foot = _project_one(
                cx, cy, v, vertices, segments, segment_length2, vertex_s, free_side
            )
            if abs(exact) < band and s_lo < foot < s_hi:
                value = _bilinear_one(values, origin, spacing, cx, cy)[0]
                largest = max(largest, abs(value - exact))
    return values, largest
