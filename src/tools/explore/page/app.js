"use strict";
// bbm explore: every view is one request to the server, debounced, the previous request of
// the same view aborted, and numbered (view, seq) so that the server skips superseded ones.
const TOKEN = "__TOKEN__";
const COLOURS = ["#ffd75e", "#5ec8ff", "#ff6e9c", "#8dff7a", "#c49bff", "#ff9f43"];
const state = { models: [], model: null, values: {}, light: [0, 0, 1], pins: [], maps: [], seq: 0 };
const pending = {};
const $ = (id) => document.getElementById(id);

function url(path, params) {
  const q = new URLSearchParams(Object.assign({ token: TOKEN }, params));
  return path + "?" + q.toString();
}

// Fetch for a view: aborts the view's previous request; resolves null when superseded.
async function request(view, path, params) {
  if (pending[view]) pending[view].abort();
  const ctrl = new AbortController();
  pending[view] = ctrl;
  const seq = ++state.seq;
  try {
    const r = await fetch(url(path, Object.assign({ view, seq }, params)), { signal: ctrl.signal });
    if (r.status === 409) return null;
    return r;
  } catch (e) {
    if (e.name === "AbortError") return null;
    throw e;
  }
}

function debounce(f, ms) {
  let t = null;
  return (...a) => { clearTimeout(t); t = setTimeout(() => f(...a), ms); };
}

function fmt(x) { return Number(x.toPrecision(6)).toString(); }

function valueText(p, v) {
  if (v.length === 1) return fmt(v[0]);
  return "[" + v.map(fmt).join(", ") + "]";
}

// The BSDF string of the model and its slider values.
function modelString() {
  const m = state.model;
  const parts = m.params.filter((p) => state.values[p.name]).map((p) => p.name + " = " + valueText(p, state.values[p.name]));
  return m.name + "(" + parts.join(", ") + ")";
}

function range(p, i) {
  const t = p.typical;
  let lo = p.lower ? p.lower[i] : (t ? t[0] : 0);
  let hi = p.upper ? p.upper[i] : (t ? t[1] : 1);
  if (!isFinite(hi) || hi > 1e6) hi = t ? t[1] : Math.max(10, 10 * Math.abs(p.default[i]));
  if (!isFinite(lo) || lo < -1e6) lo = t ? t[0] : -hi;
  const log = lo > 0 && hi / lo >= 100;
  return { lo, hi, log };
}

function sliderRow(p, i, label) {
  const r = range(p, i);
  const row = document.createElement("div");
  row.className = "slider";
  const name = document.createElement("span");
  name.textContent = label;
  name.title = p.description;
  const s = document.createElement("input");
  s.type = "range"; s.min = 0; s.max = 1000; s.dataset.param = p.name; s.dataset.index = i;
  const n = document.createElement("input");
  n.type = "number"; n.step = "any";
  const toSlider = (v) => r.log ? Math.log(v / r.lo) / Math.log(r.hi / r.lo) : (v - r.lo) / (r.hi - r.lo);
  const fromSlider = (x) => r.log ? r.lo * Math.pow(r.hi / r.lo, x) : r.lo + x * (r.hi - r.lo);
  const show = (v) => { s.value = Math.round(1000 * Math.min(1, Math.max(0, toSlider(v)))); n.value = fmt(v); };
  show(state.values[p.name][i]);
  const set = (v) => { state.values[p.name][i] = v; updateFromSliders(); };
  s.addEventListener("input", () => { const v = fromSlider(s.value / 1000); n.value = fmt(v); set(v); });
  n.addEventListener("change", () => { const v = Number(n.value); if (isFinite(v)) { show(v); set(v); } });
  row.append(name, s, n);
  return row;
}

function colourRow(p) {
  const row = document.createElement("div");
  row.className = "slider";
  const name = document.createElement("span");
  name.textContent = p.name + " (colour)";
  const c = document.createElement("input");
  c.type = "color";
  const hex = (v) => "#" + v.map((x) => Math.round(255 * Math.min(1, Math.max(0, x))).toString(16).padStart(2, "0")).join("");
  c.value = hex(state.values[p.name]);
  c.addEventListener("input", () => {
    const v = [1, 3, 5].map((k) => parseInt(c.value.slice(k, k + 2), 16) / 255);
    state.values[p.name] = v;
    buildSliders(false);
    updateFromSliders();
  });
  row.append(name, c);
  return row;
}

