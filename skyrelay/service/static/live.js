// The live page of skyrelay serve: plain SVG in the world's local ENU frame (metres; y up, so the map
// flips y), no library, nothing loaded from the internet. The token comes from the address's
// #token=... fragment (never sent to the server) or the form in the header; the API gets it as
// "Authorization: Bearer", the WebSocket as its second subprotocol ("bearer", token).
"use strict";

const NS = "http://www.w3.org/2000/svg";
const $ = (id) => document.getElementById(id);
let token = new URLSearchParams(location.hash.slice(1)).get("token") || sessionStorage.getItem("skyrelay-token");
let world = null;
let nowS = 0;
const orders = new Map();

function el(tag, attrs, parent) {
  const e = document.createElementNS(NS, tag);
  for (const [k, v] of Object.entries(attrs || {})) e.setAttribute(k, v);
  if (parent) parent.appendChild(e);
  return e;
}
const pts = (ring) => ring.map(([x, y]) => `${x.toFixed(1)},${(-y).toFixed(1)}`).join(" ");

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

// ---- the world --------------------------------------------------------------------------------------
function drawWorld() {
  const [x0, y0, x1, y1] = world.bounds;
  const pad = 0.03 * Math.max(x1 - x0, y1 - y0);
  $("map").setAttribute("viewBox", `${x0 - pad} ${-y1 - pad} ${x1 - x0 + 2 * pad} ${y1 - y0 + 2 * pad}`);
  for (const g of ["cells", "buildings", "nofly", "stations"]) $(g).replaceChildren();
  for (const c of world.cells) el("polygon", {class: "cell", points: pts(c)}, $("cells"));
  for (const b of world.buildings) {
    el("title", {}, el("polygon", {class: "building", points: pts(b.footprint)}, $("buildings"))).textContent =
      `${b.id || "building"} ${b.height_m.toFixed(0)} m`;
  }
  drawNoFly();
  const r = 0.006 * Math.max(x1 - x0, y1 - y0);
  for (const [x, y] of world.stations) el("rect", {class: "station", x: x - r, y: -y - r, width: 2 * r, height: 2 * r},
    $("stations"));
  for (const d of world.depots) el("circle", {class: "depot", cx: d.x, cy: -d.y, r: 1.6 * r}, $("stations"));
}
function drawNoFly() {
  $("nofly").replaceChildren();
  for (const z of world.no_fly) el("polygon", {class: "nofly", points: pts(z.footprint)}, $("nofly"));
}
function scale() {
  const [x0, , x1] = world.bounds;
  return Math.max(x1 - x0, world.bounds[3] - world.bounds[1]);
}

// lon/lat (the intents' GeoJSON) to the local frame: equirectangular about the origin, good to well
// under a metre across a city for drawing
function toLocal([lon, lat]) {
  const o = world.origin, k = Math.PI / 180;
  return [(lon - o.lon) * k * 6378137 * Math.cos(o.lat * k), (lat - o.lat) * k * 6378137];
}
async function drawIntents() {
  const fc = await api("GET", "/intents");
  $("intents").replaceChildren();
  for (const f of fc.features || []) {
    if ((f.properties || {}).state === "Ended") continue;  // active intents only (ours: F3548 has no Ended)
    const g = f.geometry || {};
    const polys = g.type === "Polygon" ? [g.coordinates] : g.type === "MultiPolygon" ? g.coordinates : [];
    for (const p of polys) el("polygon", {class: "intent", points: pts(p[0].map(toLocal))}, $("intents"));
  }
}

