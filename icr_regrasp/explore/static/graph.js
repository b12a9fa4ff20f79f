// The switching graph view: each connected component laid out on its own (layout, below),
// the components packed in rows, largest first; a filter shows one component or
// the plan's nodes, and the view fits what it shows: node radius and labels follow the
// spacing of the shown nodes on screen.

import { nodeColour } from "./geom.js";
import { el } from "./views.js";

function clear(g) { while (g.firstChild) g.removeChild(g.firstChild); }

// on-screen sizes (pixels) of a node's radius and of a label's font
const R_PX = [2.5, 9], LABEL_PX = 7.5, MAX_LABELS = 250;

const FILTERS = {
  all: "all nodes",
  component: "the selected node's component",
  plan: "the plan's nodes",
};

export class GraphView {
  constructor(svg, app) {
    this.svg = svg; this.app = app; this.pos = null; this.key = null; this.last = {};
    this.filter = "all";
    const sel = document.getElementById("graph-filter");
    if (sel) {
      for (const [v, t] of Object.entries(FILTERS)) sel.appendChild(new Option(t, v));
      sel.addEventListener("change", () => { this.filter = sel.value; this.render(this.last); });
    }
    window.addEventListener("resize", () => { this.key = null; this.render(this.last); });
  }

  setData(data) {
    const svg = this.svg;
    clear(svg);
    this.data = data; this.key = null;
    const nodes = data.geometry.nodes, edges = data.geometry.edges, L = data.polygon.perimeter;
    this.pos = layout(nodes, edges, L);
    this.comp = new Map(nodes.map((nd) => [nd.id, nd.component]));
    const eg = el("g", { id: "graph-edges" }, svg);
    this.edgeEls = new Map();
    for (const e of edges) {
      const a = this.pos[e.a], b = this.pos[e.b];
      const cls = e.keep ? `keep k${e.keep}` : e.axes.length === 2 ? "uw" : e.axes[0];
      const ln = el("line", { x1: a[0], y1: a[1], x2: b[0], y2: b[1], class: `gedge ${cls}` }, eg);
      ln.dataset.a = e.a; ln.dataset.b = e.b;
      this.edgeEls.set(`${Math.min(e.a, e.b)}-${Math.max(e.a, e.b)}`, ln);
    }
    const ng = el("g", { id: "graph-nodes" }, svg);
    this.nodeEls = new Map();
    for (const nd of nodes) {
      const p = this.pos[nd.id];
      const c = el("circle", { cx: p[0], cy: p[1], r: 1, fill: nodeColour(nd.id), class: "gnode",
                               "data-node": nd.id, "data-component": nd.component }, ng);
      c.addEventListener("mouseenter", () => this.app.hoverNode(nd.id));
      c.addEventListener("mouseleave", () => this.app.hoverNode(null));
      c.addEventListener("click", () => this.app.setGrasp(nd.label[0], nd.label[1], false, nd.pair || null));
      const t = el("title", {}, c);
      t.textContent = `node ${nd.id}${nd.pair ? ` (fingers ${nd.pair[0]} and ${nd.pair[1]})` : ""}: ` +
        `${nd.num_pieces} pieces, degree ${nd.degree}, component ${nd.component}`;
      this.nodeEls.set(nd.id, c);
    }
    const lg = el("g", { id: "graph-labels" }, svg);
    this.labelEls = new Map();
    for (const nd of nodes) {
      const p = this.pos[nd.id];
      const t = el("text", { x: p[0], y: p[1], class: "glabel", "data-node": nd.id }, lg);
      t.textContent = nd.id;
      this.labelEls.set(nd.id, t);
    }
    this.base = `${nodes.length} nodes, ${edges.length} edges, ${data.summary.num_components} component(s) · ` +
      (data.hand ? "a node: a finger pair and a connected set of its grasp space; an edge: a switch " +
                   "keeping finger 1 (blue), 2 (orange) or 3 (green), the placed finger at least d from the released one"
                 : "an edge: the nodes' projections overlap on u (red), w (blue) or both (violet)");
    this.legend = this.base;
    this.render({});
  }

