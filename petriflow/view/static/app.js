// petriflow view: the page's logic (plain JavaScript, no build step).
"use strict";

const $ = (sel) => document.querySelector(sel);
const state = { model: null, nodes: {}, edges: {}, proof: null, step: 0, tapped: null,
                capture: null, source: null, tab: "graph" };

function showError(message) {
  const box = $("#error");
  box.textContent = message;
  box.hidden = !message;
}

async function api(method, url, body, raw) {
  const init = { method, headers: {} };
  if (body !== undefined) {
    init.body = raw ? body : JSON.stringify(body);
    init.headers["Content-Type"] = raw ? "text/plain" : "application/json";
  }
  let answer;
  try {
    const response = await fetch(url, init);
    answer = await response.json();
  } catch (err) {
    showError(`the view server does not answer (${err}); is petriflow view still running?`);
    throw err;
  }
  if (answer.error) { showError(answer.error); throw new Error(answer.error); }
  showError("");
  return answer;
}

function el(tag, attrs, ...children) {
  const node = document.createElement(tag);
  for (const [k, v] of Object.entries(attrs || {})) {
    if (k === "class") node.className = v; else if (k.startsWith("on")) node.addEventListener(k.slice(2), v);
    else node.setAttribute(k, v);
  }
  for (const c of children) node.append(c instanceof Node ? c : document.createTextNode(String(c)));
  return node;
}

// ---- the graph ----------------------------------------------------------------------------

async function loadGraph() {
  const { model, svg } = await api("GET", "/api/graph");
  state.model = model;
  $("#title").textContent = `${model.name} (${model.level}) — ${model.file}`;
  $("#graph-svg").innerHTML = svg;
  state.nodes = {}; state.edges = {};
  for (const g of document.querySelectorAll("#graph-svg g.node")) {
    const id = g.querySelector("title").textContent;
    state.nodes[id] = g;
    g.dataset.node = id;
    g.addEventListener("click", () => showNode(id));
  }
  for (const g of document.querySelectorAll("#graph-svg g.edge")) {
    // an arc drawn port to port is titled "src:port->dst:port": the arc is the node pair
    const id = g.querySelector("title").textContent.split("->").map((s) => s.split(":")[0]).join("->");
    (state.edges[id] = state.edges[id] || []).push(g);
    g.dataset.edge = id;
    g.addEventListener("click", () => showEdge(id));
  }
  // each arc tells the connections it draws, port to port, when the pointer rests on it
  for (const [edge, gs] of Object.entries(state.edges)) {
    const names = model.connections.filter((c) => c.edge === edge).map((c) => c.id.replace("->", " → "));
    for (const g of gs) if (names.length) g.querySelector("title").textContent = names.join("\n");
  }
  $("#check-property").replaceChildren(...model.properties.map((p) => el("option", { value: p }, p)));
  $("#check-prune").value = model.prune.join(",");
  $("#world-tab").hidden = !model.world;
  if (model.world) {  // the canvas takes the world's proportions
    const [x0, y0, x1, y1] = model.world.bounds, canvas = $("#world");
    canvas.height = Math.round(canvas.width * Math.min(1.5, Math.max(0.3, (y1 - y0 + 1) / (x1 - x0 + 1))));
  }
  renderParams();
  renderConnections();
}

function portRows(node) {
  return node.ports.map((p) => el("tr", {}, el("td", {}, p.kind), el("td", {}, p.name),
                                  el("td", {}, p.type), el("td", {}, p.contract.join(" "))));
}

function showNode(id) {
  const node = state.model.nodes[id];
  for (const g of Object.values(state.nodes)) g.classList.toggle("selected", g.dataset.node === id);
  if (!node) { $("#details").replaceChildren(el("p", {}, `${id}: a port of the graph`)); return; }
  const c = node.contract;
  const flags = [node.subgraph ? "sub-graph" : "", node.active ? "initially active" : "",
                 c.essential ? "essential (sees ⊥)" : "", `activity: ${c.activity}`,
                 c.has_process ? "" : "no process (slots only)",
                 c.forwards_activity ? "forwards activity" : ""].filter(Boolean).join("; ");
  const params = node.params.length ? el("table", {}, ...node.params.map((p) =>
    el("tr", {}, el("td", {}, p.name), el("td", {}, p.type), el("td", {}, `default ${JSON.stringify(p.default)}`),
       el("td", {}, `value ${JSON.stringify(p.value)}`)))) : el("p", {}, "no parameters");
  $("#details").replaceChildren(
    el("h3", { id: "node-title" }, `${id}: ${node.type}`), el("p", {}, flags),
    el("h4", {}, "Ports and contract"), el("table", { class: "ports" }, ...portRows(node)),
    el("h4", {}, "Parameters"), params,
    el("button", { id: "show-net", onclick: () => showNet(id) }, "compiled net of this node"));
}

