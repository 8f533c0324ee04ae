// SATI's page: the websocket, the operator's flow (select -> act -> target -> confirm) and
// the window.sati hooks the browser tests use (docs/gui.md).
import { SceneView, PATHS, yawOf } from "./scene_view.js";
import { TargetMarker } from "./target_marker.js";
import * as P from "./panels.js";

const PROTOCOL = 1;
const RECONNECT_MS = 2000;       // after a lost connection, try again this often
const CLICK_SLOP_PX = 5;          // a press that moves further is a camera drag, not a click
const $ = (id) => document.getElementById(id);
// The actions valid in each state, and what an object's menu offers, come from the engine's
// action registry in the welcome message.
let ACTIONS_BY_STATE = {};
let MENUS = {};

const app = {
  ws: null, clientId: null, control: false, holder: null,
  state: "unknown", held: null, tableZ: 0.75, sceneReady: false,
  mode: null,            // null | {kind:"choose", action} | {kind:"dialog", action, objectId}
  menuFor: null, requestId: 0, pongs: new Map(), pending: new Map(), preview: null, lastError: null,
  stats: { transformTimes: [], clickAt: null, menuShownAt: null, menuPaintedAt: null,
           menuCheckedAt: null, confirmAt: null, motionAt: null, messages: 0, binary: 0 },
};

const view = new SceneView($("viewer"), $("labels"));
const marker = new TargetMarker(view, app.tableZ, (pose, final) => onTargetMoved(pose, final));

// ------------------------------------------------------------------ websocket
function connect() {
  const ws = new WebSocket(`${location.protocol === "https:" ? "wss" : "ws"}://${location.host}/ws${location.search}`);
  ws.binaryType = "arraybuffer";
  ws.onopen = () => ws.send(JSON.stringify({ type: "hello", protocol: PROTOCOL }));
  ws.onmessage = (ev) => {
    if (typeof ev.data !== "string") { app.stats.binary++; view.handleBinary(ev.data); return; }
    app.stats.messages++;
    let msg;
    try { msg = JSON.parse(ev.data); } catch (e) { console.warn("bad message from server", e); return; }
    const fn = HANDLERS[msg.type];
    if (fn) fn(msg); else console.warn("unknown message", msg.type);
  };
  ws.onclose = (ev) => {
    document.body.dataset.connected = "no";
    if (ev.code === 4001 || ev.code === 1008) {  // refused for good (protocol mismatch, policy)
      $("scene-status").textContent = `disconnected: ${ev.reason || ev.code}`;
      return;
    }
    $("scene-status").textContent = `disconnected (${ev.code}); reconnecting…`;
    setTimeout(connect, RECONNECT_MS);
  };
  app.ws = ws;
}

function send(msg) {
  if (app.ws && app.ws.readyState === WebSocket.OPEN) app.ws.send(JSON.stringify(msg));
}

function request(msg) {
  const id = ++app.requestId;
  send({ ...msg, request_id: id });
  return id;
}

const HANDLERS = {
  welcome(m) {
    app.clientId = m.client_id;
    document.body.dataset.connected = "yes";
    $("log-panel").innerHTML = "";
    document.body.dataset.clientId = String(m.client_id);
    if (m.table) { app.tableZ = m.table.top_z; marker.tableZ = m.table.top_z; }
    ACTIONS_BY_STATE = m.actions.by_state;
    MENUS = m.actions.menus;
    P.setActionLabels(m.actions.actions);
    setState(m.state, m.held);
    view.setObjects(m.objects);
    for (const l of m.log) P.addLog(l.time, l.level, l.message);
  },
  scene_ready() {
    app.sceneReady = true;
    $("scene-status").textContent = "";
    requestAnimationFrame(() => requestAnimationFrame(() => { document.body.dataset.sceneReady = "yes"; }));
  },
  refused(m) { P.addLog(Date.now() / 1000, "warning", m.reason); showError(m.reason); },
  control(m) { app.control = m.you; app.holder = m.holder; P.setControlBadge(m.you, m.holder); updateButtons(); },
  transforms(m) {
    const now = performance.now();
    const s = app.stats;
    s.transformTimes.push(now);
    if (s.transformTimes.length > 300) s.transformTimes.shift();
    if (s.confirmAt !== null && s.motionAt === null && now > s.confirmAt) s.motionAt = now;
    view.applyTransforms(m.paths, m.matrices);
  },
  objects(m) { view.setObjects(m.objects); },
  state(m) { setState(m.state, m.held); },
  log(m) { P.addLog(m.time, m.level, m.message); },
  error(m) { showError(m.message); },
  progress(m) { P.setProgress(m.action, m.fraction, m.phase); },
  action_started(m) { P.setProgress(m.action, 0, "starting"); },
  action_finished() {},
  action_accepted(m) { P.setProgress(m.action, 0, "starting"); },
  action_result(m) {
    P.setProgress(null);
    const r = m.result || {};
    setState(m.state, m.held);
    if (!r.ok) {
      showError((r.error && r.error.message) || `${m.action} failed`);
    } else if (m.state === "tooled" && app.control && app.mode === null) {
      showSubactions();
    }
  },
  menu(m) { fillMenu(m); },
  feasibility(m) { showFeasibility(m); },
  preview(m) { playPreview(m); },
  pong(m) { const r = app.pongs.get(m.t); if (r) { app.pongs.delete(m.t); r(performance.now() - m.t); } },
  event() {},
};