  // the nodes the filter shows (null: all) and a note on what is shown
  shown(d) {
    const n = this.nodeEls.size;
    if (this.filter === "component") {
      if (d.node === null || d.node === undefined || !this.comp.has(d.node)) {
        return [null, "no node selected (click one): all nodes shown"];
      }
      const c = this.comp.get(d.node);
      const vs = new Set([...this.comp].filter(([, k]) => k === c).map(([v]) => v));
      return [vs, `component ${c} of node ${d.node}: ${vs.size} of ${n} nodes shown`];
    }
    if (this.filter === "plan") {
      const route = (d.route || []).filter((v) => this.comp.has(v));
      if (!route.length) return [null, "no plan yet: all nodes shown"];
      const vs = new Set(route);
      return [vs, `the plan's ${vs.size} nodes of ${n} shown`];
    }
    return [null, ""];
  }

  // the view box around the shown nodes, and radius, labels and edges for their spacing
  fit(vs) {
    const ids = vs ? [...vs] : [...this.nodeEls.keys()];
    const P = ids.map((v) => this.pos[v]);
    let x0 = Infinity, y0 = Infinity, x1 = -Infinity, y1 = -Infinity;
    for (const [x, y] of P) { x0 = Math.min(x0, x); x1 = Math.max(x1, x); y0 = Math.min(y0, y); y1 = Math.max(y1, y); }
    if (!P.length) { x0 = y0 = 0; x1 = y1 = 100; }
    const side = Math.max(x1 - x0, y1 - y0, 12), m = 0.04 * side + 1;
    const cx = (x0 + x1) / 2, cy = (y0 + y1) / 2, s = side + 2 * m;
    this.box = [cx - s / 2, cy - s / 2, s, s];
    this.svg.setAttribute("viewBox", this.box.map((v) => v.toFixed(3)).join(" "));
    const rect = this.svg.getBoundingClientRect();
    const ppu = Math.max(1e-6, Math.min(rect.width || 400, rect.height || 400) / s);   // pixels per unit
    // the radius: 0.45 of the median nearest-neighbour distance, within a few pixels on screen
    const nn = nearest(P);
    const typical = nn.length ? nn.sort((a, b) => a - b)[Math.floor(0.5 * (nn.length - 1))] : s;
    const r = Math.min(R_PX[1] / ppu, Math.max(R_PX[0] / ppu, 0.45 * typical));
    this.r = r; this.ppu = ppu;
    for (const [v, c] of this.nodeEls) {
      const on = !vs || vs.has(v);
      c.classList.toggle("off", !on);
      c.setAttribute("stroke-width", (0.25 * r).toFixed(4));
    }
    this.placeLabels(ids, r, ppu);
    for (const ln of this.edgeEls.values()) {
      ln.classList.toggle("off", !!vs && !(vs.has(Number(ln.dataset.a)) && vs.has(Number(ln.dataset.b))));
    }
  }

  // labels of the shown nodes, highest degree first, each where its box overlaps no label
  // placed before: in its node when the node is large enough on screen to hold it, else
  // beside it at a legible size (up to MAX_LABELS nodes shown; hover names the rest)
  placeLabels(ids, r, ppu) {
    const on = new Set(ids.length <= MAX_LABELS || 1.05 * r * ppu >= LABEL_PX ? ids : []);
    const fs = Math.max(1.05 * r, LABEL_PX / ppu), inside = 1.05 * r * ppu >= LABEL_PX;
    const deg = new Map(this.data.geometry.nodes.map((nd) => [nd.id, nd.degree]));
    const order = [...on].sort((a, b) => deg.get(b) - deg.get(a) || a - b);
    for (const [v, t] of this.labelEls) if (!on.has(v)) t.classList.add("off");
    for (const v of order) {           // all writes first, then all reads: one layout
      const t = this.labelEls.get(v), [x, y] = this.pos[v];
      t.classList.remove("off");
      t.setAttribute("font-size", (fs * (inside && String(v).length > 2 ? 0.8 : 1)).toFixed(4));
      t.setAttribute("x", (inside ? x : x + 1.2 * r).toFixed(4));
      t.setAttribute("y", (inside ? y : y - 1.1 * r).toFixed(4));
      t.setAttribute("text-anchor", inside ? "middle" : "start");
      t.setAttribute("stroke-width", (0.22 * fs).toFixed(4));
    }
    const boxes = order.map((v) => { const b = this.labelEls.get(v).getBBox(); return [b.x, b.y, b.x + b.width, b.y + b.height]; });
    const placed = [], hidden = [];
    order.forEach((v, k) => {
      const box = boxes[k];
      if (placed.some((q) => q[0] < box[2] && box[0] < q[2] && q[1] < box[3] && box[1] < q[3])) hidden.push(v);
      else placed.push(box);
    });
    for (const v of hidden) this.labelEls.get(v).classList.add("off");
    this.labelsShown = placed.length;
  }

