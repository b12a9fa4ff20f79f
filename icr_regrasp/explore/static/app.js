// icr-regrasp explore: the page's state, its controls, the plan panel and the playback.

import { call } from "./api.js";
import { alongPath, fmt, makeShape, mod } from "./geom.js";
import { GraphView, ObjectView, SpaceView } from "./views.js";

const $ = (id) => document.getElementById(id);

class App {
  constructor() {
    this.info = null; this.data = null; this.shape = null; this.angle = 20;
    this.grasp = null;          // {u, w, answer}
    this.pendingFirst = null;   // first click of a two-click grasp
    this.start = null; this.goal = null;
    this.plan = null; this.pos = 0; this.tau = 1; this.playing = null;
    this.hover = null; this.drawing = null;
    this.graspSeq = 0;
    this.object = new ObjectView($("object-view"), this);
    this.space = new SpaceView($("space-view"), this);
    this.graph = new GraphView($("graph-view"), this);
    this.wire();
  }

  // ------------------------------------------------------------ messages
  say(text, error = false) {
    const m = $("message");
    m.textContent = text || "";
    m.className = error ? "error" : "";
  }
  fail(e) { this.say(`${e.kind}: ${e.message}`, true); }

  // ------------------------------------------------------------ loading
  async boot() {
    try {
      this.info = await call("info");
      const sel = $("builtin");
      sel.appendChild(new Option("(loaded shape)", ""));
      for (const b of this.info.builtins) sel.appendChild(new Option(b, b));
      this.angle = this.info.default.half_angle_deg;
      $("angle").value = this.angle; $("angle-value").textContent = `${this.angle}°`;
      await this.load({ shape_id: this.info.default.shape_id });
      document.body.dataset.ready = "1";
    } catch (e) { this.fail(e); document.body.dataset.ready = "error"; }
  }

  async load(spec, keepGrasps = false) {
    const body = Object.assign({ half_angle_deg: this.angle }, spec);
    const data = await call("graph", body);
    this.data = data; this.shapeId = data.shape_id;
    this.angle = data.half_angle_deg;
    this.shape = makeShape(data.polygon, this.angle);
    const sel = $("builtin");
    sel.value = this.info.builtins.includes(data.polygon.name) ? data.polygon.name : "";
    this.object.setData(this.shape); this.space.setData(data); this.graph.setData(data);
    this.object.renderHand(data.hand); this.space.renderHand(data.hand);
    const s = data.summary;
    $("summary").textContent = `${data.polygon.name}: ${s.n} edges, perimeter L = ${fmt(data.polygon.perimeter, 6)}, ` +
      `half-angle ${data.half_angle_deg}° · ${s.num_pieces} pieces, ${s.num_nodes} nodes, ${s.num_edges} switching edges, ` +
      `${s.num_components} component(s) · built in ${(1e3 * (s.time_nodes + s.time_edges)).toFixed(1)} ms`;
    this.clearPlan();
    if (!keepGrasps) { this.grasp = null; this.start = null; this.goal = null; this.pendingFirst = null; }
    this.showEndpoints();
    if (this.grasp) await this.setGrasp(this.grasp.u, this.grasp.w);
    else this.refresh();
  }

  async loadGuarded(spec, keep = false, okText = null) {
    try { await this.load(spec, keep); this.say(okText || ""); } catch (e) { this.fail(e); }
  }

  // ------------------------------------------------------------ grasps
  async setGrasp(u, w, quiet = false) {
    if (this.plan && !quiet) this.stopPlayback();
    const seq = ++this.graspSeq;
    this.grasp = { u: mod(u, this.shape.L), w: mod(w, this.shape.L), answer: this.grasp && quiet ? this.grasp.answer : null };
    this.pendingFirst = null;
    if (!quiet) this.viewGrasp();
    this.refresh();
    try {
      const a = await call("grasp", { shape_id: this.shapeId, half_angle_deg: this.angle, u, w }, { quiet });
      if (seq !== this.graspSeq) return;       // a newer grasp was asked for meanwhile
      this.grasp.answer = a;
      this.refresh();
    } catch (e) { this.fail(e); }
  }

  clickContact(u) {
    if (this.plan && this.viewing) this.viewGrasp();
    if (this.pendingFirst === null) {
      this.pendingFirst = u; this.grasp = null;
      this.say("finger 1 placed; click a second boundary point for finger 2");
      this.refresh();
    } else {
      const first = this.pendingFirst;
      this.say("");
      this.setGrasp(first, u);
    }
  }

