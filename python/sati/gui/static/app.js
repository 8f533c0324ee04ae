// SATI's page: the websocket, the operator's flow (select -> act -> target -> confirm) and
// the window.sati hooks the browser tests use (docs/gui.md).
import { SceneView, PATHS, yawOf } from "./scene_view.js";
import { TargetMarker } from "./target_marker.js";
import { CameraViews } from "./camera_views.js";
import { ObjectList } from "./object_list.js";
import { PreviewPlayer } from "./preview_player.js";
import * as P from "./panels.js";
import { TaskPanel } from "./task_panel.js";

const PROTOCOL = 1;
const RECONNECT_MS = 2000;       // after a lost connection, try again this often
const CLICK_SLOP_PX = 5;          // a press that moves further is a camera drag, not a click
const $ = (id) => document.getElementById(id);
// The actions valid in each state, and what an object's menu offers, come from the engine's
// action registry in the welcome message.
let ACTIONS_BY_STATE = {};
const STACK_COLORS = [0x33aaff, 0xff44aa];   // orientation A (aligned), B (turned 90°)
const NOTICE_MS = 6000;                        // how long a hand-off notice stays up
// The actions whose target has a yaw (the marker's ring and the yaw field); a push sets none.
const TURNS = new Set(["place"]);
// What the target dialog tells the operator to do, per action.
const DIALOG_HELP = {
  push: "Drag the marker on the table to where the object should be pushed (no turning: a push sets no yaw).",
  place: "Drag the marker on the table to where the object should go; drag its ring to turn it.",
  use_as_tool: "Drag the marker on the table to where the object should be pushed (no turning: a tool push sets no yaw).",
  stack: "Choose how the held object should sit (A or B), then Confirm.",
  pick: "Confirm or Cancel.",
};
let MENUS = {};

const app = {
  ws: null, clientId: null, control: false, holder: null,
  state: "unknown", held: null, tableZ: 0.75, sceneReady: false, canUndo: false,
  connected: false, everOpened: false, table: null, feasible: false,
  mode: null,            // null | {kind:"choose", action} | {kind:"dialog", action, objectId}
  menuFor: null, requestId: 0, pongs: new Map(), pending: new Map(), preview: null, lastError: null,
  stats: { transformTimes: [], clickAt: null, menuShownAt: null, menuPaintedAt: null,
           menuCheckedAt: null, confirmAt: null, motionAt: null, messages: 0, binary: 0 },
};

const view = new SceneView($("viewer"), $("labels"));
const marker = new TargetMarker(view, app.tableZ, (pose, final) => onTargetMoved(pose, final));
const cameras = new CameraViews(view, freeArea);
const objectList = new ObjectList($("object-list"), (id, x, y) => onObjectChosen(id, x, y, performance.now()));
const player = new PreviewPlayer(view, { box: $("preview-controls"), play: $("preview-play"),
                                         scrub: $("preview-scrub"), time: $("preview-time") });
const tasks = new TaskPanel($("side"), view, (msg) => send(msg), (a, args, id) => reviewSuggestion(a, args, id));

// The part of the window not covered by the toolbar and the side panel (CSS px).
function freeArea() {
  const side = $("side").getBoundingClientRect(), bar = $("toolbar").getBoundingClientRect();
  return { left: 0, top: bar.bottom, right: side.left, bottom: window.innerHeight };
}