  render(d) {
    if (!this.nodeEls) return;
    this.last = d || {};
    d = this.last;
    const [vs, note] = this.shown(d);
    const key = `${this.filter}:${vs ? [...vs].sort((a, b) => a - b).join(",") : "all"}`;
    if (key !== this.key) { this.key = key; this.fit(vs); }
    this.visible = vs ? vs.size : this.nodeEls.size;
    this.legend = note ? `${note} · ${this.base}` : this.base;
    const info = document.getElementById("graph-info");
    if (info && (d.hover === null || d.hover === undefined)) info.textContent = this.legend;
    const route = new Set(d.route || []);
    for (const [v, c] of this.nodeEls) {
      c.classList.toggle("cur", v === d.node);
      c.classList.toggle("route", route.has(v));
      c.classList.toggle("hl", v === d.hover);
      c.setAttribute("r", (v === d.node || v === d.hover ? this.r * 1.5 : this.r).toFixed(4));
    }
    const redges = new Set();
    const rr = d.route || [];
    for (let k = 1; k < rr.length; k++) redges.add(`${Math.min(rr[k - 1], rr[k])}-${Math.max(rr[k - 1], rr[k])}`);
    for (const [key2, e] of this.edgeEls) e.classList.toggle("route", redges.has(key2));
  }

  // [component, [x0, y0, x1, y1]] of the shown nodes' centres in view units (for scripts and tests)
  componentBoxes() {
    const out = new Map();
    for (const [v, c] of this.nodeEls) {
      if (c.classList.contains("off")) continue;
      const k = this.comp.get(v), [x, y] = this.pos[v];
      const b = out.get(k) || [Infinity, Infinity, -Infinity, -Infinity];
      out.set(k, [Math.min(b[0], x), Math.min(b[1], y), Math.max(b[2], x), Math.max(b[3], y)]);
    }
    return [...out.entries()];
  }
}

// each point's distance to its nearest other point (all pairs: a few hundred nodes take ~1 ms)
function nearest(P) {
  const n = P.length;
  if (n < 2) return [];
  const out = new Array(n).fill(Infinity);
  for (let i = 0; i < n; i++) {
    for (let j = i + 1; j < n; j++) {
      const d = Math.hypot(P[i][0] - P[j][0], P[i][1] - P[j][1]);
      if (d < out[i]) out[i] = d;
      if (d < out[j]) out[j] = d;
    }
  }
  return out;
}

