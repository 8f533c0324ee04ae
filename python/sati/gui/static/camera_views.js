// Camera presets (operator view, top-down, from the robot), each framed to fill the window's
// free area with the table and its objects; the last view is kept across reloads.
// World frame: z up, metres; the robot's base at the origin, +x towards the table.

const STORE_KEY = "sati.camera";
const SAVE_DELAY_MS = 300;     // save the view this long after the camera stops moving
const MARGIN = 0.06;           // fraction of the free area left around the framed scene

// Direction from the framed centre to the eye, per preset (normalised when used).
export const PRESETS = {
  operator: { dir: [0.9, -0.62, 1.05] },   // in front of the robot, to its right, looking down
  top: { dir: [-0.02, 0, 1] },             // straight down (a hair off vertical: orbit controls)
  robot: { dir: [-1, 0, 0.45] },           // over the robot's head, towards the table
};

export class CameraViews {
  // view: SceneView; freeArea(): {left, top, right, bottom} in CSS px not covered by panels.
  constructor(view, freeArea) {
    this.view = view;
    this.freeArea = freeArea;
    this.points = [];
    this.current = null;
    this.saveTimer = null;
    this.fitting = false;
    view.viewer.controls.addEventListener("change", () => {
      if (this.fitting) return;
      this.current = "custom";           // the operator turned the camera
      document.body.dataset.view = "custom";
      this.scheduleSave();
    });
  }

  // The world points to keep in view (table corners, object tops, the robot's base).
  setContent(points) { this.points = points; }

  // Restores the stored view, or shows the operator view. Returns the name shown.
  restore() {
    try {
      const saved = JSON.parse(localStorage.getItem(STORE_KEY) || "null");
      if (saved && Array.isArray(saved.eye) && Array.isArray(saved.target)) {
        this.fitting = true;
        this.view.setCamera(saved.eye, saved.target);
        this.fitting = false;
        this.current = saved.name || "custom";
        document.body.dataset.view = this.current;
        return this.current;
      }
    } catch (e) { console.warn("ignoring a stored camera view", e); }
    this.show("operator");
    return "operator";
  }

  show(name) {
    const preset = PRESETS[name];
    if (!preset || !this.points.length) return;
    this.fitting = true;
    try { this.fit(preset.dir); } finally { this.fitting = false; }
    this.current = name;
    document.body.dataset.view = name;
    this.save();
  }

  // Places the eye along `dir` from the content's centre, at the distance that frames it.
  fit(dir) {
    const n = Math.hypot(...dir);
    const d = dir.map((v) => v / n);
    const c = [0, 1, 2].map((k) => (Math.min(...this.points.map((p) => p[k])) + Math.max(...this.points.map((p) => p[k]))) / 2);
    let target = c.slice();
    let dist = 2.5;
    for (let iter = 0; iter < 4; iter++) {
      // distance: the content's extent on screen against the free area's, scaled
      const eye = target.map((v, k) => v + d[k] * dist);
      this.view.setCamera(eye, target);
      const box = this.screenBox();
      const area = this.freeArea();
      const need = Math.max((box.right - box.left) / ((area.right - area.left) * (1 - 2 * MARGIN)),
                            (box.bottom - box.top) / ((area.bottom - area.top) * (1 - 2 * MARGIN)));
      dist *= Math.max(0.3, Math.min(3, need));
      // recentre: move the target so the content's middle is the free area's middle
      this.view.setCamera(target.map((v, k) => v + d[k] * dist), target);
      const b = this.screenBox();
      const dx = (area.left + area.right) / 2 - (b.left + b.right) / 2;
      const dy = (area.top + area.bottom) / 2 - (b.top + b.bottom) / 2;
      target = this.view.panTarget(target, -dx, -dy);
    }
    this.view.setCamera(target.map((v, k) => v + d[k] * dist), target);
  }

  screenBox() {
    const s = this.points.map((p) => this.view.worldToScreen(p));
    return { left: Math.min(...s.map((q) => q.x)), right: Math.max(...s.map((q) => q.x)),
             top: Math.min(...s.map((q) => q.y)), bottom: Math.max(...s.map((q) => q.y)) };
  }

  scheduleSave() {
    clearTimeout(this.saveTimer);
    this.saveTimer = setTimeout(() => this.save(), SAVE_DELAY_MS);
  }

  save() {
    const { eye, target } = this.view.getCamera();
    try { localStorage.setItem(STORE_KEY, JSON.stringify({ name: this.current, eye, target })); } catch (e) { /* private mode */ }
  }
}
