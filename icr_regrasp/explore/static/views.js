// Two of the three linked SVG views: the object and grasp space (the switching graph: graph.js).
// Each view draws its static layers when a graph arrives (setData) and its overlay from
// the app's "display" description on every change (render).

import { arcPoints, cone, fmt, mod, nodeColour, pointAt, project } from "./geom.js";

const NS = "http://www.w3.org/2000/svg";

export function el(tag, attrs = {}, parent = null) {
  const e = document.createElementNS(NS, tag);
  for (const [k, v] of Object.entries(attrs)) if (v !== null && v !== undefined) e.setAttribute(k, v);
  if (parent) parent.appendChild(e);
  return e;
}

function clear(g) { while (g.firstChild) g.removeChild(g.firstChild); }

export function svgPoint(svg, evt) {
  const p = svg.createSVGPoint();
  p.x = evt.clientX; p.y = evt.clientY;
  return p.matrixTransform(svg.getScreenCTM().inverse());
}

const pathOf = (pts, close = false) =>
  pts.map((p, k) => `${k ? "L" : "M"}${p[0].toFixed(3)},${(-p[1]).toFixed(3)}`).join("") + (close ? "Z" : "");

// ================================================================== object view
export class ObjectView {
  constructor(svg, app) {
    this.svg = svg; this.app = app; this.S = null; this.drag = null;
    svg.addEventListener("pointermove", (e) => this.onMove(e));
    svg.addEventListener("pointerleave", () => { if (this.hover) clear(this.hover); });
    svg.addEventListener("pointerdown", (e) => this.onDown(e));
    svg.addEventListener("pointerup", (e) => this.onUp(e));
    svg.addEventListener("wheel", (e) => {
      if (!this.S) return;
      e.preventDefault();
      const p = svgPoint(svg, e);
      this.zoomAt(p.x, p.y, this.zoom * (e.deltaY < 0 ? 1.25 : 0.8));
    }, { passive: false });
    const reset = document.getElementById("object-reset");
    if (reset) reset.addEventListener("click", () => this.zoomAt(0, 0, 1));
  }

  setData(S) {
    this.S = S;
    const svg = this.svg;
    clear(svg);
    let [x0, y0, x1, y1] = S.bbox;
    for (const p of S.extra || []) {          // a planar hand's bases stay in view
      x0 = Math.min(x0, p[0]); x1 = Math.max(x1, p[0]); y0 = Math.min(y0, p[1]); y1 = Math.max(y1, p[1]);
    }
    const m = 0.14 * Math.hypot(x1 - x0, y1 - y0);
    this.home = [x0 - m, -y1 - m, x1 - x0 + 2 * m, y1 - y0 + 2 * m];
    this.box = this.home.slice(); this.zoom = 1; this.last = null;
    const reset = document.getElementById("object-reset");
    if (reset) reset.hidden = true;                 // a new shape starts unzoomed
    svg.setAttribute("viewBox", this.box.join(" "));
    this.U = Math.hypot(x1 - x0, y1 - y0) / 100;
    this.base = el("g", { id: "object-base" }, svg);
    this.drawBase();
    this.nodeArcs = el("g", { id: "object-node-arcs" }, svg);
    this.regions = el("g", { id: "object-regions" }, svg);
    this.cones = el("g", { id: "object-cones" }, svg);
    this.actions = el("g", { id: "object-actions" }, svg);
    this.handLayer = el("g", { id: "hand-layer" }, svg);   // the hand: reachable arcs, bases, links
    this.handReach = el("g", { id: "hand-reach" }, this.handLayer);
    this.handBases = el("g", { id: "hand-bases" }, this.handLayer);
    this.handLinks = el("g", { id: "hand-links" }, this.handLayer);
    this.fingers = el("g", { id: "object-fingers" }, svg);
    this.hover = el("g", { id: "object-hover" }, svg);
    this.drawLayer = el("g", { id: "object-draw" }, svg);
  }

  // sizes of marks in user units: the same on screen at every zoom
  get u() { return this.U / (this.zoom || 1); }