  dragFinger(which, u, done) {
    if (!this.grasp) return;
    const g = this.grasp;
    const nu = which === "1" ? u : g.u, nw = which === "2" ? u : g.w;
    const now = performance.now();
    if (done || !this.lastDrag || now - this.lastDrag > 40) {
      this.lastDrag = now;
      this.setGrasp(nu, nw, !done);
    } else {
      this.grasp = Object.assign({}, g, { u: nu, w: nw });
      this.refresh();
    }
  }

  hoverContact(pr) {
    const i = pr.edge, s = pr.u - this.shape.cum[i];
    this.contactText = `hover: edge ${i} at ${fmt(s / this.shape.lens[i], 3)}, u = ${fmt(pr.u, 5)}`;
    this.showInfo();
  }

  hoverSpace(u, w, node) {
    this.spaceText = u === null ? "" : `(u, w) = (${fmt(u, 5)}, ${fmt(w, 5)})` + (node === null ? "" : ` · node ${node}`);
    this.showInfo();
  }

  hoverNode(v) {
    this.hover = v;
    this.space.highlight(v);
    const nd = v === null ? null : this.data.geometry.nodes[v];
    this.object.showNodeArcs(nd ? nd.u_arcs : null);
    $("graph-info").textContent = nd
      ? `node ${v}: ${nd.num_pieces} pieces, area ${fmt(nd.area)}, degree ${nd.degree}, component ${nd.component}` +
        `${nd.wraps ? ", winds around the torus" : ""}; violet arcs on the object: where finger 1 can be (u projection)`
      : this.graph.legend;
    this.refresh();
  }

  // ------------------------------------------------------------ drawing a polygon
  startDrawing() { this.drawing = []; $("draw-tools").hidden = false; $("draw").classList.add("on");
    $("object-view").classList.add("drawing");
    this.say("click the vertices of a simple polygon in the object view, then finish"); this.refresh(); }
  addDrawVertex(p) { this.drawing.push(p); this.refresh(); }
  stopDrawing() { this.drawing = null; $("draw-tools").hidden = true; $("draw").classList.remove("on");
    $("object-view").classList.remove("drawing"); this.refresh(); }
  async finishDrawing() {
    const v = this.drawing || [];
    if (v.length < 3) { this.say("a polygon needs at least 3 vertices", true); return; }
    this.stopDrawing();
    await this.loadGuarded({ shape: { vertices: v, name: "drawn" } }, false, `drew a polygon with ${v.length} vertices`);
  }

  // ------------------------------------------------------------ plans
  showEndpoints() {
    const t = (p) => p ? `(${fmt(p[0], 5)}, ${fmt(p[1], 5)})` : "–";
    $("start-value").textContent = t(this.start); $("goal-value").textContent = t(this.goal);
  }

  setEndpoint(which) {
    if (!this.grasp) { this.say("set a grasp first: click two boundary points or a point of grasp space", true); return; }
    const a = this.grasp.answer;
    if (a && !a.force_closure) { this.say(`the ${which} must be force closure: ${a.message}`, true); return; }
    this[which] = [this.grasp.u, this.grasp.w];
    this.showEndpoints(); this.refresh();
  }

  async example() {
    try {
      const q = await call("example", { shape_id: this.shapeId, half_angle_deg: this.angle });
      if (!q.start) { this.say("no two grasps of this shape are joined by a switch", true); return; }
      this.start = q.start; this.goal = q.goal; this.showEndpoints();
      await this.setGrasp(q.start[0], q.start[1]);
    } catch (e) { this.fail(e); }
  }

  async requestPlan() {
    if (!this.start || !this.goal) { this.say("pick a start and a goal first (start ← grasp, goal ← grasp)", true); return; }
    const objective = document.querySelector("input[name=objective]:checked").value;
    this.clearPlan();
    $("plan-steps").textContent = objective === "robust" ? "planning (robust: exact switch margins, may take a few seconds)…" : "planning…";
    try {
      const a = await call("plan", { shape_id: this.shapeId, half_angle_deg: this.angle,
                                     start: this.start, goal: this.goal, objective });
      this.plan = a; this.pos = 0; this.tau = 1;
      this.buildStates();
      const v = $("verdict");
      v.className = a.check.ok ? "ok" : "bad";
      v.textContent = `independent check: ${a.check.text}`;
      const blob = new Blob([JSON.stringify(a.plan, null, 1)], { type: "application/json" });
      const dl = $("download");
      if (this.blobUrl) URL.revokeObjectURL(this.blobUrl);
      this.blobUrl = URL.createObjectURL(blob);
      dl.href = this.blobUrl; dl.hidden = false;
      dl.download = `${this.data.polygon.name}-plan.json`;
      this.say(`plan: ${a.num_switches} switch(es), planned in ${(1e3 * a.seconds.plan).toFixed(0)} ms` +
               (a.plan.robustness !== null ? `, robustness ${fmt(a.plan.robustness)}` : ""));
      this.viewing = true;
      this.showPlanText(); this.refresh();
    } catch (e) { $("plan-steps").textContent = ""; this.fail(e); }
  }

