// The task panel: suggestions of the next action, goals the operator states, and the proposed
// sequence (a list, with ghosts of where each object will be) that runs only when confirmed.
// Server side: sati.tasks.panel (messages {type: "task", command, goal}); docs/tasks.md.

const GHOST_COLOR = 0x22cc88;
const GOAL_KINDS = {
  tower: "Stack (a tower, bottom first)",
  put_in_region: "Put in a region",
  clear_region: "Clear a region",
  line_up: "Line up along an edge",
  sort_by_colour: "Sort by colour (warm / cool)",
  target_poses: "Target poses (x, y per object)",
};

function el(tag, attrs = {}, text = "") {
  const e = document.createElement(tag);
  for (const [k, v] of Object.entries(attrs)) e.setAttribute(k, v);
  if (text) e.textContent = text;
  return e;
}

export class TaskPanel {
  // host: the side panel element; view: the SceneView; send(msg): sends to the server;
  // review(action, args, objectId): opens the usual dialog for a suggestion.
  constructor(host, view, send, review) {
    this.view = view; this.send = send; this.review = review;
    this.objects = []; this.chosen = []; this.ghosts = []; this.task = null; this.suggestions = [];
    this.revision = 0; // of the task view shown (sati.tasks.runner.next_revision)
    this.box = el("fieldset", { id: "task-panel", "data-testid": "task-panel" });
    this.box.append(el("legend", {}, "Suggestions and goals"));
    this.suggestList = el("ol", { "data-testid": "suggestions" });
    this.box.append(el("div", { class: "task-head" }, "Suggested next"), this.suggestList);
    this.box.append(this._goalForm());
    this.status = el("div", { "data-testid": "task-status", class: "task-status" });
    this.stepList = el("ol", { "data-testid": "task-steps", class: "task-steps" });
    this.box.append(this.status, this.stepList, this._controls());
    host.prepend(this.box);
  }

  _goalForm() {
    const f = el("div", { class: "task-goal" });
    this.kind = el("select", { "data-testid": "goal-kind" });
    for (const [k, label] of Object.entries(GOAL_KINDS)) this.kind.append(el("option", { value: k }, label));
    this.pickList = el("div", { "data-testid": "goal-objects", class: "goal-objects" });
    this.region = el("input", { "data-testid": "goal-region", placeholder: "region x0 y0 x1 y1 (m)", size: "22" });
    this.region2 = el("input", { "data-testid": "goal-region2", placeholder: "second region x0 y0 x1 y1", size: "22" });
    this.poses = el("input", { "data-testid": "goal-poses", placeholder: "x y per chosen object", size: "22" });
    this.edge = el("select", { "data-testid": "goal-edge" });
    for (const e of ["near", "far", "left", "right"]) this.edge.append(el("option", { value: e }, `${e} edge`));
    const state = el("button", { "data-testid": "goal-state" }, "Plan the goal");
    state.addEventListener("click", () => this.stateGoal());
    f.append(this.kind, this.pickList, this.region, this.region2, this.poses, this.edge, state);
    this.kind.addEventListener("change", () => this._showFields());
    this._showFields();
    return f;
  }

  _showFields() {
    const k = this.kind.value;
    this.region.hidden = !["put_in_region", "clear_region", "sort_by_colour"].includes(k);
    this.region2.hidden = k !== "sort_by_colour";
    this.poses.hidden = k !== "target_poses";
    this.edge.hidden = k !== "line_up";
    this.pickList.hidden = k === "clear_region";
  }

  _controls() {
    const c = el("div", { class: "buttons task-buttons" });
    this.buttons = {};
    for (const [cmd, label] of [["confirm_step", "Confirm step"], ["confirm_all", "Confirm all"],
                                ["stop", "Stop"], ["undo", "Undo"], ["cancel", "Cancel goal"]]) {
      const b = el("button", { "data-testid": `task-${cmd.replace("_", "-")}` }, label);
      b.addEventListener("click", () => this.send({ type: "task", command: cmd }));
      this.buttons[cmd] = b; c.append(b);
    }
    this._updateButtons();
    return c;
  }

  // -- what the server tells ---------------------------------------------------------------
  setObjects(objects) {
    this.objects = objects;
    this.chosen = this.chosen.filter((id) => objects.some((o) => o.id === id));
    this.pickList.innerHTML = "";
    for (const o of objects) {
      const label = el("label");
      const box = el("input", { type: "checkbox", "data-testid": `goal-object-${o.id}` });
      box.checked = this.chosen.includes(o.id);
      box.addEventListener("change", () => {
        this.chosen = box.checked ? [...this.chosen, o.id] : this.chosen.filter((i) => i !== o.id);
        this._numberChosen();
      });
      label.append(box, el("span", {}, ` ${o.name}`), el("span", { class: "order" }));
      label.dataset.id = o.id;
      this.pickList.append(label);
    }
    this._numberChosen();
  }