  drawBase() {
    const S = this.S, U = this.u;
    clear(this.base);
    el("path", { d: pathOf(S.V, true), class: "object", "stroke-width": 0.35 * U, id: "object-outline" }, this.base);
    if (S.n <= 400) {
      const r = 0.3 * U;
      const dots = S.V.map(([x, y]) => `M${x},${-y}m-${r},0a${r},${r} 0 1,0 ${2 * r},0a${r},${r} 0 1,0 -${2 * r},0`).join("");
      el("path", { d: dots, class: "vertex" }, this.base);
    }
    // u = 0 at v_0: a tick outside the object, along the outward bisector of its two normals
    const v0 = S.V[0], na = S.normals[S.n - 1], nb = S.normals[0];
    let ox = -(na[0] + nb[0]), oy = -(na[1] + nb[1]);
    const on = Math.hypot(ox, oy) || 1; ox /= on; oy /= on;
    const t = S.rails ? 6.5 : 3;             // past a hand's reach rails
    el("line", { x1: v0[0], y1: -v0[1], x2: v0[0] + t * U * ox, y2: -(v0[1] + t * U * oy),
                 stroke: "#555", "stroke-width": 0.3 * U }, this.base);
    el("text", { x: v0[0] + (t + 1) * U * ox, y: -(v0[1] + (t + 1) * U * oy), "font-size": 2.6 * U, class: "axis-label",
                 "text-anchor": ox > 0.3 ? "start" : ox < -0.3 ? "end" : "middle",
                 "dominant-baseline": "central" }, this.base).textContent = "u = 0";
  }

  zoomAt(x, y, z) {
    z = Math.min(200, Math.max(1, z));
    const [x0, y0, w, h] = this.box, k = this.zoom / z;
    this.box = z === 1 ? this.home.slice() : [x - (x - x0) * k, y - (y - y0) * k, w * k, h * k];
    this.zoom = z;
    this.svg.setAttribute("viewBox", this.box.join(" "));
    this.drawBase();
    this.drawHand();
    const reset = document.getElementById("object-reset");
    if (reset) { reset.hidden = z === 1; reset.textContent = `reset zoom (${z.toFixed(z < 10 ? 1 : 0)}×)`; }
    if (this.last) this.render(this.last);
  }

  render(d) {
    const S = this.S, U = this.u;
    if (!S) return;
    this.last = d;
    [this.regions, this.cones, this.actions, this.fingers].forEach(clear);
    for (const r of d.regions || []) {
      el("path", { d: pathOf(arcPoints(S, r.a, r.b)), class: `region f${r.id}`,
                   "stroke-width": 2.6 * U, "data-finger": r.id }, this.regions);
    }
    for (const a of d.actions || []) {
      const p = pointAt(S, a.u), q = pointAt(S, a.w);
      el("line", { x1: p[0], y1: -p[1], x2: q[0], y2: -q[1], "stroke-width": 0.4 * U,
                   class: `action ${a.ok ? "" : "bad"} ${a.cls || ""}` }, this.actions);
    }
    for (const f of d.fingers || []) {
      if (f.u === null || f.u === undefined) continue;
      if (!f.ghost) {
        const [p, a, b] = cone(S, f.u, 12 * U);
        el("path", { d: pathOf([p, a, b], true), class: `cone f${f.id}`, "stroke-width": 0.25 * U }, this.cones);
      }
      const p = pointAt(S, f.u);
      const c = el("circle", { cx: p[0], cy: -p[1], r: 1.6 * U, class: `finger f${f.id} ${f.ghost ? "ghost" : ""}`,
                               "stroke-width": 0.35 * U, "data-finger": f.id }, this.fingers);
      c.dataset.drag = f.drag || "";
      // the label sits outside the object, along the outward normal
      const [i] = edgeIndex(S, f.u);
      const nn = S.normals[i];
      const lo = S.rails ? 7.2 : 4.2;
      el("text", { x: p[0] - lo * U * nn[0] - 1.1 * U, y: -(p[1] - lo * U * nn[1]) + 1.1 * U,
                   "font-size": 3.2 * U, class: `finger-label f${f.id}` }, this.fingers).textContent = `${f.id}`;
    }
    this.renderLinks(d.links || []);
    this.renderDraw(d.drawing);
  }

