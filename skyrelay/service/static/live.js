// The live page of skyrelay serve. The map is two stacked <canvas> in the world's local ENU frame (metres;
// y up, so the map flips y), drawn by one requestAnimationFrame loop: the world (cells, buildings,
// no-fly zones, stations, depots) on the lower one, again only when it changes or the map is resized;
// the active intents, the destinations, the Remote ID view and the vehicles (batched into one path a
// colour) on the upper one, again in the first frame after any of them changed: as the feed reports
// (2 Hz), not every frame. The timeline is a small SVG.
// No library, nothing loaded from the internet. The token comes from the address's #token=...
// fragment (never sent to the server) or the form in the header; the API gets it as
// "Authorization: Bearer", the WebSocket as its second subprotocol ("bearer", token).
//
// The WebSocket sends a full frame of the fleet first, then only the vehicles that changed (each with
// the fields that changed) and the ids removed (skyrelay/service/live.py); `fleet` below is the page's
// copy they are merged into.
"use strict";

const NS = "http://www.w3.org/2000/svg";
const $ = (id) => document.getElementById(id);
let token = new URLSearchParams(location.hash.slice(1)).get("token") || sessionStorage.getItem("skyrelay-token");
let world = null;
let nowS = 0;
const orders = new Map();

const COLOURS = {cell: "#9bc", building: "#888", buildingEdge: "#555", nofly: "rgba(220, 30, 30, 0.25)",
  noflyEdge: "#c00", intent: "rgba(255, 170, 0, 0.12)", intentEdge: "#e90", station: "#2a7", depot: "#a2a",
  dest: "#36c", rid: "#0a8", ground: "#246", air: "#07f", parcel: "#d60", vehicleEdge: "#fff"};

// What the page holds and drew, for the tests and the benchmark (read through window.skyrelayLive).
const fleet = new Map();  // id -> vehicle as last reported, plus where it is drawn from/to
const live = {
  fleet,
  drawn: {frames: 0, draws: 0, vehicles: 0, loaded: 0, air: 0, cells: 0, buildings: 0, nofly: 0, stations: 0,
    depots: 0, intents: 0, destinations: 0, remoteId: 0},
  // the last 600 animation frames' intervals, the last 600 drawings' times, the last 200 vehicle frames
  stats: {drawMs: [], frameIntervalMs: [], messages: []},
  positions() {  // id -> [x, y] where each vehicle was drawn last (ENU m)
    const out = {};
    for (const [id, v] of fleet) if (v.drawnAt) out[id] = v.drawnAt;
    return out;
  },
  pixelAt(x, y) {  // [r, g, b, a] the map shows at ENU (x, y) m
    return [...ctx.getImageData(Math.floor(px(x) * view.dpr), Math.floor(py(y) * view.dpr), 1, 1).data];
  },
  carrying() { return [...fleet.values()].filter((v) => v.drawnAt && v.parcel).map((v) => v.id); },
};
window.skyrelayLive = live;
const keep = (list, value, n) => { list.push(value); if (list.length > n) list.shift(); };

function el(tag, attrs, parent) {
  const e = document.createElementNS(NS, tag);
  for (const [k, v] of Object.entries(attrs || {})) e.setAttribute(k, v);
  if (parent) parent.appendChild(e);
  return e;
}

async function api(method, path, body) {
  const r = await fetch(path, {method, headers: {"Authorization": `Bearer ${token}`,
    ...(body ? {"Content-Type": "application/json"} : {})}, body: body ? JSON.stringify(body) : undefined});
  const data = await r.json().catch(() => ({}));
  if (r.status === 401) askToken();
  if (!r.ok) throw new Error(`${r.status}: ${data.detail || r.statusText}`);
  return data;
}

function askToken() {
  $("token-form").hidden = false;
  $("link").textContent = "token needed";
}
$("token-form").addEventListener("submit", (ev) => {
  ev.preventDefault();
  token = $("token-input").value.trim();
  sessionStorage.setItem("skyrelay-token", token);
  location.reload();
});

// ---- the map's frame: world metres <-> canvas pixels ---------------------------------------------------
const canvas = $("map");
const ctx = canvas.getContext("2d");
const background = $("map-world");
const view = {k: 1, ox: 0, oy: 0, dpr: 1, w: 0, h: 0};
let backgroundStale = true;
let dirty = true;  // something on the upper canvas changed since it was drawn