// ------------------------------------------------------------------ state
function setState(state, held) {
  app.state = state;
  app.held = held || null;
  P.setStateBadge(state);
  P.setHeldBadge(app.held);
  if (state !== "tooled") $("subaction-popup").hidden = true;
  if (state === "executing") closeMenu();
  else P.setProgress(null);
  updateButtons();
}

function updateButtons() {
  const c = app.control;
  $("stop-button").disabled = !(c && app.state === "executing");
  $("undo-button").disabled = !(c && (ACTIONS_BY_STATE[app.state] || []).includes("undo"));
  $("perceive-button").disabled = !(c && app.state !== "executing");
  $("reset-button").disabled = !(c && app.state !== "executing");
  $("confirm-button").disabled = !c;
}

function showError(message) {
  app.lastError = message;
  P.showError(message);
}

// ------------------------------------------------------------------ picking and the menu
let press = null;
$("viewer").addEventListener("pointerdown", (e) => { press = { x: e.clientX, y: e.clientY, button: e.button, marker: marker.drag !== null }; }, { capture: true });
$("viewer").addEventListener("pointerup", (e) => {
  if (!press || press.marker || marker.drag) { press = null; return; }
  const moved = Math.hypot(e.clientX - press.x, e.clientY - press.y) > CLICK_SLOP_PX;
  press = null;
  if (!moved) onViewClick(e);
}, { capture: true });
$("viewer").addEventListener("contextmenu", (e) => e.preventDefault());

function onViewClick(e) {
  const id = view.pickObject(e);
  if (app.mode && app.mode.kind === "choose") {
    if (id) { const action = app.mode.action; app.mode = null; view.select(id); openDialog(action, id); }
    return;
  }
  if (app.mode && app.mode.kind === "dialog") return;  // the dialog owns the view until closed
  if (!id) { closeMenu(); view.select(null); return; }
  app.stats.clickAt = e.timeStamp;  // when the button went up (same clock as performance.now)
  // The menu first, the 3D highlight one frame later: in software WebGL a scene render can
  // take a few hundred ms and would hold the menu's paint back.
  openMenu(id, e.clientX, e.clientY);
  requestAnimationFrame(() => { if (app.menuFor === id) view.select(id); });
}

function openMenu(id, x, y) {
  const menu = $("action-menu");
  const obj = view.objects.get(id);
  menu.innerHTML = "";
  const header = document.createElement("li");
  header.className = "header";
  header.textContent = obj ? obj.name : id;
  menu.appendChild(header);
  for (const action of MENUS[app.state] || []) {
    const li = document.createElement("li");
    li.dataset.testid = `menu-${action}`;
    li.dataset.action = action;
    li.textContent = P.ACTION_LABELS[action];
    if (action !== "undo" && action !== "place") {
      const c = document.createElement("span"); c.className = "checking"; c.textContent = "checking…"; li.appendChild(c);
    }
    if (!app.control) { li.classList.add("disabled"); li.title = "another viewer holds control"; }
    li.addEventListener("click", () => { if (!li.classList.contains("disabled")) chooseAction(action, id); });
    menu.appendChild(li);
  }
  menu.style.left = `${Math.min(x + 8, window.innerWidth - 240)}px`;
  menu.style.top = `${Math.min(y + 8, window.innerHeight - 200)}px`;
  menu.hidden = false;
  menu.dataset.objectId = id;
  app.menuFor = id;
  app.stats.menuShownAt = performance.now();
  app.stats.menuPaintedAt = app.stats.menuCheckedAt = null;
  requestAnimationFrame(() => { app.stats.menuPaintedAt = performance.now(); });
  request({ type: "menu", object_id: id });
}