function showEdge(edge) {
  const conns = state.model.connections.filter((c) => c.edge === edge);
  $("#details").replaceChildren(el("h3", {}, `arc ${edge}`), ...conns.map((c) =>
    el("div", {}, el("code", {}, c.id), ` ${c.flow}${c.hybrid ? ", hybrid" : ""}${c.active ? ", active" : ""} `,
       el("button", { class: "show-conn-net", onclick: () => showNet(c.id) }, "compiled net"))));
}

async function showNet(element) {
  const { svg } = await api("GET", `/api/net?element=${encodeURIComponent(element)}`);
  $("#net-title").textContent = `compiled net of ${element}`;
  $("#net-svg").innerHTML = svg;
  $("#net-box").hidden = false;
}

function clearMarks() {
  for (const g of Object.values(state.nodes)) g.classList.remove("lock", "busy", "waiting", "active", "dead", "ran");
  for (const gs of Object.values(state.edges)) for (const g of gs) g.classList.remove("msg", "bottom", "note", "dead", "missing");
}

function edgesOf(connection) {
  const c = state.model.connections.find((x) => x.id === connection);
  return c ? (state.edges[c.edge] || []) : [];
}

// ---- the proof view -----------------------------------------------------------------------

function showAnswer(answer) {
  const verdict = $("#verdict");
  verdict.className = answer.verdict;
  verdict.textContent = `${answer.property}: ${answer.verdict}` +
    (answer.states != null ? ` (${answer.how}, ${answer.states} states)` : ` (${answer.how})`) +
    (answer.reason ? ` — ${answer.reason}` : "");
  state.proof = answer.proof;
  $("#stepper").hidden = !answer.proof;
  if (answer.proof) { $("#check-prune").value = answer.proof.prune.join(","); goStep(answer.proof.steps.length - 1); }
  else clearMarks();
}

async function runCheck(ev) {
  ev.preventDefault();
  $("#verdict").textContent = "checking…";
  const answer = await api("POST", "/api/check", { property: $("#check-property").value,
    prune: $("#check-prune").value, timeout: Number($("#check-timeout").value) });
  showAnswer(answer);
}

async function openResult(ev) {
  const file = ev.target.files[0];
  if (!file) return;
  showAnswer(await api("POST", "/api/result", await file.text(), true));
}

async function goStep(i) {
  const proof = state.proof;
  const last = proof.steps.length - 1;
  state.step = Math.max(0, Math.min(i, last));
  const step = state.step, marking = proof.steps[step];
  $("#s-pos").textContent = `step ${step} / ${last}`;
  $("#s-text").textContent = step === 0 ? "the initial marking" : proof.explained[step - 1];
  const dead = step === last && proof.property === "deadlock";
  clearMarks();
  for (const [k, roles] of Object.entries(marking.nodes)) {
    const g = state.nodes[k];
    if (!g) continue;
    for (const r of roles) if (["lock", "busy", "waiting", "active"].includes(r)) g.classList.add(r);
    if (r_running(roles)) g.classList.add("busy");
    if (dead) g.classList.add("dead");
  }
  for (const [c, s] of Object.entries(marking.connections)) {
    for (const g of edgesOf(c)) {
      if (s.stage) g.classList.add(s.colour === "⊥" ? "bottom" : "msg");
      if (s.notify) g.classList.add("note");
      if (dead && s.stage) g.classList.add("dead");
    }
  }
  if (dead) {  // the messages the dead marking waits for, forever
    for (const conns of Object.values(marking.waits)) for (const c of conns) for (const g of edgesOf(c)) g.classList.add("missing");
  }
  const final = $("#s-final");
  final.hidden = step !== last;
  final.replaceChildren(el("strong", {}, dead ? "dead marking: nothing can fire" : "final marking"),
                        el("ul", {}, ...proof.final.map((line) => el("li", {}, line))));
  const { svg } = await api("GET", `/api/proof/net?step=${step}`);
  if (state.step !== step) return;  // a later click won the race
  $("#net-title").textContent = `net after ${step} step${step === 1 ? "" : "s"}` + (dead ? " (dead marking)" : "");
  $("#net-svg").innerHTML = svg;
  $("#net-box").hidden = false;
}