// A deterministic force-directed layout (Fruchterman–Reingold) of each component, started
// from the nodes' places in grasp space; the components are packed in rows, larger first.
function layout(nodes, edges, L) {
  const comps = new Map();
  for (const nd of nodes) {
    if (!comps.has(nd.component)) comps.set(nd.component, []);
    comps.get(nd.component).push(nd);
  }
  const groups = [...comps.values()].sort((a, b) => b.length - a.length || a[0].id - b[0].id);
  const boxes = groups.map((g) => {
    const ids = new Set(g.map((nd) => nd.id));
    const es = edges.filter((e) => ids.has(e.a) && ids.has(e.b));
    return { nodes: g, pos: relax(g, es, L), size: Math.sqrt(g.length) };
  });
  // rows of boxes whose side grows like sqrt(#nodes)
  const total = boxes.reduce((s, b) => s + b.size * b.size, 0);
  const width = Math.max(boxes[0] ? boxes[0].size : 1, Math.sqrt(total) * 1.15);
  let x = 0, y = 0, rowH = 0;
  const placed = [];
  for (const b of boxes) {
    if (x > 0 && x + b.size > width + 1e-9) { x = 0; y += rowH; rowH = 0; }
    placed.push([b, x, y]); x += b.size; rowH = Math.max(rowH, b.size);
  }
  const H = y + rowH, W = Math.max(...placed.map(([b, bx]) => bx + b.size));
  const sc = 100 / Math.max(W, H);
  const offx = (100 - sc * W) / 2, offy = (100 - sc * H) / 2;
  const pos = {};
  for (const [b, bx, by] of placed) {
    const pad = b.nodes.length === 1 ? 0.5 : 0.08;
    for (const nd of b.nodes) {
      const [px, py] = b.pos.get(nd.id);
      pos[nd.id] = [offx + sc * (bx + b.size * (pad + (1 - 2 * pad) * px)),
                    offy + sc * (by + b.size * (pad + (1 - 2 * pad) * py))];
    }
  }
  return pos;
}

// positions in [0, 1]² of one component's nodes
function relax(nodes, edges, L) {
  const n = nodes.length;
  const idx = new Map(nodes.map((nd, k) => [nd.id, k]));
  const x = new Float64Array(n), y = new Float64Array(n);
  nodes.forEach((nd, k) => { x[k] = nd.label[0] / L; y[k] = 1 - nd.label[1] / L; });
  const out = new Map();
  if (n === 1) { out.set(nodes[0].id, [0.5, 0.5]); return out; }
  const E = edges.map((e) => [idx.get(e.a), idx.get(e.b)]);
  const kk = Math.sqrt(1 / n), iters = n > 300 ? 120 : 250;
  const dx = new Float64Array(n), dy = new Float64Array(n);
  let temp = 0.1;
  for (let it = 0; it < iters; it++) {
    dx.fill(0); dy.fill(0);
    for (let i = 0; i < n; i++) {
      for (let j = i + 1; j < n; j++) {
        let ex = x[i] - x[j], ey = y[i] - y[j];
        let d2 = ex * ex + ey * ey;
        if (d2 < 1e-12) { ex = 1e-3 * ((i * 7 + j) % 5 - 2); ey = 1e-3; d2 = ex * ex + ey * ey; }
        const f = (kk * kk) / d2;
        dx[i] += ex * f; dy[i] += ey * f; dx[j] -= ex * f; dy[j] -= ey * f;
      }
      dx[i] += (0.5 - x[i]) * 0.3 * kk; dy[i] += (0.5 - y[i]) * 0.3 * kk;   // a weak pull inward
    }
    for (const [a, b] of E) {
      const ex = x[a] - x[b], ey = y[a] - y[b];
      const d = Math.sqrt(ex * ex + ey * ey) + 1e-9, f = d / kk;
      dx[a] -= ex * f; dy[a] -= ey * f; dx[b] += ex * f; dy[b] += ey * f;
    }
    for (let i = 0; i < n; i++) {
      const d = Math.sqrt(dx[i] * dx[i] + dy[i] * dy[i]) + 1e-12, s = Math.min(d, temp) / d;
      x[i] += dx[i] * s; y[i] += dy[i] * s;
    }
    temp *= 0.985;
  }
  let x0 = Infinity, x1 = -Infinity, y0 = Infinity, y1 = -Infinity;
  for (let i = 0; i < n; i++) { x0 = Math.min(x0, x[i]); x1 = Math.max(x1, x[i]); y0 = Math.min(y0, y[i]); y1 = Math.max(y1, y[i]); }
  const sc = 1 / Math.max(x1 - x0, y1 - y0, 1e-9);
  const ox = (1 - sc * (x1 - x0)) / 2, oy = (1 - sc * (y1 - y0)) / 2;
  nodes.forEach((nd, k) => out.set(nd.id, [ox + sc * (x[k] - x0), oy + sc * (y[k] - y0)]));
  return out;
}