  clearPlan() {
    this.stopPlayback();
    this.plan = null; this.viewing = false;
    $("verdict").textContent = ""; $("verdict").className = "";
    $("plan-steps").textContent = ""; $("download").hidden = true;
    $("step-label").textContent = "no plan";
  }

  buildStates() {
    const p = this.plan.plan;
    this.states = [{ 1: p.start["1"], 2: p.start["2"], 3: null }];
    for (const m of this.plan.moments) this.states.push({ 1: m.fingers["1"], 2: m.fingers["2"], 3: m.fingers["3"] });
  }

  showPlanText() {
    const pre = $("plan-steps");
    const lines = this.plan.text.split("\n");
    pre.textContent = "";
    let step = -1;
    const cur = this.pos;
    for (const line of lines) {
      const m = line.match(/^\s*(\d+)\. /);
      if (m) step = Number(m[1]);
      else if (line.startsWith("goal") || line.startsWith("start")) step = -1;
      const span = document.createElement("span");
      span.textContent = line + "\n";
      if (step === cur && cur > 0) span.className = "cur";
      if (m) span.dataset.step = m[1];
      pre.appendChild(span);
    }
    const n = this.plan.plan.steps.length;
    const st = cur > 0 ? this.plan.plan.steps[cur - 1] : null;
    $("step-label").textContent = cur === 0 ? `start (${n} steps)` :
      `step ${cur} / ${n}: ${st.kind === "align" ? "align" : "switch (three fingers in contact)"}`;
    const hl = pre.querySelector(".cur");
    if (hl) hl.scrollIntoView({ block: "nearest" });
  }

  go(pos, tau = 1) {
    if (!this.plan) return;
    const n = this.plan.plan.steps.length;
    this.pos = Math.max(0, Math.min(n, pos)); this.tau = tau; this.viewing = true;
    this.showPlanText(); this.refresh();
  }

  stopPlayback() { if (this.playing) { cancelAnimationFrame(this.playing); this.playing = null; $("play").textContent = "play"; } }

  play() {
    if (!this.plan) return;
    if (this.playing) { this.stopPlayback(); return; }
    const steps = this.plan.plan.steps;
    if (this.pos >= steps.length) this.go(0);
    $("play").textContent = "pause";
    let k = this.pos + 1, t0 = performance.now();
    const tick = (now) => {
      if (k > steps.length) { this.stopPlayback(); return; }
      const dur = steps[k - 1].kind === "align" ? 1400 : 1100;
      const tau = Math.min(1, (now - t0) / dur);
      this.go(k, steps[k - 1].kind === "align" ? tau : 1);
      if (tau >= 1) { k += 1; t0 = now; }
      this.playing = requestAnimationFrame(tick);
    };
    this.playing = requestAnimationFrame(tick);
  }

  viewGrasp() { this.viewing = false; this.refresh(); }

  // ------------------------------------------------------------ what the views show
  display() {
    const d = { fingers: [], actions: [], regions: [], squares: [], trajectory: [],
                start: this.start, goal: this.goal, drawing: this.drawing, point: null, route: [] };
    if (this.drawing) return d;                 // only the polygon being drawn
    if (this.plan) d.trajectory = this.trajectory();
    if (this.plan && this.viewing) { this.planDisplay(d); return d; }
    if (this.pendingFirst !== null) d.fingers.push({ id: 1, u: this.pendingFirst });
    const g = this.grasp;
    if (g) {
      const a = g.answer, ok = a ? a.force_closure : true;
      d.fingers.push({ id: 1, u: g.u, drag: "1" }, { id: 2, u: g.w, drag: "2" });
      d.actions.push({ u: g.u, w: g.w, ok });
      d.point = { u: g.u, w: g.w, ok };
      d.mirror = true;
      d.node = a ? a.node : null;
      if (a && a.force_closure && Math.abs(a.u - g.u) < 1e-9 && Math.abs(a.w - g.w) < 1e-9) {
        const s = a.icr_size;
        d.regions.push({ id: 1, a: g.u - s, b: g.u + s }, { id: 2, a: g.w - s, b: g.w + s });
        d.squares.push({ u: g.u, w: g.w, s });
      }
    }
    return d;
  }