function scale() {
  const [x0, y0, x1, y1] = world.bounds;
  return Math.max(x1 - x0, y1 - y0);
}
function fitView() {
  const dpr = window.devicePixelRatio || 1;
  const w = canvas.clientWidth, h = canvas.clientHeight;
  if (w === view.w && h === view.h && dpr === view.dpr && !backgroundStale) return;
  canvas.width = background.width = Math.max(1, Math.round(w * dpr));
  canvas.height = background.height = Math.max(1, Math.round(h * dpr));
  const [x0, y0, x1, y1] = world.bounds;
  const pad = 0.03 * scale();
  const k = Math.min(w / (x1 - x0 + 2 * pad), h / (y1 - y0 + 2 * pad));
  Object.assign(view, {k, dpr, w, h, ox: (w - k * (x1 + x0)) / 2, oy: (h + k * (y1 + y0)) / 2});
  drawBackground();
  dirty = true;
}
const px = (x) => view.ox + view.k * x;
const py = (y) => view.oy - view.k * y;
function toWorld(clientX, clientY) {
  const r = canvas.getBoundingClientRect();
  return [(clientX - r.left - view.ox) / view.k, (view.oy - (clientY - r.top)) / view.k];
}

// Footprints as one path: filled and edged at once (one draw call for all of them).
function fillRings(c, footprints, fill, edge, width) {
  c.fillStyle = fill;
  c.strokeStyle = edge;
  c.lineWidth = width;
  c.beginPath();
  for (const footprint of footprints) ring(c, footprint);
  c.fill();
  c.stroke();
}

function ring(c, points) {
  points.forEach(([x, y], i) => (i ? c.lineTo(px(x), py(y)) : c.moveTo(px(x), py(y))));
  c.closePath();
}

// ---- the world (into the off-screen canvas, again when it changes or the map is resized) ------------
function drawBackground() {
  const c = background.getContext("2d");
  c.setTransform(view.dpr, 0, 0, view.dpr, 0, 0);
  c.clearRect(0, 0, view.w, view.h);
  c.lineWidth = 1;
  c.strokeStyle = COLOURS.cell;
  c.beginPath();
  for (const cell of world.cells) ring(c, cell);
  c.stroke();
  fillRings(c, world.buildings.map((b) => b.footprint), COLOURS.building, COLOURS.buildingEdge, 0.5);
  fillRings(c, world.no_fly.map((z) => z.footprint), COLOURS.nofly, COLOURS.noflyEdge, 1.5);
  const r = 0.006 * scale() * view.k;
  c.fillStyle = COLOURS.station;
  for (const [x, y] of world.stations) c.fillRect(px(x) - r, py(y) - r, 2 * r, 2 * r);
  c.fillStyle = COLOURS.depot;
  c.beginPath();
  for (const d of world.depots) { c.moveTo(px(d.x) + 1.6 * r, py(d.y)); c.arc(px(d.x), py(d.y), 1.6 * r, 0, 2 * Math.PI); }
  c.fill();
  Object.assign(live.drawn, {cells: world.cells.length, buildings: world.buildings.length, nofly: world.no_fly.length,
    stations: world.stations.length, depots: world.depots.length});
  backgroundStale = false;
}

// lon/lat (the intents' GeoJSON) to the local frame: equirectangular about the origin, good to well
// under a metre across a city for drawing
function toLocal([lon, lat]) {
  const o = world.origin, k = Math.PI / 180;
  return [(lon - o.lon) * k * 6378137 * Math.cos(o.lat * k), (lat - o.lat) * k * 6378137];
}
let intents = [];  // active intents' outlines, ENU m
async function refreshIntents() {
  const fc = await api("GET", "/intents");
  const out = [];
  for (const f of fc.features || []) {
    if ((f.properties || {}).state === "Ended") continue;  // active intents only (ours: F3548 has no Ended)
    const g = f.geometry || {};
    const polys = g.type === "Polygon" ? [g.coordinates] : g.type === "MultiPolygon" ? g.coordinates : [];
    for (const p of polys) out.push(p[0].map(toLocal));
  }
  intents = out;
  dirty = true;
}