function fillMenu(m) {
  const menu = $("action-menu");
  if (menu.hidden || menu.dataset.objectId !== m.object_id) return;
  for (const item of m.items) {
    const li = menu.querySelector(`[data-action="${item.action}"]`);
    if (!li) continue;
    li.querySelectorAll(".checking").forEach((c) => c.remove());
    if (!item.ok) {
      li.classList.add("disabled");
      li.dataset.disabled = "yes";
      const r = document.createElement("span");
      r.className = "reason";
      r.dataset.testid = `menu-reason-${item.action}`;
      r.textContent = item.reason;
      li.appendChild(r);
    }
  }
  menu.dataset.checked = "yes";
  app.stats.menuCheckedAt = performance.now();
}

function closeMenu() { $("action-menu").hidden = true; $("action-menu").dataset.checked = "no"; app.menuFor = null; }

function chooseAction(action, objectId) {
  closeMenu();
  $("subaction-popup").hidden = true;
  if (action === "pick" || action === "undo" || action === "stop") {
    if ($("toggle-preview").checked && action === "pick") { openDialog(action, objectId); return; }
    runAction(action, action === "pick" ? { id: objectId } : {});
    return;
  }
  if ((action === "stack" || action === "use_as_tool") && !objectId) {
    app.mode = { kind: "choose", action };
    P.setHint(action === "stack" ? "Click the object to stack on." : "Click the object to push with the tool.");
    return;
  }
  openDialog(action, objectId);
}

function showSubactions() {
  $("subaction-title").textContent = app.held ? `Holding ${app.held.name}. What next?` : "What next?";
  $("subaction-popup").hidden = false;
}

document.querySelectorAll("#subaction-popup button").forEach((b) =>
  b.addEventListener("click", () => chooseAction(b.dataset.action, null)));

// ------------------------------------------------------------------ target / confirm dialog
function openDialog(action, objectId) {
  const obj = objectId ? view.objects.get(objectId) : null;
  app.mode = { kind: "dialog", action, objectId };
  app.preview = stopPreview(app.preview);
  const held = app.held;
  const titles = {
    pick: `Pick ${obj ? obj.name : ""}`, push: `Push ${obj ? obj.name : ""} to the marker`,
    place: `Place ${held ? held.name : "the held object"} at the marker`,
    use_as_tool: `Push ${obj ? obj.name : ""} with ${held ? held.name : "the tool"} to the marker`,
    stack: `Stack ${held ? held.name : "the held object"} on ${obj ? obj.name : ""}`,
  };
  $("target-title").textContent = titles[action] || action;
  $("target-feasibility").textContent = "";
  $("target-feasibility").className = "";
  delete $("target-feasibility").dataset.ok;
  const usesMarker = action === "push" || action === "place" || action === "use_as_tool";
  $("target-dialog").querySelector(".fields").hidden = !usesMarker;
  $("target-help").hidden = !usesMarker;
  $("target-yaw-label").hidden = action === "use_as_tool";
  $("stack-choice").hidden = action !== "stack";
  $("target-dialog").hidden = false;
  $("target-dialog").dataset.action = action;
  if (usesMarker) {
    const ghostOf = action === "place" ? held : obj;
    const start = startPose(action, obj);
    marker.show(start, { ghostSize: ghostOf && ghostOf.size, ghostColor: ghostOf ? rgbHex(ghostOf.color) : 0x33aaff,
                         withRing: action !== "use_as_tool" });
    onTargetMoved(marker.pose, true);
  } else if (action === "stack") {
    showStackGhosts(obj);
    checkFeasibility();
  } else if ($("toggle-preview").checked) {
    requestPreview();
  }
  P.setHint(usesMarker ? "Drag the marker (or type x, y, yaw), then Confirm." : "Confirm or Cancel.");
}