  planDisplay(d) {
    const P = this.plan.plan, steps = P.steps, k = this.pos;
    d.route = this.planRoute();
    if (k === 0) {
      const s = this.states[0];
      d.fingers.push({ id: 1, u: s[1] }, { id: 2, u: s[2] });
      d.actions.push({ u: s[1], w: s[2], ok: true });
      d.point = { u: s[1], w: s[2], ok: true };
      return;
    }
    const st = steps[k - 1], m = this.plan.moments[k - 1];
    if (st.kind === "align") {
      const [f, g] = st.fingers;
      const [xf, xg] = alongPath(st.path, this.tau);
      d.fingers.push({ id: f, u: xf }, { id: g, u: xg });
      for (const h of [1, 2, 3]) if (h !== f && h !== g) d.fingers.push({ id: h, u: null });
      d.actions.push({ u: xf, w: xg, ok: true });
      d.point = { u: xf, w: xg, ok: true };
      const c = st.clearance;
      if (c) {
        d.regions.push({ id: f, a: xf - c, b: xf + c }, { id: g, a: xg - c, b: xg + c });
        d.squares.push({ u: xf, w: xg, s: c, cls: "clear" });
      }
    } else {
      const kp = st.keep, rl = st.release, pl = st.place;
      const c = m.keep_at, xr = m.release_at, xp = m.place_at;
      d.fingers.push({ id: kp, u: c }, { id: rl, u: xr }, { id: pl, u: xp });
      d.actions.push({ u: c, w: xr, ok: true, cls: "old" }, { u: c, w: xp, ok: true });
      let s0 = m.size_before, s1 = m.size_after;
      if (st.squares) { s0 = st.squares[0][2]; s1 = st.squares[1][2]; }
      const s = Math.min(s0, s1);
      d.regions.push({ id: kp, a: c - s, b: c + s }, { id: rl, a: xr - s0, b: xr + s0 }, { id: pl, a: xp - s1, b: xp + s1 });
      d.squares.push({ u: c, w: xr, s: s0 }, { u: c, w: xp, s: s1, cls: "after" });
      d.point = { u: c, w: xp, ok: true };
    }
  }

  planRoute() {
    // the nodes the plan visits, in order (for the graph view)
    const out = [];
    for (const m of this.plan.moments) {
      const vs = m.kind === "align" ? [m.node] : [m.from_node, m.to_node];
      for (const v of vs) if (v !== null && out[out.length - 1] !== v) out.push(v);
    }
    return out;
  }

  trajectory() {
    const out = [], P = this.plan.plan;
    for (let k = 0; k < P.steps.length; k++) {
      const st = P.steps[k];
      if (st.kind === "align") out.push({ points: st.path });
      else {
        const m = this.plan.moments[k];
        out.push({ points: [[m.keep_at, m.release_at], [m.keep_at, m.place_at]], jump: true });
      }
    }
    return out;
  }

  showInfo() {
    const g = this.grasp, gi = $("grasp-info");
    let html = "";
    if (this.plan && this.viewing) {
      html = `plan playback · ${$("step-label").textContent}<br>${this.momentText()}`;
    } else if (g && g.answer) {
      const a = g.answer;
      html = a.force_closure
        ? `<b class="ok">force closure</b> · (u, w) = (${fmt(a.u, 5)}, ${fmt(a.w, 5)}) · node ${a.node} (mirror: node ${a.mirror_node}), ` +
          `${a.kind}, component ${a.component} · ICR size ${fmt(a.icr_size)}: finger 1 anywhere in [${fmt(a.regions[0][0], 5)}, ${fmt(a.regions[0][1], 5)}], ` +
          `finger 2 in [${fmt(a.regions[1][0], 5)}, ${fmt(a.regions[1][1], 5)}]`
        : `<b class="bad">not force closure</b> · (u, w) = (${fmt(a.u, 5)}, ${fmt(a.w, 5)}): the line between the contacts is not strictly inside both friction cones`;
    } else if (this.pendingFirst !== null) {
      html = `finger 1 at u = ${fmt(this.pendingFirst, 5)}; click a second boundary point`;
    } else {
      html = "click two boundary points (or a point of grasp space) to set a grasp";
    }
    gi.innerHTML = html + (this.contactText ? `<br><span style="color:#667">${this.contactText}</span>` : "");
    $("space-info").textContent = this.spaceText || "";
  }