// ---- network Remote ID (F3411): what a display provider would see, from /rid/v2/uss/flights ----------
function fromLocal(x, y) {
  const o = world.origin, k = Math.PI / 180;
  return [o.lat + y / (k * 6378137), o.lon + x / (k * 6378137 * Math.cos(o.lat * k))];
}
let remoteId = [];  // {x, y, text} of each flight in the view, ENU m
async function refreshRemoteId() {
  // the world's bounds, at most 4.9 km square about their centre (F3411 refuses a view over 7 km across)
  const [x0, y0, x1, y1] = world.bounds, cx = (x0 + x1) / 2, cy = (y0 + y1) / 2, h = 2450;
  const [lat0, lng0] = fromLocal(Math.max(x0, cx - h), Math.max(y0, cy - h));
  const [lat1, lng1] = fromLocal(Math.min(x1, cx + h), Math.min(y1, cy + h));
  const box = [lat0, lng0, lat1, lng1].map((v) => v.toFixed(7)).join(",");
  const answer = await api("GET", `/rid/v2/uss/flights?view=${box}`);
  remoteId = (answer.flights || []).map((f) => {
    const p = f.current_state.position;
    const [x, y] = toLocal([p.lng, p.lat]);
    return {x, y, text: `Remote ID ${f.id}: ${f.current_state.operational_status}, ${p.alt.toFixed(0)} m WGS84, ` +
      `${p.height.distance.toFixed(0)} m above ground, ${f.current_state.speed} m/s`};
  });
  dirty = true;
}
let destinations = [];  // [x, y] of the orders not yet done, ENU m

// ---- vehicles: the feed's frames merged into `fleet` ---------------------------------------------------
function applyVehicles(f, bytes) {
  keep(live.stats.messages, {full: !!f.full, bytes, vehicles: f.vehicles.length}, 200);
  if (f.full) {
    const ids = new Set(f.vehicles.map((v) => v.id));
    for (const id of [...fleet.keys()]) if (!ids.has(id)) fleet.delete(id);
  }
  for (const id of f.removed || []) fleet.delete(id);
  for (const change of f.vehicles) {
    const v = fleet.get(change.id) || {id: change.id};
    Object.assign(v, change);
    fleet.set(v.id, v);
  }
  dirty = true;
}

// one arrow a vehicle (pointing along its heading, from north clockwise), batched by colour
const ARROW = [[0, -1], [0.6, 0.7], [0, 0.35], [-0.6, 0.7]];
function drawVehicles() {
  const s = 0.02 * scale() * view.k;
  const ground = new Path2D(), air = new Path2D(), parcels = new Path2D();
  let n = 0, loaded = 0, flying = 0;
  for (const v of fleet.values()) {
    if (v.x === null || v.x === undefined) { v.drawnAt = null; continue; }
    const x = v.x, y = v.y;
    v.drawnAt = [x, y];
    const sx = px(x), sy = py(y);
    const h = (v.heading_deg || 0) * Math.PI / 180, cos = Math.cos(h), sin = Math.sin(h);
    const inAir = v.z !== null && v.armed;
    const path = inAir ? air : ground;
    ARROW.forEach(([ax, ay], i) => {
      const qx = sx + s * (ax * cos - ay * sin), qy = sy + s * (ax * sin + ay * cos);
      if (i) path.lineTo(qx, qy); else path.moveTo(qx, qy);
    });
    path.closePath();
    if (v.parcel) { parcels.rect(sx - 0.3 * s, sy - 0.3 * s, 0.6 * s, 0.6 * s); loaded += 1; }
    flying += inAir ? 1 : 0;
    n += 1;
  }
  ctx.lineWidth = 0.8;
  ctx.strokeStyle = COLOURS.vehicleEdge;
  for (const [path, colour] of [[ground, COLOURS.ground], [air, COLOURS.air]]) {
    ctx.fillStyle = colour;
    ctx.fill(path);
    ctx.stroke(path);
  }
  ctx.fillStyle = COLOURS.parcel;
  ctx.fill(parcels);
  Object.assign(live.drawn, {vehicles: n, loaded, air: flying});
}