function buildSliders(reset) {
  const box = $("sliders");
  box.replaceChildren();
  const m = state.model;
  if (reset) {
    state.values = {};
    for (const p of m.params) if (p.default && p.default.length && (p.kind === "Scalar" || p.kind === "Rgb" || p.kind === "Vec2")) state.values[p.name] = p.default.slice();
  }
  for (const p of m.params) {
    if (!state.values[p.name]) continue;
    if (p.kind === "Rgb") box.append(colourRow(p));
    const labels = p.kind === "Rgb" ? ["r", "g", "b"] : p.kind === "Vec2" ? ["u", "v"] : [""];
    labels.forEach((l, i) => box.append(sliderRow(p, i, l ? p.name + "." + l : p.name)));
  }
}

const updateFromSliders = debounce(() => { $("bsdf").value = modelString(); refreshAll(); }, 15);

function current() {
  return { s: $("bsdf").value.trim() };
}

async function checkBsdf(b) {
  const r = await request("bsdf", "/api/bsdf", b);
  if (!r) return false;
  const j = await r.json();
  if (r.ok) {
    $("error").hidden = true;
    $("canonical").value = j.string;
    return true;
  }
  $("error").hidden = false;
  $("error").textContent = j.error;
  return false;
}

async function drawPng(view, canvas, path, params) {
  const r = await request(view, path, params);
  if (!r || !r.ok) return false;
  const bmp = await createImageBitmap(await r.blob());
  const ctx = canvas.getContext("2d");
  ctx.drawImage(bmp, 0, 0, canvas.width, canvas.height);
  canvas.dataset.rendered = String(Number(canvas.dataset.rendered || 0) + 1);
  return true;
}

function sphere(b) {
  const [lx, ly, lz] = state.light;
  $("lightdir").textContent = "[" + state.light.map((x) => x.toFixed(2)).join(", ") + "]";
  return drawPng("sphere", $("sphere"), "/api/sphere", Object.assign({ lx, ly, lz, size: 256, stops: $("stops").value }, b));
}

// Progressive environment render: pass 0 at once, then more passes while nothing changes.
let envToken = 0;
async function env(b) {
  const mine = ++envToken;
  for (let pass = 0; pass < 32 && mine === envToken; pass++) {
    const ok = await drawPng("env", $("env"), "/api/env", Object.assign({ map: $("map").value, size: 256, pass, stops: $("stops").value }, b));
    if (!ok) return;
    $("passes").textContent = (pass + 1) * 4 + " spp";
  }
}

async function polarData(view, b) {
  const r = await request(view, "/api/polar", Object.assign({ theta: $("theta").value, n: 181 }, b));
  if (!r || !r.ok) return null;
  return r.json();
}

async function polar(b) {
  $("thetav").textContent = $("theta").value + "°";
  const sets = [];
  const all = [b].concat(state.pins.map((p) => ({ s: p })));
  for (let k = 0; k < all.length; k++) {
    const d = await polarData("polar" + k, all[k]);
    if (d) sets.push(d);
  }
  drawPolar(sets);
}

function drawPolar(sets) {
  const c = $("polar"), ctx = c.getContext("2d");
  const log = $("log").checked;
  ctx.fillStyle = "#000"; ctx.fillRect(0, 0, c.width, c.height);
  const lum = (v) => (v[0] + v[1] + v[2]) / 3;
  let max = 0;
  for (const s of sets) for (const v of s.values) max = Math.max(max, lum(v));
  if (!(max > 0)) return;
  const decades = 4;
  const radius = (v) => {
    if (!log) return v / max;
    if (v <= 0) return 0;
    return Math.max(0, 1 + Math.log10(v / max) / decades);
  };
  const cx = c.width / 2, cy = c.height - 10, R = Math.min(cx, cy) - 10;
  ctx.strokeStyle = "#444";
  for (const f of [0.25, 0.5, 0.75, 1]) { ctx.beginPath(); ctx.arc(cx, cy, R * f, Math.PI, 2 * Math.PI); ctx.stroke(); }
  const th = Number($("theta").value) * Math.PI / 180;
  ctx.strokeStyle = "#888"; ctx.beginPath(); ctx.moveTo(cx, cy); ctx.lineTo(cx - R * Math.sin(th), cy - R * Math.cos(th)); ctx.stroke();
  sets.forEach((s, k) => {
    ctx.strokeStyle = COLOURS[k % COLOURS.length];
    ctx.lineWidth = 2;
    ctx.beginPath();
    s.angles.forEach((a, i) => {
      const t = a * Math.PI / 180, r = R * radius(lum(s.values[i]));
      const x = cx + r * Math.sin(t), y = cy - r * Math.cos(t);
      if (i === 0) ctx.moveTo(x, y); else ctx.lineTo(x, y);
    });
    ctx.stroke();
  });
  c.dataset.rendered = String(Number(c.dataset.rendered || 0) + 1);
  c.dataset.max = String(max);
}