  momentText() {
    const k = this.pos, P = this.plan.plan;
    if (k === 0) return `start: finger 1 at ${fmt(P.start["1"], 5)}, finger 2 at ${fmt(P.start["2"], 5)}, finger 3 free`;
    const st = P.steps[k - 1], m = this.plan.moments[k - 1];
    if (st.kind === "align") {
      return `fingers ${st.fingers[0]} and ${st.fingers[1]} slide inside node ${m.node}; ` +
             `clearance ${fmt(st.clearance)} all along (the violet dashed square)`;
    }
    const s0 = st.squares ? st.squares[0][2] : m.size_before, s1 = st.squares ? st.squares[1][2] : m.size_after;
    return `finger ${st.keep} kept at ${fmt(m.keep_at, 5)}, finger ${st.place} placed at ${fmt(m.place_at, 5)}, ` +
           `then finger ${st.release} released from ${fmt(m.release_at, 5)} · node ${m.from_node} → ${m.to_node}, ` +
           (st.margin !== null && st.margin !== undefined ? `margin ${fmt(st.margin)}, ` : "") +
           `ICR squares of half-side ${fmt(s0)} (before) and ${fmt(s1)} (after, green)`;
  }

  refresh() {
    if (!this.shape) return;
    const d = this.display();
    d.hover = this.hover;
    this.object.render(d); this.space.render(d); this.graph.render(d);
    this.showInfo();
  }

  // ------------------------------------------------------------ controls
  wire() {
    $("builtin").addEventListener("change", (e) => {
      if (e.target.value) this.loadGuarded({ shape: { builtin: e.target.value } });
    });
    $("upload").addEventListener("change", async (e) => {
      const f = e.target.files[0];
      e.target.value = "";
      if (!f) return;
      const limit = this.info.limits.max_upload_bytes;
      if (f.size > limit) { this.say(`TooLarge: ${f.name} is ${f.size} bytes, more than the limit of ${limit}`, true); return; }
      const text = await f.text();
      await this.loadGuarded({ shape: { text, filename: f.name } }, false, `loaded ${f.name}`);
    });
    $("angle").addEventListener("input", (e) => { $("angle-value").textContent = `${e.target.value}°`; });
    $("angle").addEventListener("change", async (e) => {
      this.angle = Number(e.target.value);
      await this.loadGuarded({ shape_id: this.shapeId }, true);
    });
    $("draw").addEventListener("click", () => (this.drawing ? this.stopDrawing() : this.startDrawing()));
    $("draw-finish").addEventListener("click", () => this.finishDrawing());
    $("draw-cancel").addEventListener("click", () => { this.stopDrawing(); this.say(""); });
    $("set-start").addEventListener("click", () => this.setEndpoint("start"));
    $("set-goal").addEventListener("click", () => this.setEndpoint("goal"));
    $("example").addEventListener("click", () => this.example());
    $("plan").addEventListener("click", () => this.requestPlan());
    $("first").addEventListener("click", () => { this.stopPlayback(); this.go(0); });
    $("back").addEventListener("click", () => { this.stopPlayback(); this.go(this.pos - 1); });
    $("forward").addEventListener("click", () => { this.stopPlayback(); this.go(this.pos + 1); });
    $("last").addEventListener("click", () => { this.stopPlayback(); if (this.plan) this.go(this.plan.plan.steps.length); });
    $("play").addEventListener("click", () => this.play());
    document.addEventListener("keydown", (e) => {
      if (e.key === "Escape" && this.drawing) { this.stopDrawing(); this.say(""); }
      if (e.target.tagName === "INPUT" && e.target.type !== "radio") return;
      if (e.key === "s" && !e.ctrlKey && !e.metaKey) this.setEndpoint("start");
      if (e.key === "g" && !e.ctrlKey && !e.metaKey) this.setEndpoint("goal");
      if (e.key === "ArrowRight" && this.plan) this.go(this.pos + 1);
      if (e.key === "ArrowLeft" && this.plan) this.go(this.pos - 1);
    });
  }
}

const app = new App();
window.explore = app;          // for scripts and tests: the page's state
app.boot();