// ------------------------------------------------------------------ websocket
function connect() {
  const ws = new WebSocket(`${location.protocol === "https:" ? "wss" : "ws"}://${location.host}/ws${location.search}`);
  ws.binaryType = "arraybuffer";
  ws.onopen = () => { app.everOpened = true; ws.send(JSON.stringify({ type: "hello", protocol: PROTOCOL })); };
  ws.onmessage = (ev) => {
    if (typeof ev.data !== "string") { app.stats.binary++; view.handleBinary(ev.data); return; }
    app.stats.messages++;
    let msg;
    try { msg = JSON.parse(ev.data); } catch (e) { console.warn("bad message from server", e); return; }
    const fn = HANDLERS[msg.type];
    if (fn) fn(msg); else console.warn("unknown message", msg.type);
  };
  ws.onclose = (ev) => {
    app.connected = false;
    document.body.dataset.connected = "no";
    closeMenu();
    updateButtons();
    if (ev.code === 4001 || ev.code === 1008) {  // refused for good (protocol mismatch, policy)
      $("scene-status").textContent = `Disconnected: ${ev.reason || ev.code}`;
      return;
    }
    explainRefusal().then((why) => {
      $("scene-status").textContent = why || "Connection to the robot lost; reconnecting…";
      if (!why) setTimeout(connect, RECONNECT_MS);
    });
  };
  app.ws = ws;
}

// Why the server refused this page, in plain words, or "" when it did not (a lost connection).
async function explainRefusal() {
  try {
    const r = await fetch(`/access${location.search}`, { cache: "no-store" });
    const a = await r.json();
    if (a.token_required && !a.token_ok) {
      document.body.dataset.refused = "token";
      return location.search.includes("token=")
        ? "This address has a wrong access token: open the URL that `sati run` printed (it ends with ?token=…)."
        : "This GUI needs its access token: open the full URL that `sati run` printed (it ends with ?token=…).";
    }
  } catch (e) { /* the server is down: a lost connection */ }
  return "";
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
    app.connected = true;
    tasks.connected();
    document.body.dataset.connected = "yes";
    $("log-panel").innerHTML = "";
    document.body.dataset.clientId = String(m.client_id);
    if (m.table) {
      app.tableZ = m.table.top_z; marker.tableZ = m.table.top_z; app.table = m.table;
      view.setTableFrame(m.table);
      view.setTableFrameVisible($("toggle-grid").checked);
    }
    app.canUndo = !!m.can_undo;
    if (m.speed) HANDLERS.speed({ scaling: m.speed });
    ACTIONS_BY_STATE = m.actions.by_state;
    MENUS = m.actions.menus;
    P.setActionLabels(m.actions.actions);
    view.setObjects(m.objects);
    tasks.setObjects(m.objects);
    setState(m.state, m.held);
    for (const l of m.log) P.addLog(l.time, l.level, l.message, l.replaces);
  },
  scene_ready() {
    app.sceneReady = true;
    $("scene-status").textContent = "";
    if (!cameras.current) { cameras.setContent(framedPoints()); cameras.restore(); }
    requestAnimationFrame(() => requestAnimationFrame(() => { document.body.dataset.sceneReady = "yes"; }));
  },
  refused(m) { P.addLog(Date.now() / 1000, "warning", m.reason); showError(m.reason); },
  control(m) {
    const lost = app.control && !m.you;
    app.control = m.you; app.holder = m.holder;
    P.setControlBadge(m.you, m.holder);
    if (m.notice) showNotice(m.notice);
    if (lost) { closeMenu(); if (app.mode) closeDialog(); $("subaction-popup").hidden = true; }
    updateButtons();
    updateHint();
    if (m.you) offerNextStep();
    if (m.you) tasks.refresh();
  },
  transforms(m) {
    const now = performance.now();
    const s = app.stats;
    s.transformTimes.push(now);
    if (s.transformTimes.length > 300) s.transformTimes.shift();
    if (s.confirmAt !== null && s.motionAt === null && now > s.confirmAt) s.motionAt = now;
    view.applyTransforms(m.paths, m.matrices);
  },
  objects(m) { view.setObjects(m.objects); renderObjectList(); tasks.setObjects(m.objects); if (app.control) tasks.refresh(); },
  state(m) { if (m.can_undo !== undefined) app.canUndo = m.can_undo; setState(m.state, m.held); },
  log(m) { P.addLog(m.time, m.level, m.message, m.replaces); },
  error(m) { showError(m.message); },
  progress(m) { P.setProgress(m.action, m.fraction, m.phase); },
  action_started(m) { P.setProgress(m.action, 0, "starting"); view.clearCollision(); },
  action_finished(m) { if (m.can_undo !== undefined) { app.canUndo = m.can_undo; updateButtons(); } },
  action_accepted(m) { P.setProgress(m.action, 0, "starting"); },
  action_result(m) {
    P.setProgress(null);
    const r = m.result || {};
    if (m.can_undo !== undefined) app.canUndo = m.can_undo;
    setState(m.state, m.held);
    // the operator's own Stop or Undo is what they asked for: logged, not an error window
    if (!r.ok && !m.by_operator) view.highlightCollision(m.collision);
    if (!r.ok && !m.by_operator && app.control) showError((r.error && r.error.message) || `${m.action} failed`);
  },
  speed(m) { const v = Math.round(m.scaling * 100); $("speed").value = String(v); $("speed-value").textContent = `${v}%`; },
  menu(m) { fillMenu(m); },
  feasibility(m) { showFeasibility(m); },
  preview(m) { playPreview(m); },
  pong(m) { const r = app.pongs.get(m.t); if (r) { app.pongs.delete(m.t); r(performance.now() - m.t); } },
  event(m) { if (m.kind === "task") tasks.setTask(m.data); },
  task(m) { tasks.setTask(m); },
  suggestions(m) { tasks.setSuggestions(m.items); },
  task_error(m) { tasks.showError(m.message); },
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
  updateHint();
  renderObjectList();
  offerNextStep();
}