function drawOverlays() {
  ctx.lineWidth = 1;
  ctx.fillStyle = COLOURS.intent;
  ctx.strokeStyle = COLOURS.intentEdge;
  ctx.beginPath();
  for (const p of intents) ring(ctx, p);
  ctx.fill();
  ctx.stroke();
  const r = 0.008 * scale() * view.k;
  ctx.lineWidth = 1.5;
  ctx.strokeStyle = COLOURS.dest;
  ctx.beginPath();
  for (const [x, y] of destinations) { ctx.moveTo(px(x) + r, py(y)); ctx.arc(px(x), py(y), r, 0, 2 * Math.PI); }
  ctx.stroke();
  const q = 0.012 * scale() * view.k;
  ctx.strokeStyle = COLOURS.rid;
  ctx.beginPath();
  for (const f of remoteId) { ctx.moveTo(px(f.x) + q, py(f.y)); ctx.arc(px(f.x), py(f.y), q, 0, 2 * Math.PI); }
  ctx.stroke();
  Object.assign(live.drawn, {intents: intents.length, destinations: destinations.length, remoteId: remoteId.length});
}

// the one animation loop
let lastFrameAt = null;
function frame(t) {
  requestAnimationFrame(frame);
  if (lastFrameAt !== null) keep(live.stats.frameIntervalMs, t - lastFrameAt, 600);
  lastFrameAt = t;
  live.drawn.frames += 1;
  if (!world) return;
  const t0 = performance.now();
  fitView();
  if (!dirty) return;
  dirty = false;
  ctx.setTransform(view.dpr, 0, 0, view.dpr, 0, 0);
  ctx.clearRect(0, 0, view.w, view.h);
  drawOverlays();
  drawVehicles();
  live.drawn.draws += 1;
  keep(live.stats.drawMs, performance.now() - t0, 600);
}
requestAnimationFrame(frame);

// the tooltip: the vehicle (or else the building) under the pointer
function inside([x, y], points) {
  let odd = false;
  for (let i = 0, j = points.length - 1; i < points.length; j = i++) {
    const [xi, yi] = points[i], [xj, yj] = points[j];
    if ((yi > y) !== (yj > y) && x < xi + (y - yi) * (xj - xi) / (yj - yi)) odd = !odd;
  }
  return odd;
}
canvas.addEventListener("mousemove", (ev) => {
  if (!world) return;
  const p = toWorld(ev.clientX, ev.clientY), reach = 0.02 * scale();
  let best = null, bestD = reach;
  for (const v of fleet.values()) {
    if (!v.drawnAt) continue;
    const d = Math.hypot(v.drawnAt[0] - p[0], v.drawnAt[1] - p[1]);
    if (d < bestD) { best = v; bestD = d; }
  }
  const rid = remoteId.find((f) => Math.hypot(f.x - p[0], f.y - p[1]) < 0.012 * scale());
  if (best) {
    canvas.title = `${best.id} ${best.mode} ${best.battery_pct ?? "?"}%` + (best.parcel ? ` carrying ${best.parcel}` : "") +
      (best.leg ? ` leg ${best.leg.order}/${best.leg.index}` : "");
    return;
  }
  if (rid) { canvas.title = rid.text; return; }
  const b = world.buildings.find((w) => inside(p, w.footprint));
  canvas.title = b ? `${b.id || "building"} ${b.height_m.toFixed(0)} m` : "";
});

// ---- orders, alerts, timeline -------------------------------------------------------------------------
async function refreshOrders() {
  const data = await api("GET", "/orders");
  nowS = data.now_s;
  $("clock").textContent = `t = ${nowS.toFixed(0)} s`;
  const body = $("orders").querySelector("tbody");
  const open = [];
  for (const o of data.orders) {
    orders.set(o.id, o);
    let tr = body.querySelector(`tr[data-id="${o.id}"]`);
    if (!tr) {
      tr = document.createElement("tr");
      tr.dataset.id = o.id;
      tr.innerHTML = `<td>${o.id}</td><td class="status"></td><td class="eta"></td><td class="handoffs"></td>` +
        `<td><button class="cancel">cancel</button></td>`;
      tr.querySelector(".cancel").addEventListener("click", () =>
        api("DELETE", `/orders/${o.id}`).then(refreshOrders).catch((e) => alertLine(`cancel ${o.id}: ${e.message}`)));
      body.prepend(tr);
    }
    const st = tr.querySelector(".status");
    st.textContent = o.status;
    st.className = `status status-${o.status}`;
    tr.querySelector(".eta").textContent = o.eta_s === null ? "-" : o.eta_s.toFixed(0);
    tr.querySelector(".handoffs").textContent = o.handoffs;
    tr.querySelector(".cancel").disabled = !["pending", "scheduled"].includes(o.status);
    if (o.destination && !["delivered", "cancelled", "lost"].includes(o.status)) open.push(o.destination);
  }
  destinations = open;
  dirty = true;
  drawTimeline(data.orders);
}

