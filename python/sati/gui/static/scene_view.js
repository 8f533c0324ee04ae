// The 3D view: meshcat's viewer plus what meshcat lacks — picking, labels, selection outline,
// ghosts and screen-position queries. World frame: z up, metres (the viewer's frame too).
import { layoutLabels } from "./label_layout.js";

const THREE = MeshCat.THREE;

export const PATHS = {
  robot: ["meshcat", "sati", "robot"],
  objects: ["meshcat", "sati", "objects"],
  cloud: ["meshcat", "sati", "cloud"],
  hull: ["meshcat", "sati", "hull"],
  table: ["meshcat", "sati", "table"],
};

export class SceneView {
  constructor(container, labelLayer) {
    this.container = container;
    this.viewer = new MeshCat.Viewer(container);
    this.labelLayer = labelLayer;
    this.labels = new Map();        // object id -> label div
    this.objects = new Map();       // object id -> object dict from the server
    this.selected = null;
    this.overlay = new THREE.Group(); // ours: selection outline, ghosts, marker
    this.overlay.name = "sati-overlay";
    this.viewer.scene.add(this.overlay);
    this.outline = null;
    this.raycaster = new THREE.Raycaster();
    this.robotLinks = new Map();    // link path -> THREE object (for the preview ghost)
    this.renders = 0;               // frames drawn (tests wait for a redraw)
    const render = this.viewer.render.bind(this.viewer);
    this.viewer.render = () => { this.renders++; render(); };
    this.tableGrid = null;
    this.setCamera([1.55, -0.95, 1.45], [0.55, 0.12, 0.82]);
    // meshcat re-renders on every press ('start') although only a camera 'change' needs it;
    // in software WebGL that render would delay the menu a click opens.
    if (this.viewer.controls._listeners) this.viewer.controls._listeners.start = [];
    this.viewer.set_property(["Grid"], "visible", false);
    this.viewer.set_property(["Axes"], "visible", false);
    requestAnimationFrame(() => this.frame());
  }

  // The camera's eye and target (world).
  getCamera() {
    const toWorld = (v) => [v.x, -v.z, v.y];
    return { eye: toWorld(this.viewer.camera.position), target: toWorld(this.viewer.controls.target) };
  }

  // `target` moved in the view plane so that a point there would move by (px, py) on screen.
  panTarget(target, px, py) {
    const d = this.getCamera();
    const dir = [0, 1, 2].map((k) => d.eye[k] - d.target[k]);
    const n = Math.hypot(...dir);
    const f = dir.map((v) => v / n);
    const up = Math.abs(f[2]) > 0.99 ? [1, 0, 0] : [0, 0, 1];
    const e1 = norm(cross(up, f)), e2 = cross(f, e1);
    const eps = 0.01;
    const s0 = this.worldToScreen(target);
    const s1 = this.worldToScreen(target.map((v, k) => v + eps * e1[k]));
    const s2 = this.worldToScreen(target.map((v, k) => v + eps * e2[k]));
    const a = (s1.x - s0.x) / eps, b = (s2.x - s0.x) / eps, c = (s1.y - s0.y) / eps, e = (s2.y - s0.y) / eps;
    const det = a * e - b * c;
    if (Math.abs(det) < 1e-9) return target;
    const u = (e * px - b * py) / det, w = (-c * px + a * py) / det;
    return target.map((v, k) => v + u * e1[k] + w * e2[k]);
  }

  // A grid (0.1 m cells) and x/y/z axes in the table frame: on the table top, at its centre.
  setTableFrame(table) {
    if (this.tableGrid) this.overlay.remove(this.tableGrid);
    const g = new THREE.Group();
    g.name = "sati-table-frame";
    const span = Math.ceil(Math.max(table.size[0], table.size[1]) * 10) / 10;
    const grid = new THREE.GridHelper(span, Math.round(span / 0.1), 0x3060c0, 0x8090b0);
    grid.rotation.x = Math.PI / 2;       // three.js grids lie in x-z; the table is x-y
    g.add(grid, new THREE.AxesHelper(0.15));
    g.position.set(table.center_xy[0], table.center_xy[1], table.top_z + 0.002);
    g.visible = false;
    this.overlay.add(g);
    this.tableGrid = g;
    this.viewer.set_dirty();
  }

  setTableFrameVisible(on) { if (this.tableGrid) { this.tableGrid.visible = on; this.viewer.set_dirty(); } }

  // Camera at `eye`, looking at `target` (world). meshcat's camera sits in a y-up frame.
  setCamera(eye, target) {
    const toLocal = (p) => [p[0], p[2], -p[1]];
    this.viewer.set_property(["Cameras", "default", "rotated", "<object>"], "position", toLocal(eye));
    const t = toLocal(target);
    this.viewer.controls.target.set(t[0], t[1], t[2]);
    this.viewer.controls.update();
    this.viewer.set_dirty();
  }