// While something is held and nothing else is open, the after-pick pop-up is offered again
// (after a failure, an Undo or a Stop that left the object in the hand too).
function offerNextStep() {
  if (app.state === "tooled" && app.control && app.mode === null && app.connected) showSubactions();
}

function updateHint() {
  if (app.mode) return;
  if (!app.connected) P.setHint("Not connected to the robot.");
  else if (!app.control) P.setHint("Watching: another tab has control. Press Take control to act.");
  else if (app.state === "executing") P.setHint("The robot is moving: Stop or Undo.");
  else if (app.state === "tooled") P.setHint(`Holding ${app.held ? app.held.name : "an object"}: choose what to do with it.`);
  else P.setHint("Click an object to act on it.");
}

function updateButtons() {
  const c = app.control && app.connected;
  $("stop-button").disabled = !(c && app.state === "executing");
  const undoable = app.canUndo && (ACTIONS_BY_STATE[app.state] || []).includes("undo");
  $("undo-button").disabled = !(c && (app.state === "executing" || undoable));
  $("perceive-button").disabled = !(c && app.state !== "executing");
  $("reset-button").disabled = !(c && app.state !== "executing");
  $("speed").disabled = !c;
  updateConfirm();
}

// Confirm only when this tab acts and the current target's verdict says it can be done.
function updateConfirm() {
  const el = $("target-feasibility");
  const needsVerdict = app.mode && app.mode.kind === "dialog" && app.mode.action !== "pick";
  const ok = !needsVerdict || el.dataset.ok === "yes";
  $("confirm-button").disabled = !(app.control && app.connected && ok);
}

function showNotice(text) {
  const n = $("notice");
  n.textContent = text;
  n.hidden = false;
  clearTimeout(app.noticeTimer);
  app.noticeTimer = setTimeout(() => { n.hidden = true; }, NOTICE_MS);
}

function renderObjectList() { objectList.render(view.objects, app.held, app.tableZ, view.selected); }