  // The hand: each finger's reachable arcs as a rail just outside the boundary (finger 1
  // innermost), and a planar hand's bases.  The arcs are the server's boundary polylines.
  renderHand(hand) { this.hand = hand || null; this.drawHand(); }

  drawHand() {
    if (!this.handReach) return;
    clear(this.handReach); clear(this.handBases);
    const hand = this.hand, U = this.u, S = this.S;
    if (!hand) { clear(this.handLinks); return; }
    // each rail is the finger's arcs stroked wide, masked to a band at distance off outside the
    // boundary (the object and the inner part of the stroke cut away): exact at every corner
    const defs = el("defs", {}, this.handReach);
    const [hx, hy, hw, hh] = this.home, w = 0.95 * U;
    for (const fi of hand.fingers) {
      const f = fi.finger, off = (1.6 + 1.25 * (f - 1)) * U;
      const d = fi.polylines.map((pts) => pathOf(pts)).join("");
      if (!d) continue;
      const m = el("mask", { id: `reach-mask-${f}`, maskUnits: "userSpaceOnUse", x: hx - hw, y: hy - hh,
                             width: 3 * hw, height: 3 * hh }, defs);
      el("path", { d, fill: "none", stroke: "#fff", "stroke-width": 2 * (off + w / 2), "stroke-linejoin": "round" }, m);
      el("path", { d, fill: "none", stroke: "#000", "stroke-width": 2 * (off - w / 2), "stroke-linejoin": "round" }, m);
      el("path", { d: pathOf(S.V, true), fill: "#000" }, m);
      fi.polylines.forEach((pts, k) => {
        const [a, b] = fi.reach[k];
        el("path", { d: pathOf(pts), class: `reach f${f}`, "stroke-width": 2 * (off + w / 2),
                     mask: `url(#reach-mask-${f})`, "data-finger": f, "data-a": a, "data-b": b,
                     "data-offset": off }, this.handReach);
      });
    }
    for (const fi of hand.fingers) {
      if (!fi.base) continue;
      const [x, y] = fi.base, r = 1.7 * U;
      el("rect", { x: x - r, y: -y - r, width: 2 * r, height: 2 * r, class: `base f${fi.finger}`,
                   "stroke-width": 0.3 * U, "data-finger": fi.finger }, this.handBases);
      el("text", { x: x + 2.4 * U, y: -y + 1.1 * U, "font-size": 3 * U,
                   class: `finger-label f${fi.finger}` }, this.handBases).textContent = `base ${fi.finger}`;
    }
  }

  // links of a planar hand: base, joints and fingertip for each finger in contact
  renderLinks(links) {
    if (!this.handLinks) return;
    clear(this.handLinks);
    const U = this.u;
    for (const { finger, chain } of links) {
      if (!chain) continue;
      el("path", { d: pathOf(chain), class: `link f${finger}`, "stroke-width": 0.8 * U,
                   "data-finger": finger }, this.handLinks);
      chain.forEach((p, k) => {
        if (k === 0) return;
        const tip = k === chain.length - 1;
        el("circle", { cx: p[0], cy: -p[1], r: (tip ? 0.75 : 0.95) * U,
                       class: `${tip ? "tip" : "joint"} f${finger}`, "stroke-width": 0.3 * U,
                       "data-finger": finger }, this.handLinks);
      });
    }
  }

  renderDraw(pts) {
    clear(this.drawLayer);
    if (!pts) return;
    const U = this.u;
    if (pts.length > 1) el("path", { d: pathOf(pts, pts.length > 2), class: "draw-line", "stroke-width": 0.3 * U }, this.drawLayer);
    for (const p of pts) el("circle", { cx: p[0], cy: -p[1], r: 0.9 * U, class: "draw-pt" }, this.drawLayer);
  }

  showNodeArcs(arcs) {
    clear(this.nodeArcs);
    if (!arcs || !this.S) return;
    for (const [a, b] of arcs) {
      el("path", { d: pathOf(arcPoints(this.S, a, b)), class: "node-arc", "stroke-width": 1.1 * this.u }, this.nodeArcs);
    }
  }

  local(e) { const p = svgPoint(this.svg, e); return [p.x, -p.y]; }