  node(path) { return this.viewer.scene_tree.find(path); }
  // Shows or hides a scene-tree path and draws the change at once.
  setVisible(path, on) { this.viewer.set_property(path, "visible", on); this.viewer.set_dirty(); }
  handleBinary(buffer) { this.viewer.handle_command_bytearray(new Uint8Array(buffer)); }

  applyTransforms(paths, matrices) {
    for (let i = 0; i < paths.length; i++) {
      this.viewer.handle_command({ type: "set_transform", path: paths[i], matrix: matrices[i] });
    }
  }

  setObjects(list) {
    this.objects = new Map(list.map((o) => [o.id, o]));
    for (const [id, div] of this.labels) {
      if (!this.objects.has(id)) { div.remove(); div.stem.remove(); this.labels.delete(id); }
    }
    for (const o of list) {
      let div = this.labels.get(o.id);
      if (!div) {
        div = document.createElement("div");
        div.className = "obj-label";
        div.dataset.testid = `label-${o.id}`;
        div.stem = document.createElement("div");
        div.stem.className = "obj-stem";
        this.labelLayer.append(div.stem, div);
        this.labels.set(o.id, div);
      }
      if (div.textContent !== o.name) { div.textContent = o.name; div.size = null; }
    }
    if (this.selected && !this.objects.has(this.selected)) this.select(null);
    this.select(this.selected);
  }

  select(id) {
    this.selected = id;
    if (this.outline) { this.overlay.remove(this.outline); this.outline = null; }
    for (const [oid, div] of this.labels) div.classList.toggle("selected", oid === id);
    const o = id && this.objects.get(id);
    if (o) {
      const geom = new THREE.EdgesGeometry(new THREE.BoxGeometry(...o.size.map((s) => s * 1.06)));
      this.outline = new THREE.LineSegments(geom, new THREE.LineBasicMaterial({ color: 0xf0a500 }));
      this.outline.matrixAutoUpdate = false;
      this.outline.matrix.copy(poseMatrix(o.position, o.orientation));
      this.outline.matrixWorldNeedsUpdate = true;
      this.overlay.add(this.outline);
    }
    this.viewer.set_dirty();
  }

  // Normalised device coordinates of a page event over the canvas.
  ndc(event) {
    const r = this.viewer.renderer.domElement.getBoundingClientRect();
    return new THREE.Vector2(((event.clientX - r.left) / r.width) * 2 - 1, -((event.clientY - r.top) / r.height) * 2 + 1);
  }

  ray(event) {
    // Poses set since the last rendered frame are not in matrixWorld yet (rendering is slow
    // in software WebGL): bring them up to date before casting.
    this.viewer.scene.updateMatrixWorld();
    this.raycaster.setFromCamera(this.ndc(event), this.viewer.camera);
    return this.raycaster;
  }

  // The id of the object box under a page event, or null.
  pickObject(event) {
    const root = this.node(PATHS.objects).object;
    if (!root.visible) return null;
    const hits = this.ray(event).intersectObjects(root.children, true);
    for (const h of hits) {
      let o = h.object;
      while (o && o.parent !== root) o = o.parent;
      if (o && this.objects.has(o.name)) return o.name;
    }
    return null;
  }

  // Where a page event's ray meets the horizontal plane z = height (world), or null.
  pointOnPlane(event, height) {
    // meshcat turns its whole scene (z up) into three.js's y-up world: work in the scene frame.
    const plane = new THREE.Plane(new THREE.Vector3(0, 0, 1), -height);
    const ray = this.ray(event).ray.clone();
    this.viewer.scene.updateMatrixWorld();
    ray.applyMatrix4(new THREE.Matrix4().copy(this.viewer.scene.matrixWorld).invert());
    const p = new THREE.Vector3();
    return ray.intersectPlane(plane, p) ? p : null;
  }

  // Page (CSS pixel) position of a world point, {x, y, visible}.
  worldToScreen(p) {
    this.viewer.scene.updateMatrixWorld();
    const v = new THREE.Vector3(p[0], p[1], p[2]).applyMatrix4(this.viewer.scene.matrixWorld).project(this.viewer.camera);
    const r = this.viewer.renderer.domElement.getBoundingClientRect();
    return { x: r.left + ((v.x + 1) / 2) * r.width, y: r.top + ((1 - v.y) / 2) * r.height, visible: v.z < 1 && Math.abs(v.x) <= 1 && Math.abs(v.y) <= 1 };
  }

  // Screen position of an object's top-face centre (what a person would click).
  screenPositionOf(id) {
    const o = this.objects.get(id);
    if (!o) return null;
    const top = [o.position[0], o.position[1], o.position[2] + o.size[2] * 0.45];
    return this.worldToScreen(top);
  }

