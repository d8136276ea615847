"""The terrain as a planner sees it: the top surface of a received mesh under any (x, y), for
many points at once (numpy). Metres, world frame, z up."""

import numpy as np

# `TerrainTriangle.class` (docs/node-protocol.md): 0 usable, 1 excluded (steeper than
# atan(mu), away from base ground), 2 steep but kept near base ground.
EXCLUDED_STEEP = 1
# Points this close outside a triangle (barycentric units) still count as on it, so that
# points on shared edges are never lost between two triangles.
EDGE_SLACK = 1e-9


class Ground:
    """A mesh bucketed into square cells of its ground plan: each cell lists the triangles whose
    bounding boxes overlap it, padded to the longest list, so that a batch of points is looked
    up with array operations only."""

    def __init__(self, mesh):
        v = np.ctypeslib.as_array(mesh.vertices).view(np.float64).reshape(-1, 3)
        t = np.ctypeslib.as_array(mesh.triangles).view(np.uint32).reshape(-1, 4)
        self.tri, self.cls = t[:, :3].astype(np.int64), t[:, 3].copy()
        a, b, c = v[self.tri[:, 0]], v[self.tri[:, 1]], v[self.tri[:, 2]]
        normal = np.cross(b - a, c - a)
        normal[normal[:, 2] < 0] *= -1.0  # either winding; the normal points up
        up = normal[:, 2] > 1e-12  # vertical faces carry no top surface
        normal[~up] = (0.0, 0.0, 1.0)
        self.normal = normal / np.linalg.norm(normal, axis=1)[:, None]
        self.a, self.ab, self.ac = a[:, :2], (b - a)[:, :2], (c - a)[:, :2]
        self.det = np.where(up, self.ab[:, 0] * self.ac[:, 1] - self.ab[:, 1] * self.ac[:, 0], np.nan)
        self.az, self.dz = a[:, 2], np.stack([b[:, 2] - a[:, 2], c[:, 2] - a[:, 2]], axis=1)
        lo, hi = v[:, :2].min(axis=0), v[:, :2].max(axis=0)
        area = max(float(np.prod(hi - lo)), 1e-6)
        self.lo, self.cell = lo, max(np.sqrt(4.0 * area / len(self.tri)), 1e-3)
        self.shape = (np.floor((hi - lo) / self.cell).astype(int) + 1)
        self._bucket(np.minimum(np.minimum(a, b), c)[:, :2], np.maximum(np.maximum(a, b), c)[:, :2])

    def _bucket(self, tlo, thi):
        i0 = np.clip(((tlo - self.lo) / self.cell).astype(int), 0, self.shape - 1)
        i1 = np.clip(((thi - self.lo) / self.cell).astype(int), 0, self.shape - 1)
        cells, tris = [], []
        span = (i1 - i0).max(axis=0)
        for dx in range(span[0] + 1):
            for dy in range(span[1] + 1):
                ok = (i0[:, 0] + dx <= i1[:, 0]) & (i0[:, 1] + dy <= i1[:, 1])
                cells.append((i0[ok, 0] + dx) * self.shape[1] + i0[ok, 1] + dy)
                tris.append(np.nonzero(ok)[0])
        cells, tris = np.concatenate(cells), np.concatenate(tris)
        order = np.argsort(cells, kind="stable")
        cells, tris = cells[order], tris[order]
        counts = np.bincount(cells, minlength=self.shape[0] * self.shape[1])
        start = np.concatenate([[0], np.cumsum(counts)[:-1]])
        self.table = np.full((len(counts), max(int(counts.max()), 1)), -1, dtype=np.int64)
        self.table[cells, np.arange(len(cells)) - start[cells]] = tris

    def surface(self, xy):
        """For points `xy` (k x 2): the height of the top surface under each (nan outside the
        mesh), its unit normal (k x 3) and its triangle's class (-1 outside)."""
        xy = np.atleast_2d(np.asarray(xy, dtype=np.float64))
        ij = np.floor((xy - self.lo) / self.cell).astype(int)
        inside = np.all((ij >= 0) & (ij < self.shape), axis=1)
        cell = np.where(inside, ij[:, 0] * self.shape[1] + ij[:, 1], 0)
        cand = np.where(inside[:, None], self.table[cell], -1)
        t = np.maximum(cand, 0)
        d = xy[:, None, :] - self.a[t]
        u = (d[..., 0] * self.ac[t, 1] - d[..., 1] * self.ac[t, 0]) / self.det[t]
        w = (self.ab[t, 0] * d[..., 1] - self.ab[t, 1] * d[..., 0]) / self.det[t]
        on = (cand >= 0) & (u >= -EDGE_SLACK) & (w >= -EDGE_SLACK) & (u + w <= 1 + EDGE_SLACK)
        z = np.where(on, self.az[t] + u * self.dz[t, 0] + w * self.dz[t, 1], -np.inf)
        best = np.argmax(z, axis=1)
        tri = t[np.arange(len(xy)), best]
        found = on[np.arange(len(xy)), best]
        height = np.where(found, z[np.arange(len(xy)), best], np.nan)
        return height, self.normal[tri], np.where(found, self.cls[tri], -1)

    def height_above(self, points):
        """Height of each point (k x 3) above the surface under it, metres (nan outside)."""
        points = np.atleast_2d(points)
        return points[:, 2] - self.surface(points[:, :2])[0]
