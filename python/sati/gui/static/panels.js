// Plain-DOM panels: state badge, control badge, progress bar, log panel, error window.
const $ = (id) => document.getElementById(id);

// Filled from the engine's action registry in the welcome message (setActionLabels).
export const ACTION_LABELS = { stop: "Stop" };

export function setActionLabels(actions) {
  for (const a of actions) ACTION_LABELS[a.name] = a.label;
}

export function setStateBadge(state) {
  const b = $("state-badge");
  b.textContent = state;
  b.className = `badge state-${state}`;
  b.dataset.state = state;
}

export function setHeldBadge(held) {
  const b = $("held-badge");
  b.hidden = !held;
  b.textContent = held ? `holding ${held.name}` : "";
}

export function setControlBadge(you, holder) {
  const b = $("control-badge");
  b.textContent = you ? "you have control" : holder ? "watching: another tab has control" : "watching";
  b.className = `badge ${you ? "control-you" : "control-other"}`;
  b.dataset.control = you ? "yes" : "no";
  $("take-control").hidden = you;
}

export function setProgress(action, fraction, phase) {
  const p = $("progress");
  if (action == null) { p.hidden = true; return; }
  p.hidden = false;
  $("progress-label").textContent = `${ACTION_LABELS[action] || action}${phase ? ` — ${phase}` : ""}`;
  $("progress-fill").style.width = `${Math.round(Math.max(0, Math.min(1, fraction)) * 100)}%`;
  p.dataset.fraction = String(fraction);
}

// One log line; `replaces` puts it in place of the last line (a repeat, counted by the server).
export function addLog(time, level, message, replaces = false) {
  const panel = $("log-panel");
  if (replaces && panel.lastElementChild) panel.lastElementChild.remove();
  const row = document.createElement("div");
  row.className = `log-entry log-${level}`;
  row.dataset.testid = "log-entry";
  const t = document.createElement("span");
  t.className = "t";
  t.textContent = new Date(time * 1000).toLocaleTimeString([], { hour12: false });
  row.append(t, document.createTextNode(`${level === "info" ? "" : level + ": "}${message}`));
  panel.appendChild(row);
  while (panel.childElementCount > 500) panel.firstChild.remove();
  panel.scrollTop = panel.scrollHeight;
}

export function showError(message) {
  $("error-message").textContent = message;
  $("error-window").hidden = false;
}

export function hideError() { $("error-window").hidden = true; }

export function setHint(text) { $("hint").textContent = text; }