function r_running(roles) { return roles.includes("running"); }

// ---- the live run -------------------------------------------------------------------------

async function runCommand(command) {
  const capture = await api("POST", `/api/run/${command}`);
  showCapture(capture);
  if (command === "stop") await loadGraph();
}

function fmt(x, digits) { return typeof x === "number" ? x.toFixed(digits) : ""; }

function showCapture(cap) {
  state.capture = cap;
  $("#r-status").textContent = `${cap.state}` + (cap.steps != null ? `: ${cap.steps} firings, clock ${fmt(cap.time, 2)} s` : "") +
    (cap.error ? ` — ${cap.error}` : "");
  $("#r-incidents").replaceChildren(...(cap.incidents || []).map((i) => el("p", { class: "violated" }, i)));
  if (!cap.nodes) return;
  const body = $("#r-nodes tbody");
  body.replaceChildren(...Object.entries(cap.profile).map(([k, p]) => {
    const n = cap.nodes[k] || {};
    const ran = cap.ran.includes(k);
    return el("tr", { class: `${ran ? "ran" : ""} ${n.active ? "active" : ""}`, "data-node": k },
      el("td", {}, k), el("td", {}, (n.state || "") + (n.active ? ", active" : "")), el("td", { class: "num" }, p.count),
      el("td", { class: "num" }, fmt(cap.node_hz[k], 1)), el("td", { class: "num" }, fmt(p.mean_ms, 3)),
      el("td", { class: "num" }, fmt(p.max_ms, 3)));
  }));
  for (const row of document.querySelectorAll("#r-conns tbody tr")) {
    const c = row.dataset.connection;
    row.children[1].textContent = cap.connections[c] || "";
    row.children[2].textContent = fmt(cap.rates[c], 1);
  }
  if (state.tab === "run" || state.tab === "world") {
    clearMarks();
    for (const [k, g] of Object.entries(state.nodes)) {
      const n = cap.nodes[k];
      if (!n) continue;
      if (cap.ran.includes(k) || n.state === "running") g.classList.add("ran");
      if (n.active) g.classList.add("active");
      if (n.state === "waiting") g.classList.add("waiting");
    }
    for (const [c, hz] of Object.entries(cap.rates)) if (hz > 0) for (const g of edgesOf(c)) g.classList.add("msg");
  }
  if (cap.world) drawWorld(cap.world);
}

function renderConnections() {
  $("#r-conns tbody").replaceChildren(...state.model.connections.map((c) =>
    el("tr", { "data-connection": c.id, class: state.tapped === c.id ? "tapped" : "",
               onclick: () => { state.tapped = c.id; renderConnections(); pollTap(); } },
       el("td", {}, c.id), el("td", {}, ""), el("td", { class: "num" }, ""))));
}

function sparkline(values, width, height) {
  const nums = values.filter((v) => typeof v === "number");
  const svg = document.createElementNS("http://www.w3.org/2000/svg", "svg");
  svg.setAttribute("width", width); svg.setAttribute("height", height); svg.setAttribute("class", "spark");
  if (nums.length < 2) return svg;
  const lo = Math.min(...nums), hi = Math.max(...nums), span = hi - lo || 1;
  const pts = values.map((v, i) => typeof v === "number" ?
    `${(i / (values.length - 1)) * width},${height - 1 - ((v - lo) / span) * (height - 2)}` : null).filter(Boolean);
  const line = document.createElementNS("http://www.w3.org/2000/svg", "polyline");
  line.setAttribute("points", pts.join(" ")); line.setAttribute("fill", "none"); line.setAttribute("stroke", "#1f5f99");
  svg.append(line);
  return svg;
}

function describeMessage(m) {
  switch (m.kind) {
    case "none": return "⊥";
    case "number": case "bool": return String(m.value);
    case "pose": return `pose x=${m.x.toFixed(3)} y=${m.y.toFixed(3)} θ=${m.theta.toFixed(3)}` +
      (m.text ? ` of ${m.text.slice(0, 60)}…` : "");
    case "array": return m.field ? `${m.field}: ${m.length} numbers of ${m.text.slice(0, 60)}…` : `array of ${m.length}`;
    default: return m.text;
  }
}