  onMove(e) {
    if (!this.S || this.app.drawing) return;
    const [x, y] = this.local(e);
    const pr = project(this.S, x, y);
    if (this.drag) {
      this.app.dragFinger(this.drag, pr.u, false);
      return;
    }
    clear(this.hover);
    if (pr.dist > 8 * this.u) return;
    const U = this.u, S = this.S;
    const [p, a, b] = cone(S, pr.u, 12 * U);
    el("path", { d: pathOf([p, a, b], true), class: "cone", "stroke-width": 0.25 * U }, this.hover);
    const v = S.V[pr.edge], w = S.V[(pr.edge + 1) % S.n];
    el("line", { x1: v[0], y1: -v[1], x2: w[0], y2: -w[1], class: "edge-hl", "stroke-width": 0.7 * U }, this.hover);
    el("circle", { cx: pr.x, cy: -pr.y, r: 0.8 * U, class: "hover-pt" }, this.hover);
    this.app.hoverContact(pr);
  }

  onDown(e) {
    if (!this.S) return;
    const t = e.target;
    if (this.app.drawing) {
      this.app.addDrawVertex(this.local(e));
      return;
    }
    if (t.classList && t.classList.contains("finger") && t.dataset.drag) {
      this.drag = t.dataset.drag;
      this.svg.setPointerCapture(e.pointerId);
      e.preventDefault();
      return;
    }
    const [x, y] = this.local(e);
    const pr = project(this.S, x, y);
    if (pr.dist <= 8 * this.u) this.app.clickContact(pr.u);
  }

  onUp(e) {
    if (this.drag) {
      const [x, y] = this.local(e);
      this.app.dragFinger(this.drag, project(this.S, x, y).u, true);
      this.drag = null;
    }
  }
}

function edgeIndex(S, u) {
  const x = mod(u, S.L);
  let lo = 0, hi = S.n - 1;
  while (lo < hi) { const m = (lo + hi + 1) >> 1; if (S.cum[m] <= x) lo = m; else hi = m - 1; }
  return [lo];
}

// ================================================================== grasp space
export class SpaceView {
  constructor(svg, app) {
    this.svg = svg; this.app = app; this.L = null;
    svg.addEventListener("click", (e) => {
      if (!this.L) return;
      const [u, w] = this.local(e);
      if (u >= 0 && u < this.L && w >= 0 && w < this.L) this.app.setGrasp(u, w);
    });
    svg.addEventListener("mousemove", (e) => {
      if (!this.L) return;
      const [u, w] = this.local(e);
      const node = e.target.dataset ? e.target.dataset.node : undefined;
      this.app.hoverSpace(u, w, node === undefined ? null : Number(node));
    });
    svg.addEventListener("mouseleave", () => this.app.hoverSpace(null, null, null));
    // the wheel zooms about the cursor (small ICR squares become visible); "reset zoom" undoes it
    svg.addEventListener("wheel", (e) => {
      if (!this.L) return;
      e.preventDefault();
      const p = svgPoint(svg, e);
      this.zoomAt(p.x, p.y, this.zoom * (e.deltaY < 0 ? 1.25 : 0.8));
    }, { passive: false });
    const reset = document.getElementById("space-reset");
    if (reset) reset.addEventListener("click", () => this.zoomAt(0, 0, 1));
  }

  local(e) { const p = svgPoint(this.svg, e); return [p.x, this.L - p.y]; }

  zoomAt(x, y, z) {
    z = Math.min(500, Math.max(1, z));
    const [x0, y0, w] = this.box, k = this.zoom / z;
    this.box = z === 1 ? this.home.slice() : [x - (x - x0) * k, y - (y - y0) * k, w * k];
    this.zoom = z;
    this.applyZoom();
  }

  applyZoom() {
    const [x0, y0, w] = this.box, z = this.zoom;
    this.svg.setAttribute("viewBox", `${x0} ${y0} ${w} ${w}`);
    for (const t of this.labelEls) {
      t.setAttribute("font-size", this.labelSize / z);
      t.setAttribute("stroke-width", 0.5 * this.U / z);
    }
    this.placeLabels();
    const reset = document.getElementById("space-reset");
    if (reset) { reset.hidden = z === 1; reset.textContent = `reset zoom (${z.toFixed(z < 10 ? 1 : 0)}×)`; }
    if (this.last) this.render(this.last);
  }