// The world points a camera preset frames: the table top, the objects, the robot's shoulders.
function framedPoints() {
  const pts = [[0, -0.35, app.tableZ + 0.55], [0, 0.35, app.tableZ + 0.55]];  // the robot's shoulders
  if (app.table) {
    const [cx, cy] = app.table.center_xy, [sx, sy] = app.table.size;
    for (const dx of [-0.5, 0.5]) for (const dy of [-0.5, 0.5]) pts.push([cx + dx * sx, cy + dy * sy, app.table.top_z]);
  }
  for (const o of view.objects.values()) pts.push([o.position[0], o.position[1], o.position[2] + o.size[2] / 2]);
  return pts;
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
  if (!id && !(app.mode && app.mode.kind === "dialog")) { closeMenu(); if (!app.mode) { view.select(null); renderObjectList(); } return; }
  if (id) onObjectChosen(id, e.clientX, e.clientY, e.timeStamp);
}

// An object was chosen in the view or in the object list (page coordinates, event time).
function onObjectChosen(id, x, y, when) {
  if (app.mode && app.mode.kind === "choose") {
    const action = app.mode.action; app.mode = null; view.select(id); openDialog(action, id);
    return;
  }
  if (app.mode && app.mode.kind === "dialog") return;  // the dialog owns the view until closed
  $("subaction-popup").hidden = true;
  app.stats.clickAt = when;  // when the button went up (same clock as performance.now)
  // The menu first, the 3D highlight one frame later: in software WebGL a scene render can
  // take a few hundred ms and would hold the menu's paint back.
  openMenu(id, x, y);
  requestAnimationFrame(() => { if (app.menuFor === id) { view.select(id); renderObjectList(); } });
}