async function pollTap() {
  if (!state.tapped) return;
  const tap = await api("GET", `/api/tap?connection=${encodeURIComponent(state.tapped)}`);
  const msgs = tap.messages, last = msgs[msgs.length - 1];
  const box = el("div", { id: "tap-box" }, el("h4", {}, `tap ${tap.connection}: ${tap.count} messages`));
  if (msgs.length && msgs.every((m) => m.kind === "number")) {
    box.append(sparkline(msgs.map((m) => m.value), 300, 40), ` last: ${last.value}`);
  } else if (last && last.kind === "array") {
    box.append(sparkline(last.values, 300, 40), ` ${describeMessage(last)}`);
  } else if (msgs.some((m) => m.kind === "pose")) {
    const poses = msgs.filter((m) => m.kind === "pose");
    box.append(sparkline(poses.map((m) => m.x), 140, 30), " x  ", sparkline(poses.map((m) => m.y), 140, 30), " y");
  }
  box.append(el("ul", { id: "tap-messages" }, ...msgs.slice(-6).reverse().map((m) =>
    el("li", { "data-kind": m.kind }, `step ${m.step} [${m.colour}]: ${describeMessage(m)}`))));
  $("#r-tap").replaceChildren(box);
}

function renderParams() {
  const rows = [];
  for (const [k, node] of Object.entries(state.model.nodes)) {
    for (const p of node.params) {
      const id = `param-${k}-${p.name}`;
      let input;
      if (p.widget === "bool") { input = el("input", { type: "checkbox", id }); input.checked = !!p.value; }
      else if (p.widget === "int" || p.widget === "float") input = el("input", { type: "number", id, step: p.widget === "int" ? "1" : "any", value: p.value });
      else if (p.widget === "shown") input = el("input", { type: "text", id, value: String(p.value), disabled: "",
        title: "this value is no plain JSON (an array, an object of a class): set it from Python with Runtime.set_param" });
      else input = el("input", { type: "text", id, value: p.widget === "str" ? p.value : JSON.stringify(p.value) });
      const note = el("span", { class: "note" });
      input.addEventListener("change", () => setParam(k, p, input, note));
      rows.push(el("div", { class: "param" }, el("label", { for: id }, `${k}.${p.name}: ${p.type}`), input, note));
    }
  }
  $("#r-params").replaceChildren(...(rows.length ? rows : [el("p", { class: "hint" }, "no parameters")]));
  $("#r-params-box").open = rows.length <= 8;  // a long list starts folded
}

async function setParam(node, p, input, note) {
  let value;
  if (p.widget === "bool") value = input.checked;
  else if (p.widget === "int" || p.widget === "float") {
    value = input.value.trim() === "" ? input.value : Number(input.value);
    if (Number.isNaN(value)) value = input.value;
    if (p.widget === "int" && typeof value === "number" && !Number.isInteger(value)) value = input.value;
  } else value = input.value;
  try {
    const answer = await api("POST", "/api/param", { node, name: p.name, value });
    note.className = "note ok"; note.textContent = `set to ${JSON.stringify(answer.value)}`;
  } catch (err) {
    note.className = "note err"; note.textContent = err.message;
  }
}

// ---- the simulated world ------------------------------------------------------------------