  // pair: the finger pair [f, g] whose grasp space G_fg is shown (with a hand); u is f's position
  setData(data, pair = null) {
    const svg = this.svg, L = data.polygon.perimeter, U = L / 100;
    const hand = data.hand;
    this.L = L; this.U = U; this.pair = hand ? (pair || [1, 2]) : null;
    clear(svg);
    this.home = [-9 * U, -3 * U, 113 * U];
    this.box = this.home.slice(); this.zoom = 1; this.last = null;
    const reset = document.getElementById("space-reset");
    if (reset) reset.hidden = true;                 // a new graph starts unzoomed: no stale button
    svg.setAttribute("viewBox", `${-9 * U} ${-3 * U} ${113 * U} ${113 * U}`);
    const defs = el("defs", {}, svg);
    const cp = el("clipPath", { id: "torus-clip" }, defs);
    el("rect", { x: 0, y: 0, width: L, height: L }, cp);
    const hatch = el("pattern", { id: "removed-hatch", width: 2 * U, height: 2 * U,
                                  patternUnits: "userSpaceOnUse", patternTransform: "rotate(45)" }, defs);
    el("rect", { x: 0, y: 0, width: 2 * U, height: 2 * U, fill: "rgba(120, 126, 136, 0.16)" }, hatch);
    el("line", { x1: 0, y1: 0, x2: 0, y2: 2 * U, stroke: "rgba(90, 96, 106, 0.45)", "stroke-width": 0.5 * U }, hatch);
    el("rect", { x: 0, y: 0, width: L, height: L, class: "torus", "stroke-width": 1 }, svg);
    const S = this.app.shape;
    if (S.n <= 80) {
      const grid = S.cum.slice(1, -1).map((c) => `M${c},0V${L}M0,${L - c}H${L}`).join("");
      el("path", { d: grid, class: "grid", "stroke-width": 0.6 }, svg);
    }
    let P = data.geometry.pieces;
    if (hand) {
      // the unconstrained grasp set in grey, what the hand removes hatched, then G_fg by node
      el("path", { d: [...piecePaths(data.geometry.free_pieces, L).values()].join(""), class: "free-pieces",
                   id: "space-free" }, svg);
      this.drawRemoved(el("g", { id: "space-removed", "clip-path": "url(#torus-clip)" }, svg), hand, L);
      P = data.geometry.pairs.find((q) => q.pair[0] === this.pair[0] && q.pair[1] === this.pair[1]).pieces;
    }
    const per = piecePaths(P, L);
    this.pieces = el("g", { class: "pieces", id: "space-pieces" }, svg);
    this.nodePaths = new Map();
    for (const [v, d] of [...per.entries()].sort((a, b) => a[0] - b[0])) {
      // a stroke in the node's colour (1.2 screen pixels at any zoom) keeps thin slivers visible
      this.nodePaths.set(v, el("path", { d, fill: nodeColour(v), stroke: nodeColour(v), "data-node": v,
                                         "stroke-width": 1.2 }, this.pieces));
    }
    const labels = el("g", { id: "space-labels" }, svg);
    // a label on every node (at its label point, inside it), shown largest node first where
    // it overlaps no label shown before (placeLabels, again at every zoom); hover names the rest
    const nodes = data.geometry.nodes.filter((nd) => !hand || (nd.pair[0] === this.pair[0] && nd.pair[1] === this.pair[1]));
    const fs = nodes.length > 80 ? 2.0 * U : 2.6 * U;
    this.labelSize = fs; this.labelEls = [];
    for (const nd of [...nodes].sort((a, b) => b.area - a.area || a.id - b.id)) {
      const t = el("text", { x: nd.label[0], y: L - nd.label[1], "font-size": fs, "text-anchor": "middle",
                             "dominant-baseline": "central", class: "node-label", "stroke-width": 0.5 * U,
                             "data-node": nd.id }, labels);
      t.textContent = nd.id;
      this.labelEls.push(t);
    }
    this.placeLabels();
    const [fu, fw] = this.pair || [1, 2];
    const ax = el("g", { class: "axis-label", "font-size": 3.2 * U }, svg);
    // free fingers: the axes are the two grasping fingers, whichever they are (after a switch
    // the kept finger and the placed one); with a hand, the pair shown
    el("text", { x: L / 2, y: L + 6.5 * U, "text-anchor": "middle", id: "space-u-label" }, ax).textContent =
      hand ? `u: finger ${fu} (arc length) · grasp space G${fu}${fw} of the hand`
        : "u: one grasping finger (arc length)";
    el("text", { x: -5.5 * U, y: L / 2, "text-anchor": "middle", transform: `rotate(-90 ${-5.5 * U} ${L / 2})`,
                 id: "space-w-label" }, ax).textContent = hand ? `w: finger ${fw}` : "w: the other grasping finger";
    el("text", { x: 0, y: L + 3.5 * U, "text-anchor": "middle", "font-size": 2.4 * U }, ax).textContent = "0";
    el("text", { x: L, y: L + 3.5 * U, "text-anchor": "end", "font-size": 2.4 * U }, ax).textContent = `L = ${fmt(L, 5)}`;
    el("text", { x: -1.2 * U, y: 0.8 * U, "text-anchor": "end", "font-size": 2.4 * U }, ax).textContent = "L";
    this.overlay = el("g", { id: "space-overlay", "clip-path": "url(#torus-clip)" }, svg);
    this.markers = el("g", { id: "space-markers" }, svg);
    this.handLayer = el("g", { id: "space-hand-layer" }, svg);
  }

