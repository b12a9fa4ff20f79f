// Geometry of the polygon in arc length (u = 0 at v_0, counter-clockwise), for drawing.
// Every exact answer (force closure, nodes, ICR sizes, plans) comes from the server.

export function makeShape(polygon, halfAngleDeg) {
  const V = polygon.vertices, n = V.length, cum = polygon.cumulative, L = polygon.perimeter;
  const tangents = [], lens = [];
  for (let i = 0; i < n; i++) {
    const a = V[i], b = V[(i + 1) % n];
    const dx = b[0] - a[0], dy = b[1] - a[1], l = Math.hypot(dx, dy);
    tangents.push([dx / l, dy / l]); lens.push(l);
  }
  const normals = tangents.map(([tx, ty]) => [-ty, tx]);
  let xmin = Infinity, xmax = -Infinity, ymin = Infinity, ymax = -Infinity;
  for (const [x, y] of V) {
    xmin = Math.min(xmin, x); xmax = Math.max(xmax, x);
    ymin = Math.min(ymin, y); ymax = Math.max(ymax, y);
  }
  const diag = Math.hypot(xmax - xmin, ymax - ymin);
  return { name: polygon.name, V, n, cum, L, tangents, normals, lens,
           alpha: halfAngleDeg * Math.PI / 180, bbox: [xmin, ymin, xmax, ymax], diag };
}

export const mod = (x, L) => ((x % L) + L) % L;

export function edgeOf(S, u) {
  const x = mod(u, S.L);
  let lo = 0, hi = S.n - 1;
  while (lo < hi) {             // largest i with cum[i] <= x
    const mid = (lo + hi + 1) >> 1;
    if (S.cum[mid] <= x) lo = mid; else hi = mid - 1;
  }
  return [lo, x - S.cum[lo]];
}

export function pointAt(S, u) {
  const [i, s] = edgeOf(S, u);
  const v = S.V[i], t = S.tangents[i];
  return [v[0] + s * t[0], v[1] + s * t[1]];
}

// nearest boundary point to (x, y): {u, x, y, edge, dist}
export function project(S, x, y) {
  let best = null;
  for (let i = 0; i < S.n; i++) {
    const a = S.V[i], t = S.tangents[i], l = S.lens[i];
    let s = (x - a[0]) * t[0] + (y - a[1]) * t[1];
    s = Math.max(0, Math.min(l, s));
    const px = a[0] + s * t[0], py = a[1] + s * t[1];
    const d = Math.hypot(x - px, y - py);
    if (!best || d < best.dist) best = { u: mod(S.cum[i] + s, S.L), x: px, y: py, edge: i, dist: d };
  }
  return best;
}

// boundary points from arc length a to b (a <= b, unwrapped), with the vertices in between
export function arcPoints(S, a, b) {
  if (b - a >= S.L) { b = a + S.L; }
  const pts = [pointAt(S, a)];
  const k0 = Math.floor(a / S.L);
  for (let k = k0; k * S.L <= b; k++) {
    for (let i = 0; i <= S.n; i++) {
      const c = k * S.L + S.cum[i];
      if (c > a && c < b) pts.push(S.V[i % S.n]);
    }
  }
  pts.push(pointAt(S, b));
  return pts;
}

// the friction cone at arc length u: apex and the two edge rays (length r)
export function cone(S, u, r) {
  const [i] = edgeOf(S, u);
  const p = pointAt(S, u), nn = S.normals[i], t = S.tangents[i];
  const c = Math.cos(S.alpha), s = Math.sin(S.alpha);
  const r1 = [c * nn[0] + s * t[0], c * nn[1] + s * t[1]];
  const r2 = [c * nn[0] - s * t[0], c * nn[1] - s * t[1]];
  return [p, [p[0] + r * r1[0], p[1] + r * r1[1]], [p[0] + r * r2[0], p[1] + r * r2[1]]];
}

// a position along a polyline path (unwrapped coordinates) at fraction tau of its L1 length
export function alongPath(path, tau) {
  if (path.length === 1 || tau <= 0) return path[0].slice();
  const seg = [];
  let tot = 0;
  for (let k = 1; k < path.length; k++) {
    const d = Math.abs(path[k][0] - path[k - 1][0]) + Math.abs(path[k][1] - path[k - 1][1]);
    seg.push(d); tot += d;
  }
  if (tau >= 1 || tot === 0) return path[path.length - 1].slice();
  let want = tau * tot;
  for (let k = 0; k < seg.length; k++) {
    if (want <= seg[k] || k === seg.length - 1) {
      const f = seg[k] > 0 ? want / seg[k] : 1, a = path[k], b = path[k + 1];
      return [a[0] + f * (b[0] - a[0]), a[1] + f * (b[1] - a[1])];
    }
    want -= seg[k];
  }
  return path[path.length - 1].slice();
}

export function nodeColour(id) {
  return `hsl(${(id * 137.508) % 360}, 62%, ${id % 2 ? 58 : 66}%)`;
}

// x with d significant digits, trailing zeros after the decimal point dropped
export function fmt(x, d = 4) {
  if (x === null || x === undefined) return "–";
  const t = Number(x).toPrecision(d);
  return t.includes("e") || !t.includes(".") ? t : t.replace(/0+$/, "").replace(/\.$/, "");
}