function drawTimeline(list) {
  const svg = $("timeline");
  svg.replaceChildren();
  const legs = list.flatMap((o) => o.legs.filter((l) => l.started_at_s !== null).map((l) => ({...l, order: o.id})));
  if (!legs.length) return;
  const drones = [...new Set(legs.map((l) => l.drone))].sort();
  const t0 = Math.min(...legs.map((l) => l.started_at_s));
  const t1 = Math.max(nowS, ...legs.map((l) => l.started_at_s + (l.planned_s || 0)));
  const w = svg.clientWidth || 800, h = svg.clientHeight || 150, left = 60;
  const row = Math.min(16, (h - 4) / drones.length);
  const x = (t) => left + (w - left - 6) * (t - t0) / Math.max(1, t1 - t0);
  drones.forEach((d, i) => { el("text", {class: "tl-label", x: 2, y: 2 + i * row + row * 0.75}, svg).textContent = d; });
  for (const l of legs) {
    const y = 2 + drones.indexOf(l.drone) * row;
    if (l.planned_s) {
      el("rect", {class: "tl-planned", x: x(l.started_at_s), y: y + row * 0.1, height: row * 0.25,
        width: Math.max(1, x(l.started_at_s + l.planned_s) - x(l.started_at_s))}, svg);
    }
    const end = l.ended_at_s ?? nowS;
    el("title", {}, el("rect", {class: "tl-flown", x: x(l.started_at_s), y: y + row * 0.4, height: row * 0.45,
      width: Math.max(1, x(end) - x(l.started_at_s))}, svg)).textContent = `${l.order} leg ${l.index}`;
  }
}

function alertLine(text) {
  const li = document.createElement("li");
  li.textContent = text;
  $("alerts").prepend(li);
  while ($("alerts").children.length > 100) $("alerts").lastChild.remove();
}

// ---- the order form -------------------------------------------------------------------------------------
canvas.addEventListener("click", (ev) => {
  if (!world) return;
  const [x, y] = toWorld(ev.clientX, ev.clientY);
  $("order-x").value = x.toFixed(1);
  $("order-y").value = y.toFixed(1);
});
$("order-form").addEventListener("submit", async (ev) => {
  ev.preventDefault();
  const body = {destination: {x: Number($("order-x").value), y: Number($("order-y").value)},
    priority: Number($("order-priority").value || 0)};
  try {
    const o = await api("POST", "/orders", body);
    $("order-result").textContent = `order ${o.id}: ${o.status}, ETA ${o.eta_s === null ? "-" : o.eta_s.toFixed(0)} s`;
    $("order-result").dataset.id = o.id;
    refreshOrders();
  } catch (e) {
    $("order-result").textContent = e.message;
  }
});

// ---- the feed ---------------------------------------------------------------------------------------------
function connect() {
  const ws = new WebSocket(`${location.protocol === "https:" ? "wss" : "ws"}://${location.host}/ws`, ["bearer", token]);
  let pending = null;
  ws.onopen = () => { $("link").textContent = "live"; $("link").className = "good"; };
  ws.onclose = () => { $("link").textContent = "reconnecting"; $("link").className = "bad"; setTimeout(connect, 2000); };
  ws.onmessage = (m) => {
    const f = JSON.parse(m.data);
    if (f.type === "vehicles") {
      if (f.t_s !== null && f.t_s !== undefined) nowS = f.t_s;
      applyVehicles(f, m.data.length);
      return;
    }
    if (f.type === "alert") {
      alertLine(`t=${(f.t_s || 0).toFixed(0)} ${f.kind} ${f.vehicle || ""} ${f.job || ""} ` +
        `${f.reason || f.failure || f.detail || ""}`);
    }
    if (f.kind === "no-fly-added") api("GET", "/world").then((w) => { world = w; backgroundStale = true; });
    if (!pending) pending = setTimeout(() => { pending = null; refreshOrders(); }, 300);
  };
}

async function start() {
  if (!token) { askToken(); return; }
  world = await api("GET", "/world");
  await refreshOrders();
  connect();
  setInterval(() => refreshOrders().catch(() => {}), 2000);
  setInterval(() => refreshIntents().catch(() => {}), 2000);
  setInterval(() => refreshRemoteId().catch(() => {}), 2000);
}
start().catch((e) => alertLine(`start: ${e.message}`));