  frame() {
    requestAnimationFrame(() => this.frame());
    const boxesOn = this.node(PATHS.objects).object.visible;
    const items = [], avoid = [];
    for (const [id, div] of this.labels) {
      const s = this.screenPositionOf(id);
      const show = boxesOn && s && s.visible;
      div.style.display = div.stem.style.display = show ? "" : "none";
      if (!show) continue;
      if (!div.size) div.size = { w: div.offsetWidth, h: div.offsetHeight };
      items.push({ id, ax: s.x, ay: s.y, w: div.size.w, h: div.size.h });
      avoid.push({ x: s.x, y: s.y });
    }
    const at = layoutLabels(items, avoid);
    for (const it of items) {
      const div = this.labels.get(it.id), p = at.get(it.id);
      div.style.left = `${p.x}px`;
      div.style.top = `${p.y}px`;
      const stem = div.stem.style;  // a thin line from the label down to its object
      stem.left = `${it.ax}px`;
      stem.top = `${p.y + it.h}px`;
      stem.height = `${Math.max(0, it.ay - p.y - it.h)}px`;
      const lx = Math.min(Math.max(it.ax, p.x), p.x + it.w);
      stem.transform = `translateX(${lx - it.ax}px)`;
    }
  }

  // Draws the named robot links and obstacles (object ids, "table") in red; clears the last.
  highlightCollision(parts) {
    this.clearCollision();
    if (!parts) return;
    const red = new THREE.MeshPhongMaterial({ color: 0xe02020, emissive: 0x600000 });
    const paths = [...(parts.robot_links || []).map((l) => [...PATHS.robot, l]),
                   ...(parts.obstacles || []).map((o) => (o === "table" ? PATHS.table : [...PATHS.objects, o]))];
    for (const p of paths) {
      const node = this.node(p);
      if (!node || !node.object) continue;
      this.tintedPaths.push(p);
      node.object.traverse((c) => {
        if (c.isMesh) { this.tinted.push([c, c.material]); c.material = red; }
      });
    }
    document.body.dataset.collision = this.tinted.length ? "shown" : "no";
    this.viewer.set_dirty();
  }

  clearCollision() {
    for (const [mesh, material] of this.tinted || []) mesh.material = material;
    this.tinted = [];
    this.tintedPaths = [];
    document.body.dataset.collision = "no";
    this.viewer.set_dirty();
  }

  // A translucent box standing for `size` at (x, y, yaw) on a plane at height z of its base.
  makeGhost(size, color = 0x33aaff, opacity = 0.4) {
    const mesh = new THREE.Mesh(new THREE.BoxGeometry(...size),
      new THREE.MeshPhongMaterial({ color, transparent: true, opacity, depthWrite: false }));
    // the outline shows through the marker and the table so the ghost is never lost
    const edges = new THREE.LineSegments(new THREE.EdgesGeometry(mesh.geometry),
      new THREE.LineBasicMaterial({ color: 0xffffff, depthTest: false, transparent: true }));
    edges.renderOrder = 12;
    mesh.renderOrder = 11;
    mesh.add(edges);
    this.overlay.add(mesh);
    this.viewer.set_dirty();
    return mesh;
  }

  placeGhost(ghost, x, y, zCentre, yaw) {
    ghost.position.set(x, y, zCentre);
    ghost.rotation.set(0, 0, yaw);
    this.viewer.set_dirty();
  }

  removeOverlay(obj) { if (obj) { this.overlay.remove(obj); this.viewer.set_dirty(); } }

  // A translucent copy of the robot's links for the plan preview; returns {links: Map, root}.
  makeRobotGhost(linkNames) {
    const root = new THREE.Group();
    const links = new Map();
    const material = new THREE.MeshPhongMaterial({ color: 0x40c0ff, transparent: true, opacity: 0.35, depthWrite: false });
    for (const name of linkNames) {
      const src = this.node([...PATHS.robot, name]).object;
      const copy = src.clone(true);
      copy.traverse((c) => { if (c.isMesh) c.material = material; });
      copy.matrixAutoUpdate = false;
      root.add(copy);
      links.set(name, copy);
    }
    this.overlay.add(root);
    return { root, links };
  }
}

function cross(a, b) { return [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]]; }
function norm(a) { const n = Math.hypot(...a); return a.map((v) => v / n); }

export function poseMatrix(position, q) {
  const m = new THREE.Matrix4();
  m.compose(new THREE.Vector3(...position), new THREE.Quaternion(q[0], q[1], q[2], q[3]), new THREE.Vector3(1, 1, 1));
  return m;
}

export function yawOf(q) {
  const [x, y, z, w] = q;
  return Math.atan2(2 * (w * z + x * y), 1 - 2 * (y * y + z * z));
}