  // show each label (largest node first) unless its box overlaps one already shown
  placeLabels() {
    const shown = [], pad = 0.15 * this.labelSize / this.zoom;
    for (const t of this.labelEls) t.classList.remove("off");
    const boxes = this.labelEls.map((t) => t.getBBox());     // all reads after the writes
    this.labelEls.forEach((t, k) => {
      const b = boxes[k], box = [b.x - pad, b.y - pad, b.x + b.width + pad, b.y + b.height + pad];
      const hit = shown.some((q) => q[0] < box[2] && box[0] < q[2] && q[1] < box[3] && box[1] < q[3]);
      if (hit) t.classList.add("off"); else shown.push(box);
    });
    this.labelsShown = shown.length;
  }

  // what the hand removes from the pair's grasp space: u outside R_f, w outside R_g, and the
  // band |u - w|_circ < d (with its two corners across the seam)
  drawRemoved(g, hand, L) {
    const [f, h] = this.pair, d = hand.min_separation;
    const fu = hand.fingers[f - 1], fw = hand.fingers[h - 1];
    for (const [a, b] of fu.unreach) {
      el("rect", { x: a, y: 0, width: b - a, height: L, class: "removed reach", "data-finger": f, "data-a": a, "data-b": b }, g);
    }
    for (const [a, b] of fw.unreach) {
      el("rect", { x: 0, y: L - b, width: L, height: b - a, class: "removed reach", "data-finger": h, "data-a": a, "data-b": b }, g);
    }
    if (d > 0) {
      const pts = [[[0, 0], [d, 0], [L, L - d], [L, L], [L - d, L], [0, d]],
                   [[L - d, 0], [L, 0], [L, d]], [[0, L - d], [0, L], [d, L]]];
      for (const q of pts) {
        el("path", { d: q.map(([u, w], k) => `${k ? "L" : "M"}${u},${L - w}`).join("") + "Z",
                     class: "removed separation" }, g);
      }
    }
  }

  sameP(p) { return !this.pair || !p || (p[0] === this.pair[0] && p[1] === this.pair[1]); }

  highlight(node) {
    if (!this.pieces) return;
    this.pieces.classList.toggle("dim", node !== null && node !== undefined);
    for (const [v, p] of this.nodePaths) p.classList.toggle("hl", v === node);
  }

  // copies of a point shifted by multiples of L so that every copy near the square shows
  copies(u, w, r = 0) {
    const L = this.L, out = [];
    const u0 = mod(u, L), w0 = mod(w, L);
    for (const du of [-L, 0, L]) for (const dw of [-L, 0, L]) {
      const x = u0 + du, y = w0 + dw;
      if (x + r >= 0 && x - r <= L && y + r >= 0 && y - r <= L) out.push([x, y, du, dw]);
    }
    return out;
  }