function startPose(action, obj) {
  if (action === "place" && app.held) {
    // beside where it was picked up, kept on the table
    return { x: clamp(app.held.position[0], 0.45, 0.8), y: clamp(app.held.position[1] - 0.15, -0.4, 0.4), yaw: yawOf(app.held.orientation) };
  }
  if (obj) return { x: obj.position[0], y: clamp(obj.position[1] + 0.12, -0.45, 0.45), yaw: yawOf(obj.orientation) };
  return { x: 0.6, y: 0, yaw: 0 };
}

function closeDialog() {
  $("target-dialog").hidden = true;
  marker.hide();
  clearStackGhosts();
  app.preview = stopPreview(app.preview);
  app.mode = null;
  P.setHint("Click an object to act on it.");
}

function onTargetMoved(pose, final) {
  $("target-x").value = pose.x.toFixed(3);
  $("target-y").value = pose.y.toFixed(3);
  $("target-yaw").value = ((pose.yaw * 180) / Math.PI).toFixed(1);
  if (final) {
    checkFeasibility();
    if ($("toggle-preview").checked) requestPreview();
  }
}

for (const id of ["target-x", "target-y", "target-yaw"]) {
  $(id).addEventListener("change", () => {
    const x = parseFloat($("target-x").value), y = parseFloat($("target-y").value);
    const yaw = (parseFloat($("target-yaw").value) * Math.PI) / 180;
    if ([x, y, yaw].every(Number.isFinite)) marker.set({ x, y, yaw }, true, true);
  });
}

function currentArgs() {
  const m = app.mode;
  if (!m || m.kind !== "dialog") return null;
  const { x, y, yaw } = marker.pose;
  switch (m.action) {
    case "pick": return { id: m.objectId };
    case "push": return { id: m.objectId, x, y, yaw };
    case "place": return { x, y, yaw };
    case "use_as_tool": return { target_id: m.objectId, x, y };
    case "stack": return { on_id: m.objectId, orientation: stackOrientation() };
    default: return {};
  }
}

function checkFeasibility() {
  const args = currentArgs();
  if (!args || app.mode.action === "pick") return;
  const el = $("target-feasibility");
  el.textContent = "checking…";
  el.className = "";
  el.dataset.ok = "pending";  // until the answer to this very request arrives
  app.lastFeasibilityId = request({ type: "feasibility", action: app.mode.action, args });
}

function showFeasibility(m) {
  if (!app.mode || app.mode.kind !== "dialog" || m.action !== app.mode.action) return;
  if (m.request_id !== undefined && m.request_id !== app.lastFeasibilityId) return;  // an older target's answer
  const el = $("target-feasibility");
  el.textContent = m.ok ? "reachable" : m.reason;
  el.className = m.ok ? "good" : "bad";
  el.dataset.ok = m.ok ? "yes" : "no";
}

$("confirm-button").addEventListener("click", () => {
  const args = currentArgs();
  if (!args) return;
  const action = app.mode.action;
  closeDialog();
  view.select(null);
  runAction(action, args);
});
$("cancel-button").addEventListener("click", () => { closeDialog(); view.select(null); });
$("preview-button").addEventListener("click", () => requestPreview());
document.querySelectorAll('input[name="stack-orientation"]').forEach((r) => r.addEventListener("change", () => { highlightStackGhost(); checkFeasibility(); }));

function runAction(action, args) {
  app.stats.confirmAt = performance.now();
  app.stats.motionAt = null;
  request({ type: "action", action, args });
}

// ------------------------------------------------------------------ stack ghosts
let stackGhosts = [];
function stackOrientation() { return Number(document.querySelector('input[name="stack-orientation"]:checked').value); }

function showStackGhosts(on) {
  clearStackGhosts();
  if (!on || !app.held) return;
  const size = app.held.size;
  const z = on.position[2] + on.size[2] / 2 + size[2] / 2 + 0.005;
  const yaw = yawOf(on.orientation);
  for (const k of [0, 1]) {
    const g = view.makeGhost(size, k === 0 ? 0x33aaff : 0xff44aa, 0.35);
    view.placeGhost(g, on.position[0], on.position[1], z + k * (size[2] + 0.01), yaw + (k * Math.PI) / 2);
    stackGhosts.push(g);
  }
  highlightStackGhost();
}