// ---- network Remote ID (F3411): what a display provider would see, from /rid/v2/uss/flights ----------
function fromLocal(x, y) {
  const o = world.origin, k = Math.PI / 180;
  return [o.lat + y / (k * 6378137), o.lon + x / (k * 6378137 * Math.cos(o.lat * k))];
}
async function drawRemoteId() {
  // the world's bounds, at most 4.9 km square about their centre (F3411 refuses a view over 7 km across)
  const [x0, y0, x1, y1] = world.bounds, cx = (x0 + x1) / 2, cy = (y0 + y1) / 2, h = 2450;
  const [lat0, lng0] = fromLocal(Math.max(x0, cx - h), Math.max(y0, cy - h));
  const [lat1, lng1] = fromLocal(Math.min(x1, cx + h), Math.min(y1, cy + h));
  const view = [lat0, lng0, lat1, lng1].map((v) => v.toFixed(7)).join(",");
  const answer = await api("GET", `/rid/v2/uss/flights?view=${view}`);
  $("remote-id").replaceChildren();
  const r = 0.012 * scale();
  for (const f of answer.flights || []) {
    const p = f.current_state.position;
    const [x, y] = toLocal([p.lng, p.lat]);
    el("title", {}, el("circle", {class: "rid", cx: x, cy: -y, r}, $("remote-id"))).textContent =
      `Remote ID ${f.id}: ${f.current_state.operational_status}, ${p.alt.toFixed(0)} m WGS84, ` +
      `${p.height.distance.toFixed(0)} m above ground, ${f.current_state.speed} m/s`;
  }
}

// ---- vehicles -----------------------------------------------------------------------------------------
function drawVehicles(vehicles) {
  const s = 0.02 * scale();
  for (const v of vehicles) {
    if (v.x === null) continue;
    let g = $(`v-${v.id}`);
    if (!g) {
      g = el("g", {id: `v-${v.id}`, class: "vehicle"}, $("vehicles"));
      el("polygon", {class: "body", points: `0,${-s} ${0.6 * s},${0.7 * s} 0,${0.35 * s} ${-0.6 * s},${0.7 * s}`}, g);
      el("rect", {class: "parcel", x: -0.3 * s, y: -0.3 * s, width: 0.6 * s, height: 0.6 * s}, g);
      el("title", {}, g);
    }
    g.setAttribute("transform", `translate(${v.x},${-v.y}) rotate(${v.heading_deg || 0})`);
    g.dataset.x = v.x;
    g.dataset.y = v.y;
    g.dataset.parcel = v.parcel || "";
    g.classList.toggle("air", v.z !== null && v.armed);
    g.classList.toggle("loaded", !!v.parcel);
    g.querySelector("title").textContent = `${v.id} ${v.mode} ${v.battery_pct ?? "?"}%` +
      (v.parcel ? ` carrying ${v.parcel}` : "") + (v.leg ? ` leg ${v.leg.order}/${v.leg.index}` : "");
  }
}

// ---- orders, alerts, timeline -------------------------------------------------------------------------
async function refreshOrders() {
  const data = await api("GET", "/orders");
  nowS = data.now_s;
  $("clock").textContent = `t = ${nowS.toFixed(0)} s`;
  const body = $("orders").querySelector("tbody");
  $("destinations").replaceChildren();
  const r = 0.008 * scale();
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
    if (o.destination && !["delivered", "cancelled", "lost"].includes(o.status)) {
      el("circle", {class: "dest", cx: o.destination[0], cy: -o.destination[1], r}, $("destinations"));
    }
  }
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
$("map").addEventListener("click", (ev) => {
  const p = $("map").createSVGPoint();
  p.x = ev.clientX;
  p.y = ev.clientY;
  const q = p.matrixTransform($("map").getScreenCTM().inverse());
  $("order-x").value = q.x.toFixed(1);
  $("order-y").value = (-q.y).toFixed(1);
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
      nowS = f.t_s;
      drawVehicles(f.vehicles);
      return;
    }
    if (f.type === "alert") {
      alertLine(`t=${(f.t_s || 0).toFixed(0)} ${f.kind} ${f.vehicle || ""} ${f.job || ""} ` +
        `${f.reason || f.failure || f.detail || ""}`);
    }
    if (f.kind === "no-fly-added") api("GET", "/world").then((w) => { world = w; drawNoFly(); });
    if (!pending) pending = setTimeout(() => { pending = null; refreshOrders(); }, 300);
  };
}

async function start() {
  if (!token) { askToken(); return; }
  world = await api("GET", "/world");
  drawWorld();
  await refreshOrders();
  connect();
  setInterval(() => refreshOrders().catch(() => {}), 2000);
  setInterval(() => drawIntents().catch(() => {}), 2000);
  setInterval(() => drawRemoteId().catch(() => {}), 2000);
}
start().catch((e) => alertLine(`start: ${e.message}`));