  render(d) {
    if (!this.L) return;
    this.last = d;
    const L = this.L, U = this.U / this.zoom;     // marker sizes stay the same on screen
    clear(this.overlay); clear(this.markers);
    for (const t of d.trajectory || []) {
      if (!this.sameP(t.pair)) continue;
      // draw the unwrapped polyline with every shift that makes part of it visible
      const sh = [-2 * L, -L, 0, L, 2 * L];
      for (const du of sh) for (const dw of sh) {
        const pts = t.points.map(([a, b]) => [a + du, b + dw]);
        if (!pts.some(([a, b]) => a >= -1 && a <= L + 1 && b >= -1 && b <= L + 1)) continue;
        el("path", { d: pts.map(([a, b], k) => `${k ? "L" : "M"}${a},${L - b}`).join(""),
                     class: `trajectory ${t.jump ? "jump" : ""}`, "stroke-width": 0.35 * U }, this.overlay);
      }
    }
    for (const q of d.squares || []) {
      if (!this.sameP(q.pair)) continue;
      // a square smaller than a few pixels also gets a frame of fixed screen size around it
      const m = 1.2 * U / this.zoom;
      for (const [x, y] of this.copies(q.u, q.w, q.s)) {
        el("rect", { x: x - q.s, y: L - y - q.s, width: 2 * q.s, height: 2 * q.s,
                     class: `square ${q.cls || ""}`, "stroke-width": 0.25 * U / this.zoom }, this.overlay);
        if (q.s < m) {
          el("rect", { x: x - m, y: L - y - m, width: 2 * m, height: 2 * m,
                       class: `square-marker ${q.cls || ""}`, "stroke-width": 0.3 * U / this.zoom }, this.overlay);
        }
      }
    }
    for (const [key, p, fp] of [["start", d.start, d.startPair], ["goal", d.goal, d.goalPair]]) {
      if (!p || !this.sameP(fp)) continue;
      const x = mod(p[0], L), y = L - mod(p[1], L);
      el("circle", { cx: x, cy: y, r: 1.3 * U, class: `endpoint ${key}`, "stroke-width": 0.3 * U, id: `space-${key}` }, this.markers);
      el("text", { x: x + 1.8 * U, y: y - 1.2 * U, "font-size": 3 * U, class: `endpoint-label` }, this.markers).textContent = key === "start" ? "S" : "G";
    }
    if (d.point && this.sameP(d.point.pair)) {
      const x = mod(d.point.u, L), y = L - mod(d.point.w, L);
      if (d.mirror) {
        el("circle", { cx: mod(d.point.w, L), cy: L - mod(d.point.u, L), r: 0.8 * U, class: "marker mirror",
                       "stroke-width": 0.2 * U, id: "space-mirror" }, this.markers);
      }
      el("path", { d: `M${x - 2 * U},${y}H${x + 2 * U}M${x},${y - 2 * U}V${y + 2 * U}`, stroke: "#111",
                   "stroke-width": 0.3 * U }, this.markers);
      el("circle", { cx: x, cy: y, r: 0.9 * U, class: `marker ${d.point.ok ? "" : "bad"}`,
                     "stroke-width": 0.25 * U, id: "space-grasp" }, this.markers);
    }
  }
}

// SVG path data of pieces (flat arrays, base64 float32 coordinates), one string per node
// (all in one under the key -1 when the pieces carry no node)
function piecePaths(P, L) {
  const per = new Map();
  const raw = atob(P.coords), bytes = new Uint8Array(raw.length);
  for (let k = 0; k < raw.length; k++) bytes[k] = raw.charCodeAt(k);
  const xy = new Float32Array(bytes.buffer);       // little-endian float32 u, w pairs
  let off = 0;
  for (let k = 0; k < P.counts.length; k++) {
    const c = P.counts[k];
    let d = "";
    for (let j = 0; j < c; j++) {
      const x = xy[off + 2 * j], y = L - xy[off + 2 * j + 1];
      d += `${j ? "L" : "M"}${x.toFixed(3)},${y.toFixed(3)}`;
    }
    off += 2 * c;
    const v = P.node ? P.node[k] : -1;
    per.set(v, (per.get(v) || "") + d + "Z");
  }
  return per;
}