function highlightStackGhost() {
  const k = stackOrientation();
  stackGhosts.forEach((g, i) => { g.material.opacity = i === k ? 0.6 : 0.15; });
  view.viewer.set_dirty();
}

function clearStackGhosts() { stackGhosts.forEach((g) => view.removeOverlay(g)); stackGhosts = []; }

// ------------------------------------------------------------------ plan preview ghost
function requestPreview() {
  const args = currentArgs();
  if (!args) return;
  request({ type: "preview", action: app.mode.action, args });
}

function playPreview(m) {
  app.preview = stopPreview(app.preview);
  if (!m.ok) { $("target-feasibility").textContent = `no plan: ${m.reason}`; $("target-feasibility").className = "bad"; return; }
  if (!m.frames.length) return;
  // only the links that move: a ghost of the whole robot would hide the real one
  const last = m.frames[m.frames.length - 1];
  const moving = m.links.map((_, k) => k).filter((k) => m.frames.some((f) => f[k].some((v, i) => Math.abs(v - last[k][i]) > 1e-4)));
  const ghost = view.makeRobotGhost(moving.map((k) => m.links[k]));
  const started = performance.now();
  const state = { ghost, timer: null };
  const step = () => {
    const i = Math.floor((performance.now() - started) / 1000 / m.dt) % m.frames.length;
    for (const k of moving) {
      const link = ghost.links.get(m.links[k]);
      link.matrix.fromArray(m.frames[i][k]);
      link.matrixWorldNeedsUpdate = true;
    }
    view.viewer.set_dirty();
    state.timer = requestAnimationFrame(step);
  };
  step();
  document.body.dataset.preview = "playing";
  app.preview = state;
}

function stopPreview(p) {
  if (p) { cancelAnimationFrame(p.timer); view.removeOverlay(p.ghost.root); }
  document.body.dataset.preview = "no";
  return null;
}

// ------------------------------------------------------------------ toolbar and toggles
$("stop-button").addEventListener("click", () => runAction("stop", {}));
$("undo-button").addEventListener("click", () => { $("subaction-popup").hidden = true; runAction("undo", {}); });
$("perceive-button").addEventListener("click", () => request({ type: "perceive" }));
$("reset-button").addEventListener("click", () => { closeDialog(); request({ type: "reset_scene" }); });
$("take-control").addEventListener("click", () => send({ type: "take_control" }));
$("error-close").addEventListener("click", () => P.hideError());
$("toggle-cloud").addEventListener("change", (e) => view.setVisible(PATHS.cloud, e.target.checked));
$("toggle-boxes").addEventListener("change", (e) => view.setVisible(PATHS.objects, e.target.checked));
$("toggle-robot").addEventListener("change", (e) => view.setVisible(PATHS.robot, e.target.checked));
window.addEventListener("keydown", (e) => { if (e.key === "Escape") { closeMenu(); if (app.mode) closeDialog(); } });

function rgbHex(c) { return (Math.round(c[0] * 255) << 16) | (Math.round(c[1] * 255) << 8) | Math.round(c[2] * 255); }

function clamp(v, lo, hi) { return Math.max(lo, Math.min(hi, v)); }

// ------------------------------------------------------------------ hooks for tests (docs/gui.md)
window.sati = {
  screenPositionOf: (id) => view.screenPositionOf(id),
  worldToScreen: (p) => view.worldToScreen(p),
  markerHandles: () => (marker.visible ? marker.handles() : null),
  markerPose: () => (marker.visible ? { ...marker.pose } : null),
  objects: () => [...view.objects.values()],
  state: () => app.state,
  held: () => app.held,
  hasControl: () => app.control,
  sceneReady: () => app.sceneReady,
  lastError: () => app.lastError,
  jointRate(windowMs = 1000) {
    const t = app.stats.transformTimes, now = performance.now();
    return t.filter((x) => now - x <= windowMs).length / (windowMs / 1000);
  },
  stats: () => ({ ...app.stats, transformTimes: app.stats.transformTimes.slice() }),
  send: (msg) => send(msg),                 // raw access, for the validation tests
  ping() { const t = performance.now(); return new Promise((resolve) => { app.pongs.set(t, resolve); send({ type: "ping", t }); }); },
  resetUi() { closeMenu(); if (app.mode) closeDialog(); app.mode = null; $("subaction-popup").hidden = true; P.hideError(); view.select(null); },
  view, marker,
};

connect();