  _numberChosen() {
    for (const label of this.pickList.children) {
      const i = this.chosen.indexOf(label.dataset.id);
      label.querySelector(".order").textContent = i >= 0 ? ` (${i + 1})` : "";
    }
  }

  setSuggestions(items) {
    this.suggestions = items;
    this.suggestList.innerHTML = "";
    items.forEach((s, i) => {
      const li = el("li", { "data-testid": `suggestion-${i}`, class: s.feasible ? "" : "infeasible" });
      li.append(el("b", {}, s.text || s.action), el("div", { class: "reason" }, s.reason));
      if (s.feasible && s.action !== "none") {
        const b = el("button", { "data-testid": `suggestion-review-${i}` }, "Review");
        b.addEventListener("click", () => this.review(s.action, s.args, s.object_id));
        li.append(b);
      }
      this.suggestList.append(li);
    });
  }

  setTask(t) {
    // replies and events may cross on the way: a view older than the one shown is stale
    if (t.revision !== undefined && t.revision < this.revision) return;
    if (t.revision !== undefined) this.revision = t.revision;
    const wasRunning = this.task && this.task.status === "running";
    this.task = t.status === "none" ? null : t;
    this.status.textContent = this.task
      ? `${t.goal}: ${t.status.replace(/_/g, " ")}${t.note ? ` (${t.note})` : ""}${t.plan.feasible ? "" : `: ${t.plan.reason}`}`
      : "";
    this.status.dataset.status = this.task ? t.status : "none";
    this.stepList.innerHTML = "";
    for (const [i, s] of (this.task ? t.plan.steps : []).entries()) {
      const li = el("li", { "data-testid": `task-step-${i}` });
      li.append(el("b", {}, s.text), el("div", { class: "reason" }, s.reason));
      this.stepList.append(li);
    }
    this._drawGhosts(this.task ? t.ghosts || [] : []);
    this._updateButtons();
    if (wasRunning && t.status !== "running") this.refresh(); // suggestions wait while it runs
  }

  // a new connection may be to a restarted server, whose revisions count from 1 again
  connected() { this.revision = 0; }

  showError(message) { this.status.textContent = message; this.status.dataset.status = "error"; }

  _updateButtons() {
    const s = this.task ? this.task.status : "none";
    this.buttons.confirm_step.disabled = s !== "awaiting_confirmation";
    this.buttons.confirm_all.disabled = s !== "awaiting_confirmation";
    this.buttons.stop.disabled = s !== "running";
    this.buttons.undo.disabled = !this.task;
    this.buttons.cancel.disabled = !this.task;
  }

  _drawGhosts(ghosts) {
    this.ghosts.forEach((g) => this.view.removeOverlay(g));
    this.ghosts = ghosts.map((g, i) => {
      const ghost = this.view.makeGhost(g.size, GHOST_COLOR, 0.3);
      this.view.placeGhost(ghost, g.x, g.y, g.z, g.yaw);
      ghost.name = `task-ghost-${i}`;
      return ghost;
    });
    if (this.view.viewer) this.view.viewer.set_dirty();
  }

  // -- what the operator does ------------------------------------------------------------------
  stateGoal() {
    try { this.send({ type: "task", command: "goal", goal: this.goalSpec() }); }
    catch (e) { this.showError(e.message); }
  }

  goalSpec() {
    const k = this.kind.value;
    const nums = (input, n) => {
      const v = input.value.trim().split(/[\s,]+/).map(Number);
      if (v.length !== n || v.some((x) => !Number.isFinite(x))) throw new Error(`${input.placeholder}: type ${n} numbers`);
      return v;
    };
    const ids = [...this.chosen];
    if (k === "tower") return { kind: k, ids };
    if (k === "put_in_region") return { kind: k, object_id: ids[0] || "", region: nums(this.region, 4) };
    if (k === "clear_region") return { kind: k, region: nums(this.region, 4) };
    if (k === "line_up") return { kind: k, ids, edge: this.edge.value };
    if (k === "sort_by_colour") return { kind: k, ids, regions: [nums(this.region, 4), nums(this.region2, 4)] };
    const xy = nums(this.poses, 2 * ids.length);
    return { kind: k, poses: ids.map((id, i) => ({ id, x: xy[2 * i], y: xy[2 * i + 1], yaw: 0 })) };
  }

  refresh() { this.send({ type: "task", command: "suggest" }); }
}