function openMenu(id, x, y) {
  const menu = $("action-menu");
  const obj = view.objects.get(id);
  menu.innerHTML = "";
  const header = document.createElement("li");
  header.className = "header";
  header.textContent = obj ? obj.name : id;
  menu.appendChild(header);
  for (const action of MENUS[app.state] || ACTIONS_BY_STATE[app.state] || []) {
    if (action === "undo" && !app.canUndo && app.state !== "executing") continue;  // nothing to undo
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
    if (item.plan_id) li.dataset.plan = item.plan_id;  // choosing it runs the plan this verdict came from
    const hits = item.collision && (item.collision.robot_links.length || item.collision.obstacles.length);
    if (!item.ok && hits && !menu.dataset.collision) {
      view.highlightCollision(item.collision);  // what it would hit, in red (as RViz / MoveIt)
      menu.dataset.collision = item.action;
    }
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

function closeMenu() {
  const wasOpen = !$("action-menu").hidden;
  $("action-menu").hidden = true; $("action-menu").dataset.checked = "no"; app.menuFor = null;
  if ($("action-menu").dataset.collision) { delete $("action-menu").dataset.collision; view.clearCollision(); }
  if (wasOpen && !app.mode) offerNextStep();
}

function chooseAction(action, objectId) {
  const li = $("action-menu").querySelector(`[data-action="${action}"]`);
  const planId = li && li.dataset.plan ? li.dataset.plan : null;
  closeMenu();
  $("subaction-popup").hidden = true;
  if (action === "pick" || action === "undo" || action === "stop") {
    if (!$("toggle-preview").checked || action !== "pick") closeMenu();
    if ($("toggle-preview").checked && action === "pick") { openDialog(action, objectId); app.mode.planId = planId; return; }
    runAction(action, action === "pick" ? { id: objectId } : {}, action === "pick" ? planId : null);
    return;
  }
  if ((action === "stack" || action === "use_as_tool") && !objectId) {
    app.mode = { kind: "choose", action };
    P.setHint(action === "stack" ? "Click the object to stack on." : "Click the object to push with the tool.");
    return;
  }
  openDialog(action, objectId);
}

// The pop-up's buttons: the actions of the tooled state, from the engine's registry.
function showSubactions() {
  $("subaction-title").textContent = app.held ? `Holding ${app.held.name}. What next?` : "What next?";
  const buttons = (ACTIONS_BY_STATE.tooled || []).map((action) => {
    const b = document.createElement("button");
    b.dataset.testid = `subaction-${action}`;
    b.dataset.action = action;
    b.textContent = P.ACTION_LABELS[action] || action;
    b.addEventListener("click", () => chooseAction(action, null));
    return b;
  });
  $("subaction-buttons").replaceChildren(...buttons);
  $("subaction-popup").hidden = false;
}

// ------------------------------------------------------------------ target / confirm dialog
function openDialog(action, objectId) {
  const obj = objectId ? view.objects.get(objectId) : null;
  app.mode = { kind: "dialog", action, objectId };
  player.stop();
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
  $("target-help").textContent = DIALOG_HELP[action] || "";
  $("target-yaw-label").hidden = !TURNS.has(action);
  $("stack-choice").hidden = action !== "stack";
  $("target-dialog").hidden = false;
  $("target-dialog").dataset.action = action;
  if (usesMarker) {
    const ghostOf = action === "place" ? held : obj;
    const start = startPose(action, obj);
    marker.show(start, { ghostSize: ghostOf && ghostOf.size, ghostColor: ghostOf ? rgbHex(ghostOf.color) : 0x33aaff,
                         withRing: TURNS.has(action) });
    onTargetMoved(marker.pose, true);
  } else if (action === "stack") {
    showStackGhosts(obj);
    checkFeasibility();
  } else if ($("toggle-preview").checked) {
    requestPreview();
  }
  P.setHint(usesMarker ? "Drag the marker (or type the numbers), then Confirm." : "Confirm or Cancel.");
  updateConfirm();
}

function startPose(action, obj) {
  if (action === "place" && app.held) {
    // beside where it was picked up, kept on the table
    return { x: clamp(app.held.position[0], 0.45, 0.8), y: clamp(app.held.position[1] - 0.15, -0.4, 0.4), yaw: yawOf(app.held.orientation) };
  }
  if (obj) return { x: obj.position[0], y: clamp(obj.position[1] + 0.12, -0.45, 0.45), yaw: yawOf(obj.orientation) };
  return { x: 0.6, y: 0, yaw: 0 };
}

// A suggestion reviewed in the usual dialog: one click here, one more (Confirm) runs it.
function reviewSuggestion(action, args, objectId) {
  if (action === "stack") { openDialog("stack", args.on_id); return; }
  openDialog(action, objectId);
  if (args.x !== undefined) marker.set({ x: args.x, y: args.y, yaw: args.yaw || 0 });
}

function closeDialog() {
  $("target-dialog").hidden = true;
  marker.hide();
  clearStackGhosts();
  player.stop();
  view.clearCollision();
  app.mode = null;
  updateHint();
  updateConfirm();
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
    case "push": return { id: m.objectId, x, y };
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
  app.mode.planId = null;
  updateConfirm();
  app.lastFeasibilityId = request({ type: "feasibility", action: app.mode.action, args });
}

function showFeasibility(m) {
  if (!app.mode || app.mode.kind !== "dialog" || m.action !== app.mode.action) return;
  if (m.request_id !== undefined && m.request_id !== app.lastFeasibilityId) return;  // an older target's answer
  const el = $("target-feasibility");
  el.textContent = m.ok ? "can be done from here" : `cannot be done: ${m.reason}`;
  el.className = m.ok ? "good" : "bad";
  el.dataset.ok = m.ok ? "yes" : "no";
  app.mode.planId = m.ok ? m.plan_id || null : null;  // Confirm runs the plan this verdict came from
  if (m.ok) view.clearCollision(); else view.highlightCollision(m.collision);
  updateConfirm();
}

$("confirm-button").addEventListener("click", () => {
  const args = currentArgs();
  if (!args || $("confirm-button").disabled) return;
  const { action, planId } = app.mode;
  closeDialog();
  view.select(null);
  runAction(action, args, planId);
});
$("cancel-button").addEventListener("click", () => { closeDialog(); view.select(null); offerNextStep(); });
$("preview-button").addEventListener("click", () => requestPreview());
document.querySelectorAll('input[name="stack-orientation"]').forEach((r) => r.addEventListener("change", () => { highlightStackGhost(); checkFeasibility(); }));

function runAction(action, args, planId = null) {
  app.stats.confirmAt = performance.now();
  app.stats.motionAt = null;
  request(planId ? { type: "action", action, args, plan: planId } : { type: "action", action, args });
}

// ------------------------------------------------------------------ stack ghosts
let stackGhosts = [];
function stackOrientation() { return Number(document.querySelector('input[name="stack-orientation"]:checked').value); }

// The two ways the held object can sit on `on`, drawn side by side just above it (A left, B
// right as seen from the camera), coloured as the dialog's legend; the chosen one is solid.
function showStackGhosts(on) {
  clearStackGhosts();
  if (!on || !app.held) return;
  const size = app.held.size;
  const z = on.position[2] + on.size[2] / 2 + size[2] / 2 + 0.005;
  const yaw = yawOf(on.orientation);
  const cam = view.getCamera();
  const f = [cam.target[0] - cam.eye[0], cam.target[1] - cam.eye[1]];
  const n = Math.hypot(f[0], f[1]) || 1;
  const right = [f[1] / n, -f[0] / n];               // the camera's right, in the table plane
  const half = Math.max(size[0], size[1]) / 2 + 0.015;  // apart enough that they never overlap
  for (const k of [0, 1]) {
    const g = view.makeGhost(size, STACK_COLORS[k], 0.35);
    const side = k === 0 ? -1 : 1;
    view.placeGhost(g, on.position[0] + side * half * right[0], on.position[1] + side * half * right[1], z,
                    yaw + (k * Math.PI) / 2);
    g.name = `stack-ghost-${k}`;
    stackGhosts.push(g);
  }
  for (const k of [0, 1]) $(`stack-swatch-${k}`).style.background = `#${STACK_COLORS[k].toString(16).padStart(6, "0")}`;
  highlightStackGhost();
}

function highlightStackGhost() {
  const k = stackOrientation();
  stackGhosts.forEach((g, i) => { g.material.opacity = i === k ? 0.75 : 0.18; });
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
  player.stop();
  if (!m.ok) {
    $("target-feasibility").textContent = `no plan: ${m.reason}`;
    $("target-feasibility").className = "bad";
    return;
  }
  player.start(m);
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
$("toggle-grid").addEventListener("change", (e) => view.setTableFrameVisible(e.target.checked));
document.querySelectorAll("#views button").forEach((b) => b.addEventListener("click", () => {
  cameras.setContent(framedPoints());
  cameras.show(b.dataset.view);
}));
$("speed").addEventListener("change", (e) => {
  $("speed-value").textContent = `${e.target.value}%`;
  send({ type: "speed", scaling: Number(e.target.value) / 100 });
});
window.addEventListener("keydown", (e) => {
  if (e.key === "Escape") { closeMenu(); if (app.mode) { closeDialog(); offerNextStep(); } }
});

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
  // A websocket round trip (ms); `t` stands in for performance.now() (tests of a page open long).
  ping(t = performance.now()) { return new Promise((resolve) => { app.pongs.set(t, resolve); send({ type: "ping", t }); }); },
  resetUi() {
    closeMenu(); if (app.mode) closeDialog(); app.mode = null; $("subaction-popup").hidden = true; P.hideError();
    player.stop(); view.clearCollision(); view.select(null); renderObjectList();
  },
  renders: () => view.renders,
  camera: () => ({ ...view.getCamera(), view: cameras.current }),
  highlighted: () => (view.tinted || []).map(([mesh]) => mesh.uuid).length,
  highlightedPaths: () => (view.tintedPaths || []).map((p) => p.join("/")),  // drawn red now
  canUndo: () => app.canUndo,
  framedPoints: () => framedPoints(),
  tableCorners: () => framedPoints().slice(2, 6),
  view, marker, player, tasks,
};

connect();