function drawWorld(w) {
  const still = state.model.world;
  if (!still || state.tab !== "world") return;
  const canvas = $("#world"), ctx = canvas.getContext("2d");
  const [x0, y0, x1, y1] = still.bounds, m = 0.5;
  const scale = Math.min(canvas.width / (x1 - x0 + 2 * m), canvas.height / (y1 - y0 + 2 * m));
  const X = (x) => (x - x0 + m) * scale, Y = (y) => canvas.height - (y - y0 + m) * scale;
  ctx.clearRect(0, 0, canvas.width, canvas.height);
  const poly = (pts, fill, stroke) => {
    ctx.beginPath(); pts.forEach(([x, y], i) => (i ? ctx.lineTo(X(x), Y(y)) : ctx.moveTo(X(x), Y(y)))); ctx.closePath();
    if (fill) { ctx.fillStyle = fill; ctx.fill(); } if (stroke) { ctx.strokeStyle = stroke; ctx.stroke(); }
  };
  still.holes.forEach((h) => poly(h, "#555"));
  still.boxes.forEach((b) => poly(b, "#5d8aa8"));
  still.cylinders.forEach(([cx, cy, r]) => { ctx.beginPath(); ctx.arc(X(cx), Y(cy), r * scale, 0, 7); ctx.fillStyle = "#5d8aa8"; ctx.fill(); });
  ctx.lineWidth = 3; ctx.strokeStyle = "#000";
  still.walls.forEach(([ax, ay, bx, by]) => { ctx.beginPath(); ctx.moveTo(X(ax), Y(ay)); ctx.lineTo(X(bx), Y(by)); ctx.stroke(); });
  ctx.lineWidth = 2;
  w.containers.forEach((c) => poly(c, null, "#8e5b2b"));
  w.people.forEach(([px, py, r]) => { ctx.beginPath(); ctx.arc(X(px), Y(py), r * scale, 0, 7); ctx.fillStyle = "#c2185b"; ctx.fill(); });
  ctx.font = "10px Helvetica"; ctx.fillStyle = "#1e8449";
  still.locations.forEach(([name, lx, ly]) => { ctx.fillText("✕ " + name, X(lx) - 4, Y(ly) + 4); });
  for (const r of w.robots) {
    ctx.fillStyle = "#e67e22";
    r.laser.forEach(([hx, hy]) => ctx.fillRect(X(hx) - 1, Y(hy) - 1, 2, 2));
    ctx.strokeStyle = "#2471a3"; ctx.beginPath();
    r.trajectory.forEach(([tx, ty], i) => (i ? ctx.lineTo(X(tx), Y(ty)) : ctx.moveTo(X(tx), Y(ty)))); ctx.stroke();
    ctx.strokeStyle = "#c0392b"; ctx.beginPath(); ctx.arc(X(r.x), Y(r.y), Math.max(3, r.radius * scale), 0, 7); ctx.stroke();
    ctx.beginPath(); ctx.moveTo(X(r.x), Y(r.y));
    ctx.lineTo(X(r.x + r.radius * Math.cos(r.theta)), Y(r.y + r.radius * Math.sin(r.theta))); ctx.stroke();
  }
  // a 1 m scale bar
  ctx.strokeStyle = "#000"; ctx.beginPath(); ctx.moveTo(10, canvas.height - 10); ctx.lineTo(10 + scale, canvas.height - 10); ctx.stroke();
  ctx.fillStyle = "#000"; ctx.fillText("1 m", 12, canvas.height - 14);
  ctx.fillText(`t = ${w.time.toFixed(1)} s${w.finished ? " (mission finished)" : ""}`, 10, 14);
  $("#w-log").textContent = w.log.join("\n");
}

// ---- wiring -------------------------------------------------------------------------------

function selectTab(tab) {
  state.tab = tab;
  for (const b of document.querySelectorAll(".tab")) b.classList.toggle("on", b.dataset.tab === tab);
  for (const name of ["graph", "proof", "run", "world"]) $(`#pane-${name}`).hidden = name !== tab;
  clearMarks();
  if (tab === "proof" && state.proof) goStep(state.step);
  if (tab === "world" && state.capture && state.capture.world) drawWorld(state.capture.world);
  if (tab !== "proof") $("#net-box").hidden = true;
}

function follow() {
  state.source = new EventSource("/api/events");
  state.source.onmessage = (ev) => {
    const cap = JSON.parse(ev.data);
    if (cap.state === "running" || !state.capture || state.capture.state !== cap.state) showCapture(cap);
  };
}

document.addEventListener("DOMContentLoaded", async () => {
  for (const b of document.querySelectorAll(".tab")) b.addEventListener("click", () => selectTab(b.dataset.tab));
  $("#check-form").addEventListener("submit", runCheck);
  $("#net-hide").addEventListener("click", () => { $("#net-box").hidden = true; });
  $("#result-file").addEventListener("change", openResult);
  $("#s-first").addEventListener("click", () => goStep(0));
  $("#s-back").addEventListener("click", () => goStep(state.step - 1));
  $("#s-fwd").addEventListener("click", () => goStep(state.step + 1));
  $("#s-last").addEventListener("click", () => goStep(Infinity));
  for (const c of ["start", "pause", "step", "stop"]) $(`#r-${c}`).addEventListener("click", () => runCommand(c));
  $("#open-form").addEventListener("submit", async (ev) => {
    ev.preventDefault();
    await api("POST", "/api/open", { path: $("#open-path").value });
    state.proof = null; $("#stepper").hidden = true; $("#verdict").textContent = "";
    await loadGraph();
  });
  document.addEventListener("keydown", (ev) => {  // ← and → step through the trace
    if (state.tab !== "proof" || !state.proof || ev.target.tagName === "INPUT") return;
    if (ev.key === "ArrowLeft") goStep(state.step - 1);
    if (ev.key === "ArrowRight") goStep(state.step + 1);
    if (ev.key === "Home") goStep(0);
    if (ev.key === "End") goStep(Infinity);
  });
  setInterval(() => { if (state.tab === "run" && state.capture && state.capture.state === "running") pollTap().catch(() => {}); }, 700);
  await loadGraph();
  follow();
});