async function refreshAll() {
  const b = current();
  if (!(await checkBsdf(b))) return;
  sphere(b);
  polar(b);
  env(b);
}

function renderPins() {
  $("pins").replaceChildren(...state.pins.map((p, k) => {
    const li = document.createElement("li");
    li.textContent = p;
    li.style.color = COLOURS[(k + 1) % COLOURS.length];
    return li;
  }));
}

function lightFromMouse(e) {
  const c = $("sphere"), r = c.getBoundingClientRect();
  const x = 2 * (e.clientX - r.left) / r.width - 1, y = 1 - 2 * (e.clientY - r.top) / r.height;
  const d = x * x + y * y;
  if (d >= 1) return;
  state.light = [x, y, Math.sqrt(1 - d)];
  sphere(current());
}

async function init() {
  const [models, session] = await Promise.all([
    fetch(url("/api/models", {})).then((r) => r.json()),
    fetch(url("/api/session", {})).then((r) => r.json()),
  ]);
  state.models = models.models;
  for (const m of state.models) $("model").append(new Option(m.name, m.name));
  for (const f of session.fits) $("fit").append(new Option(f, f));
  for (const g of session.bsdfs) $("given").append(new Option(g, g));
  session.maps.forEach((m, k) => $("map").append(new Option(m, k)));
  $("map").value = session.maps.indexOf("sky") >= 0 ? String(session.maps.indexOf("sky")) : "0";
  const start = session.bsdfs.length ? null : "GGX";
  state.model = state.models.find((m) => m.name === (start || "GGX")) || state.models[0];
  $("model").value = state.model.name;
  buildSliders(true);
  $("bsdf").value = session.bsdfs.length ? session.bsdfs[0] : modelString();
  for (const g of session.bsdfs.slice(1)) state.pins.push(g);
  renderPins();
  $("model").addEventListener("change", () => {
    state.model = state.models.find((m) => m.name === $("model").value);
    buildSliders(true);
    $("bsdf").value = modelString();
    refreshAll();
  });
  $("bsdf").addEventListener("input", debounce(refreshAll, 150));
  $("fit").addEventListener("change", async () => {
    if (!$("fit").value) return;
    const r = await request("fit", "/api/bsdf", { fit: $("fit").value });
    if (r && r.ok) { $("bsdf").value = (await r.json()).string; refreshAll(); }
  });
  $("given").addEventListener("change", () => { if ($("given").value) { $("bsdf").value = $("given").value; refreshAll(); } });
  $("copy").addEventListener("click", () => { $("canonical").select(); navigator.clipboard && navigator.clipboard.writeText($("canonical").value); });
  $("pin").addEventListener("click", () => { state.pins.push($("canonical").value); renderPins(); polar(current()); });
  $("clear").addEventListener("click", () => { state.pins = []; renderPins(); polar(current()); });
  $("theta").addEventListener("input", debounce(() => polar(current()), 10));
  $("log").addEventListener("change", () => polar(current()));
  $("map").addEventListener("change", () => env(current()));
  $("stops").addEventListener("input", debounce(() => { sphere(current()); env(current()); }, 30));
  let dragging = false;
  $("sphere").addEventListener("pointerdown", (e) => { dragging = true; lightFromMouse(e); });
  window.addEventListener("pointerup", () => { dragging = false; });
  $("sphere").addEventListener("pointermove", (e) => { if (dragging) lightFromMouse(e); });
  $("status").textContent = state.models.length + " models";
  refreshAll();
}

init().catch((e) => { $("status").textContent = "error: " + e; console.error(e); });
