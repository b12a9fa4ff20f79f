// icr-regrasp explore: the page's state, its controls, the plan panel and the playback.

import { call, hold, release } from "./api.js";
import { alongPath, fmt, makeShape, mod } from "./geom.js";
import { GraphView } from "./graph.js";
import { ObjectView, SpaceView } from "./views.js";

// the words an error banner starts with, by the server's error type (the others: the message)
const ERROR_WORDS = {
  InvalidPolygonError: "not a valid polygon", ShapeFileError: "cannot read the shape",
  TooLargeError: "too large", NetworkError: "no answer from the server", HTTPError: "server error",
};

const $ = (id) => document.getElementById(id);

class App {
  constructor() {
    this.info = null; this.data = null; this.shape = null; this.angle = 20;
    this.grasp = null;          // {u, w, answer}
    this.pendingFirst = null;   // first click of a two-click grasp
    this.start = null; this.goal = null;
    this.startPair = null; this.goalPair = null;   // with a hand: the fingers of start and goal
    this.hand = null; this.handId = null;          // the graph's hand (its answer) and its id
    this.pair = [1, 2];                            // with a hand: the pair shown in grasp space
    this.hands = new Map();                        // hand_id -> name, for the hand menu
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
  // an error in words: no Python class names (the message says what is wrong)
  fail(e) { const w = ERROR_WORDS[e.kind]; this.say(w ? `${w}: ${e.message}` : e.message, true); }

  // ------------------------------------------------------------ loading
  async boot() {
    try {
      this.info = await call("info");
      const sel = $("builtin");
      sel.appendChild(new Option("(loaded shape)", ""));
      for (const b of this.info.builtins) sel.appendChild(new Option(b, b));
      this.angle = this.info.default.half_angle_deg;
      if (this.info.hand) this.hands.set(this.info.hand.hand_id, this.info.hand.name);
      this.handId = this.info.default.hand_id || null;
      this.fillHands();
      $("angle").value = this.angle; $("angle-value").textContent = `${this.angle}°`;
      await this.load({ shape_id: this.info.default.shape_id });
      document.body.dataset.ready = "1";
    } catch (e) { this.fail(e); document.body.dataset.ready = "error"; }
  }

  // the request's hand: an upload in spec.hand, else the current one (null: none)
  withHand(spec) {
    return "hand" in spec || "hand_id" in spec ? spec : Object.assign({ hand_id: this.handId }, spec);
  }

  handBody() { return { hand_id: this.handId }; }

  fillHands() {
    const sel = $("hand-select");
    sel.textContent = "";
    sel.appendChild(new Option("no hand", ""));
    for (const [id, name] of this.hands) sel.appendChild(new Option(name, id));
    sel.value = this.handId || "";
  }

  async load(spec, keepGrasps = false) {
    if (this.drawing && spec.shape) this.stopDrawing();   // a new shape ends the drawing mode
    const body = Object.assign({ half_angle_deg: this.angle }, this.withHand(spec));
    const data = await call("graph", body);
    const idOf = (x) => (x && x.hand ? x.hand.hand_id : null);
    const handChanged = idOf(this.data) !== idOf(data);     // grasps name fingers of one hand
    this.data = data; this.shapeId = data.shape_id;
    this.angle = data.half_angle_deg;
    this.hand = data.hand;
    if (data.hand) {
      this.handId = data.hand.hand_id;
      this.hands.set(data.hand.hand_id, data.hand.name);
    } else this.handId = null;
    this.fillHands();
    this.shape = makeShape(data.polygon, this.angle);
    this.shape.extra = data.hand ? data.hand.fingers.filter((f) => f.base).map((f) => f.base) : [];
    this.shape.rails = !!data.hand;
    const sel = $("builtin");
    sel.value = this.info.builtins.includes(data.polygon.name) ? data.polygon.name : "";
    if (handChanged) keepGrasps = false;
    if (!data.hand) this.pair = [1, 2];
    this.object.setData(this.shape); this.space.setData(data, this.pair); this.graph.setData(data);
    this.contactText = ""; this.spaceText = ""; this.hover = null;   // no hover text of the old graph
    this.object.renderHand(data.hand);
    this.showHand();
    const s = data.summary;
    $("summary").textContent = `${data.polygon.name}: ${s.n} edges, perimeter L = ${fmt(data.polygon.perimeter, 6)}, ` +
      `half-angle ${data.half_angle_deg}° · ${s.num_pieces} pieces, ${s.num_nodes} nodes, ${s.num_edges} switching edges, ` +
      `${s.num_components} component(s) · built in ${(1e3 * (s.time_nodes + s.time_edges)).toFixed(1)} ms`;
    this.clearPlan();
    if (!keepGrasps) {
      this.grasp = null; this.start = null; this.goal = null; this.pendingFirst = null;
      this.startPair = null; this.goalPair = null;
    }
    this.showEndpoints();
    if (this.grasp) await this.setGrasp(this.grasp.u, this.grasp.w, false, this.grasp.fingers);
    else this.refresh();
  }

  async loadGuarded(spec, keep = false, okText = null) {
    try { await this.load(spec, keep); this.say(okText || ""); } catch (e) {
      // a new shape that the current hand does not fit: show the shape without the hand
      if (this.handId && spec.shape && !("hand" in spec) && !("hand_id" in spec) && e.status === 422) {
        const name = this.hands.get(this.handId);
        try {
          await this.load(Object.assign({ hand_id: null }, spec), keep);
          this.say(`the hand ${name} does not fit this shape (${e.message}); showing it without a hand`, true);
          return;
        } catch (e2) { this.fail(e2); return; }
      }
      this.fail(e);
    }
  }

  // the hand panel: legend and pair buttons
  showHand() {
    const h = this.hand, leg = $("hand-legend"), pairs = $("pair-tools");
    pairs.hidden = !h;
    document.body.classList.toggle("with-hand", !!h);
    for (const b of pairs.querySelectorAll("button")) {
      b.classList.toggle("on", b.dataset.pair === `${this.pair[0]}${this.pair[1]}`);
    }
    if (!h) { leg.textContent = ""; leg.hidden = true; return; }
    leg.hidden = false;
    const sw = (f) => `<span class="swatch f${f}"></span>`;
    leg.innerHTML = `hand <b>${esc(h.name || h.kind)}</b> (${h.kind}) · reachable arcs: ` +
      h.fingers.map((f) => `${sw(f.finger)}finger ${f.finger} ${Math.round(100 * f.fraction)} %` +
                           (f.everywhere ? " (everywhere)" : "")).join(" ") +
      ` · separation d = ${fmt(h.min_separation)}` +
      (h.kind === "planar" ? " · squares: bases; lines: links in the inverse-kinematics pose" : "");
  }

  setPair(pair) {
    if (!this.hand || !pair) return;
    if (pair[0] === this.pair[0] && pair[1] === this.pair[1]) return;
    this.pair = [pair[0], pair[1]];
    const z = this.space.zoom > 1 ? this.space.box.slice() : null, zz = this.space.zoom;
    this.space.setData(this.data, this.pair);
    if (z) { this.space.box = z; this.space.zoom = zz; this.space.applyZoom(); }
    this.showHand();
    this.refresh();
  }

  // ------------------------------------------------------------ grasps
  async setGrasp(u, w, quiet = false, fingers = null) {
    if (this.plan && !quiet) this.stopPlayback();
    if (this.hand && fingers) {
      if (fingers[0] > fingers[1]) { fingers = [fingers[1], fingers[0]]; [u, w] = [w, u]; }
      if (!quiet) this.setPair(fingers);
    }
    fingers = this.hand ? this.pair.slice() : [1, 2];
    const seq = ++this.graspSeq;
    this.grasp = { u: mod(u, this.shape.L), w: mod(w, this.shape.L), fingers,
                   answer: this.grasp && quiet ? this.grasp.answer : null };
    this.pendingFirst = null;
    if (!quiet) this.viewGrasp();
    this.refresh();
    try {
      const body = { shape_id: this.shapeId, half_angle_deg: this.angle, u, w, hand_id: this.handId };
      if (this.hand) body.fingers = fingers;
      const a = await call("grasp", body, { quiet });
      if (seq !== this.graspSeq) return;       // a newer grasp was asked for meanwhile
      this.grasp.answer = a;
      this.refresh();
    } catch (e) { this.fail(e); }
  }

  clickContact(u) {
    if (this.plan && this.viewing) this.viewGrasp();
    if (this.pendingFirst === null) {
      this.pendingFirst = u; this.grasp = null;
      const [f, g] = this.hand ? this.pair : [1, 2];
      this.say(`finger ${f} placed; click a second boundary point for finger ${g}`);
      this.refresh();
    } else {
      const first = this.pendingFirst;
      this.say("");
      this.setGrasp(first, u, false, this.hand ? this.pair : null);
    }
  }

  dragFinger(which, u, done) {
    if (!this.grasp) return;
    const g = this.grasp;
    const nu = which === "1" ? u : g.u, nw = which === "2" ? u : g.w;
    const now = performance.now();
    if (done || !this.lastDrag || now - this.lastDrag > 40) {
      this.lastDrag = now;
      this.setGrasp(nu, nw, !done, g.fingers);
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
    const f = nd && nd.pair ? nd.pair[0] : 1;
    $("graph-info").textContent = nd
      ? `node ${v}${nd.pair ? ` (fingers ${nd.pair[0]} and ${nd.pair[1]}${this.space.sameP(nd.pair) ? "" : "; click it to show its grasp space"})` : ""}: ` +
        `${nd.num_pieces} pieces, area ${fmt(nd.area)}, degree ${nd.degree}, component ${nd.component}` +
        `${nd.wraps ? ", winds around the torus" : ""}; violet arcs on the object: where finger ${f} can be (u projection)`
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
    if (v.length < 3) {       // nothing to build: leave the mode (finish/cancel go, clicks set grasps)
      this.stopDrawing();
      this.say(`a polygon needs at least 3 vertices, got ${v.length}: drawing cancelled`, true);
      return;
    }
    this.stopDrawing();
    await this.loadGuarded({ shape: { vertices: v, name: "drawn" } }, false, `drew a polygon with ${v.length} vertices`);
  }

  // ------------------------------------------------------------ plans
  showEndpoints() {
    const t = (p, fp) => !p ? "–" : fp ? `finger ${fp[0]} at ${fmt(p[0], 5)}, finger ${fp[1]} at ${fmt(p[1], 5)}`
                                       : `(${fmt(p[0], 5)}, ${fmt(p[1], 5)})`;
    $("start-value").textContent = t(this.start, this.startPair);
    $("goal-value").textContent = t(this.goal, this.goalPair);
  }

  setEndpoint(which) {
    if (!this.grasp) { this.say("set a grasp first: click two boundary points or a point of grasp space", true); return; }
    const a = this.grasp.answer;
    if (a && a.node === null) {
      this.say(`the ${which} must be force closure${this.hand ? " and held by the hand" : ""}: ${a.message}`, true);
      return;
    }
    this[which] = [this.grasp.u, this.grasp.w];
    this[`${which}Pair`] = this.hand ? this.grasp.fingers.slice() : null;
    this.showEndpoints(); this.refresh();
  }

  async example() {
    try {
      const q = await call("example", { shape_id: this.shapeId, half_angle_deg: this.angle, hand_id: this.handId });
      if (!q.start) { this.say("no two grasps of this shape are joined by a switch", true); return; }
      const named = (x) => Array.isArray(x) ? [x, null]
        : [Object.keys(x).map(Number).sort().map((f) => x[String(f)]), Object.keys(x).map(Number).sort()];
      [this.start, this.startPair] = named(q.start); [this.goal, this.goalPair] = named(q.goal);
      this.showEndpoints();
      await this.setGrasp(this.start[0], this.start[1], false, this.startPair);
    } catch (e) { this.fail(e); }
  }

  async requestPlan() {
    if (!this.start || !this.goal) { this.say("pick a start and a goal first (start ← grasp, goal ← grasp)", true); return; }
    const objective = document.querySelector("input[name=objective]:checked").value;
    this.clearPlan();
    $("plan-steps").textContent = objective === "robust" ? "planning (robust: exact switch margins, may take a few seconds)…" : "planning…";
    hold();                         // busy from the plan request to the checker's verdict
    try {
      const grasp = (p, fp) => fp ? { [fp[0]]: p[0], [fp[1]]: p[1] } : p;
      const anyGoal = this.hand && $("goal-any").checked;
      const a = await call("plan", { shape_id: this.shapeId, half_angle_deg: this.angle, hand_id: this.handId,
                                     start: grasp(this.start, this.startPair),
                                     goal: anyGoal ? this.goal : grasp(this.goal, this.goalPair), objective,
                                     check: false, poses: false });
      this.plan = a; this.pos = 0; this.tau = 1;
      this.buildStates();
      const v = $("verdict");
      v.className = ""; v.textContent = "independent check: running…";
      Promise.all([this.requestCheck(a), this.requestPoses(a)]).finally(release);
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
    } catch (e) { $("plan-steps").textContent = ""; this.fail(e); release(); }
  }

  // the independent checker's verdict on the plan just shown (a second request, so the plan
  // is drawn before the check, which re-tests a hand's reach by inverse kinematics, is done)
  async requestCheck(a) {
    const v = $("verdict");
    try {
      const c = await call("check", { shape_id: this.shapeId, half_angle_deg: this.angle,
                                      hand_id: this.handId, plan: a.plan });
      if (this.plan !== a) return;
      a.check = c.check;
      v.className = c.check.ok ? "ok" : "bad";
      v.textContent = `independent check: ${c.check.text}`;
    } catch (e) { if (this.plan === a) { v.className = "bad"; v.textContent = `independent check failed: ${e.message}`; } }
  }

  // a planar hand's links along the plan (a third request: the plan is drawn first)
  async requestPoses(a) {
    if (!this.hand || this.hand.kind !== "planar") return;
    try {
      const p = await call("poses", { shape_id: this.shapeId, half_angle_deg: this.angle,
                                      hand_id: this.handId, plan: a.plan });
      if (this.plan !== a) return;
      a.hand = p.hand;
      this.refresh();
    } catch (e) { if (this.plan === a) this.fail(e); }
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
    const at = (x) => (x === undefined ? null : x);
    this.states = [{ 1: at(p.start["1"]), 2: at(p.start["2"]), 3: at(p.start["3"]) }];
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
    if (this.hand) this.setPair(this.stepPair(this.pos));   // grasp space follows the holding pair
    this.showPlanText(); this.refresh();
  }

  // with a hand: the pair holding the object at step k (a switch: the pair after it)
  stepPair(k) {
    const P = this.plan.plan;
    if (k === 0) return [1, 2, 3].filter((f) => P.start[String(f)] !== undefined);
    const st = P.steps[k - 1];
    return st.kind === "align" ? st.fingers : [Math.min(st.keep, st.place), Math.max(st.keep, st.place)];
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
    const d = { fingers: [], actions: [], regions: [], squares: [], trajectory: [], links: [],
                start: this.start, goal: this.goal, startPair: this.startPair, goalPair: this.goalPair,
                drawing: this.drawing, point: null, route: [] };
    if (this.drawing) return d;                 // only the polygon being drawn
    if (this.plan) d.trajectory = this.trajectory();
    if (this.plan && this.viewing) { this.planDisplay(d); return d; }
    if (this.pendingFirst !== null) d.fingers.push({ id: this.hand ? this.pair[0] : 1, u: this.pendingFirst });
    const g = this.grasp;
    if (g) {
      const a = g.answer, ok = a ? a.node !== null : true, [f1, f2] = g.fingers;
      const pair = this.hand ? g.fingers : null;
      d.fingers.push({ id: f1, u: g.u, drag: "1" }, { id: f2, u: g.w, drag: "2" });
      d.actions.push({ u: g.u, w: g.w, ok });
      d.point = { u: g.u, w: g.w, ok, pair };
      d.mirror = true;
      d.node = a ? a.node : null;
      const eps = 1e-9 * this.shape.L;          // the answer is for this grasp (not an older one)
      const same = a && Math.abs(a.u - g.u) < eps && Math.abs(a.w - g.w) < eps;
      if (same && a.node !== null) {
        const s = a.icr_size;
        d.regions.push({ id: f1, a: g.u - s, b: g.u + s }, { id: f2, a: g.w - s, b: g.w + s });
        d.squares.push({ u: g.u, w: g.w, s, pair });
      }
      if (same && a.hand) for (const f of g.fingers) d.links.push({ finger: f, chain: a.hand.links[String(f)] });
    }
    return d;
  }

  planDisplay(d) {
    const P = this.plan.plan, steps = P.steps, k = this.pos;
    d.route = this.planRoute();
    const poses = this.plan.hand && this.plan.hand.poses;
    const addLinks = (m) => { if (m) for (const [f, c] of Object.entries(m)) d.links.push({ finger: Number(f), chain: c }); };
    if (k === 0) {
      const s = this.states[0], fs = [1, 2, 3].filter((f) => s[f] !== null);
      d.fingers.push({ id: fs[0], u: s[fs[0]] }, { id: fs[1], u: s[fs[1]] });
      d.actions.push({ u: s[fs[0]], w: s[fs[1]], ok: true });
      d.point = { u: s[fs[0]], w: s[fs[1]], ok: true, pair: this.hand ? fs : null };
      if (poses) addLinks(poses.start);
      return;
    }
    const pairOf = (a, xa, b, xb) => (a < b ? [[a, b], xa, xb] : [[b, a], xb, xa]);
    const st = steps[k - 1], m = this.plan.moments[k - 1];
    if (st.kind === "align") {
      const [f, g] = st.fingers;
      const [xf, xg] = alongPath(st.path, this.tau);
      d.fingers.push({ id: f, u: xf }, { id: g, u: xg });
      for (const h of [1, 2, 3]) if (h !== f && h !== g) d.fingers.push({ id: h, u: null });
      d.actions.push({ u: xf, w: xg, ok: true });
      const pair = this.hand ? [f, g] : null;
      d.point = { u: xf, w: xg, ok: true, pair };
      const c = st.clearance;
      if (c) {
        d.regions.push({ id: f, a: xf - c, b: xf + c }, { id: g, a: xg - c, b: xg + c });
        d.squares.push({ u: xf, w: xg, s: c, cls: "clear", pair });
      }
      if (poses) {
        const P = poses.steps[k - 1];
        if (this.tau >= 1 || !P.samples) addLinks(P.links);
        else for (const h of [f, g]) d.links.push({ finger: h, chain: this.linksAt(h, P.samples, this.tau) });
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
      if (this.hand) {
        const [pb, ub, wb] = pairOf(kp, c, rl, xr), [pa, ua, wa] = pairOf(kp, c, pl, xp);
        d.squares.push({ u: ub, w: wb, s: s0, pair: pb }, { u: ua, w: wa, s: s1, cls: "after", pair: pa });
        d.point = { u: ua, w: wa, ok: true, pair: pa };
        if (poses) addLinks(poses.steps[k - 1].links);
      } else {
        d.squares.push({ u: c, w: xr, s: s0 }, { u: c, w: xp, s: s1, cls: "after" });
        d.point = { u: c, w: xp, ok: true };
      }
    }
  }

  // a planar finger's links at fraction tau of an align step: the joint angles of the two
  // nearest samples interpolated (the shorter way round), then forward kinematics
  linksAt(f, samples, tau) {
    let k = 0;
    while (k + 1 < samples.length - 1 && samples[k + 1].tau <= tau) k++;
    const s0 = samples[k], s1 = samples[Math.min(k + 1, samples.length - 1)];
    const q0 = s0.angles[String(f)], q1 = s1.angles[String(f)];
    if (!q0 || !q1) return null;
    const t = s1.tau > s0.tau ? Math.min(1, Math.max(0, (tau - s0.tau) / (s1.tau - s0.tau))) : 0;
    const q = q0.map((a, i) => { let dq = q1[i] - a; dq -= 2 * Math.PI * Math.round(dq / (2 * Math.PI)); return a + t * dq; });
    const fi = this.hand.fingers[f - 1];
    let [x, y] = fi.base, phi = -this.hand.theta;
    const out = [[x, y]];
    q.forEach((a, i) => { phi += a; x += fi.links[i] * Math.cos(phi); y += fi.links[i] * Math.sin(phi); out.push([x, y]); });
    return out;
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

  // the plan in grasp space.  Free fingers: one connected path, as the CLI's picture draws it —
  // the kept finger stays on the axis it was on, and an align path whose fingers come in the
  // other order is mirrored (G is symmetric), so every piece starts where the last one ended
  trajectory() {
    const out = [], P = this.plan.plan, L = this.shape.L, eps = 1e-6 * L;
    const near = (a, b) => Math.abs(mod(a - b + L / 2, L) - L / 2) <= eps;
    let end = null;
    for (let k = 0; k < P.steps.length; k++) {
      const st = P.steps[k];
      if (st.kind === "align") {
        if (this.hand) { out.push({ points: st.path, pair: st.fingers }); continue; }
        const p0 = st.path[0];
        const swap = end && !(near(p0[0], end[0]) && near(p0[1], end[1]))
          && near(p0[1], end[0]) && near(p0[0], end[1]);
        const points = swap ? st.path.map((q) => [q[1], q[0]]) : st.path;
        out.push({ points, pair: null });
        end = points[points.length - 1];
      } else if (!this.hand) {       // with a hand the two grasps of a switch are in two pair spaces
        const m = this.plan.moments[k];
        const keptOnW = end && !near(end[0], m.keep_at) && near(end[1], m.keep_at);
        const points = keptOnW ? [[m.release_at, m.keep_at], [m.place_at, m.keep_at]]
          : [[m.keep_at, m.release_at], [m.keep_at, m.place_at]];
        out.push({ points, jump: true });
        end = points[1];
      }
    }
    return out;
  }

  showInfo() {
    const g = this.grasp, gi = $("grasp-info");
    let html = "";
    if (this.plan && this.viewing) {
      html = `plan playback · ${$("step-label").textContent}<br>${this.momentText()}`;
    } else if (g && g.answer && g.answer.hand) {
      const a = g.answer, ok = a.node !== null;
      const links = this.hand.kind === "planar"
        ? " · " + g.fingers.map((f) => `finger ${f}: ${a.hand.links[String(f)] ? "links drawn in their IK pose" : "no IK pose"}`).join(", ")
        : "";
      html = `<b class="${ok ? "ok" : "bad"}">${ok ? "held by the hand" : a.force_closure ? "force closure, not for this hand" : "not force closure"}</b> · ` +
        esc(a.message) + (ok ? ` · component ${a.component}, mirror: node ${a.mirror_node}` : "") + links;
    } else if (g && g.answer) {
      const a = g.answer;
      html = a.force_closure
        ? `<b class="ok">force closure</b> · (u, w) = (${fmt(a.u, 5)}, ${fmt(a.w, 5)}) · node ${a.node} (mirror: node ${a.mirror_node}), ` +
          `${a.kind}, component ${a.component} · ICR size ${fmt(a.icr_size)}: finger 1 anywhere in [${fmt(a.regions[0][0], 5)}, ${fmt(a.regions[0][1], 5)}], ` +
          `finger 2 in [${fmt(a.regions[1][0], 5)}, ${fmt(a.regions[1][1], 5)}]`
        : `<b class="bad">not force closure</b> · (u, w) = (${fmt(a.u, 5)}, ${fmt(a.w, 5)}): the line between the contacts is not strictly inside both friction cones`;
    } else if (this.pendingFirst !== null) {
      html = `finger ${this.hand ? this.pair[0] : 1} at u = ${fmt(this.pendingFirst, 5)}; click a second boundary point`;
    } else {
      html = "click two boundary points (or a point of grasp space) to set a grasp";
    }
    gi.innerHTML = html + (this.contactText ? `<br><span style="color:#667">${this.contactText}</span>` : "");
    $("space-info").textContent = this.spaceText || "";
  }

  momentText() {
    const k = this.pos, P = this.plan.plan;
    if (k === 0) {
      const fs = [1, 2, 3].filter((f) => P.start[String(f)] !== undefined), free = [1, 2, 3].find((f) => !fs.includes(f));
      return `start: finger ${fs[0]} at ${fmt(P.start[String(fs[0])], 5)}, finger ${fs[1]} at ${fmt(P.start[String(fs[1])], 5)}, finger ${free} free`;
    }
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
    $("hand-select").addEventListener("change", (e) => {
      const id = e.target.value || null;
      this.loadGuarded({ shape_id: this.shapeId, hand_id: id }, false,
                       id ? `hand ${this.hands.get(id)}` : "no hand: three free fingers");
    });
    $("hand-upload").addEventListener("change", async (e) => {
      const f = e.target.files[0];
      e.target.value = "";
      if (!f) return;
      const limit = this.info.limits.max_upload_bytes;
      if (f.size > limit) { this.say(`TooLarge: ${f.name} is ${f.size} bytes, more than the limit of ${limit}`, true); this.fillHands(); return; }
      const text = await f.text();
      await this.loadGuarded({ shape_id: this.shapeId, hand: { text, filename: f.name } }, false, `loaded the hand ${f.name}`);
      this.fillHands();
    });
    for (const b of document.querySelectorAll("#pair-tools button")) {
      b.addEventListener("click", () => this.setPair([Number(b.dataset.pair[0]), Number(b.dataset.pair[1])]));
    }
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

function esc(t) {
  return String(t).replace(/[&<>"]/g, (c) => ({ "&": "&amp;", "<": "&lt;", ">": "&gt;", '"': "&quot;" })[c]);
}

const app = new App();
window.explore = app;          // for scripts and tests: the page's state
app.boot();
