// The draggable target marker on the table: drag the disc to move it in the table plane,
// drag the ring to turn it about the table normal. A ghost of the object rides along.
const THREE = MeshCat.THREE;

export const MARKER = { discRadius: 0.04, ringRadius: 0.11, ringTube: 0.012, lift: 0.003 };

export class TargetMarker {
  // view: SceneView; tableZ: height of the table top (m); onChange({x, y, yaw}, final).
  constructor(view, tableZ, onChange) {
    this.view = view;
    this.tableZ = tableZ;
    this.onChange = onChange;
    this.pose = { x: 0.6, y: 0, yaw: 0 };
    this.withRing = true;
    this.ghost = null;
    this.ghostHeight = 0;
    this.drag = null;
    this.group = new THREE.Group();
    this.group.name = "sati-target-marker";
    const orange = new THREE.MeshBasicMaterial({ color: 0xff7a00, transparent: true, opacity: 0.6, depthTest: false });
    this.disc = new THREE.Mesh(new THREE.CircleGeometry(MARKER.discRadius, 32), orange);
    this.arrow = new THREE.Mesh(new THREE.ConeGeometry(0.018, 0.05, 16), orange);
    this.arrow.rotation.z = -Math.PI / 2;       // cone along +x: the target yaw direction
    this.arrow.position.x = MARKER.discRadius + 0.02;
    const ringMat = new THREE.MeshBasicMaterial({ color: 0x2060ff, transparent: true, opacity: 0.8, depthTest: false });
    this.ring = new THREE.Mesh(new THREE.TorusGeometry(MARKER.ringRadius, MARKER.ringTube, 8, 64), ringMat);
    for (const m of [this.disc, this.arrow, this.ring]) { m.renderOrder = 10; this.group.add(m); }
    this.group.visible = false;
    view.overlay.add(this.group);
    const el = view.container;  // capture phase on the container: we see the pointer before OrbitControls
    el.addEventListener("pointerdown", (e) => this.down(e), { capture: true });
    window.addEventListener("pointermove", (e) => this.move(e));
    window.addEventListener("pointerup", (e) => this.up(e));
  }

  show(pose, { ghostSize = null, ghostColor = 0x33aaff, withRing = true } = {}) {
    this.withRing = withRing;
    this.ring.visible = withRing;
    this.view.removeOverlay(this.ghost);
    this.ghost = ghostSize ? this.view.makeGhost(ghostSize, ghostColor, 0.6) : null;
    this.ghostHeight = ghostSize ? ghostSize[2] : 0;
    this.group.visible = true;
    this.set(pose, false);
  }

  hide() {
    this.group.visible = false;
    this.view.removeOverlay(this.ghost);
    this.ghost = null;
    this.drag = null;
    this.view.viewer.controls.enabled = true;
    this.view.viewer.set_dirty();
  }

  get visible() { return this.group.visible; }

  set(pose, notify = true, final = true) {
    this.pose = { x: pose.x, y: pose.y, yaw: this.withRing ? pose.yaw : 0 };
    this.group.position.set(this.pose.x, this.pose.y, this.tableZ + MARKER.lift);
    this.group.rotation.set(0, 0, this.pose.yaw);
    if (this.ghost) this.view.placeGhost(this.ghost, this.pose.x, this.pose.y, this.tableZ + this.ghostHeight / 2, this.pose.yaw);
    this.view.viewer.set_dirty();
    if (notify) this.onChange(this.pose, final);
  }

  // Screen positions of the disc centre and of a point on the ring (for tests and people).
  handles() {
    const { x, y, yaw } = this.pose, z = this.tableZ;
    const r = MARKER.ringRadius;
    return {
      disc: this.view.worldToScreen([x, y, z]),
      ring: this.view.worldToScreen([x + r * Math.cos(yaw + Math.PI / 2), y + r * Math.sin(yaw + Math.PI / 2), z]),
    };
  }

  down(e) {
    if (!this.group.visible || e.button !== 0) return;
    const parts = [this.disc, this.arrow];
    if (this.withRing) parts.push(this.ring);
    if (this.ghost) parts.push(this.ghost);
    const hit = this.view.ray(e).intersectObjects(parts, false)[0];
    if (!hit) return;
    e.stopPropagation();
    e.preventDefault();
    this.view.viewer.controls.enabled = false;
    const p = this.view.pointOnPlane(e, this.tableZ);
    if (hit.object === this.ring) {
      this.drag = { mode: "rotate", offset: Math.atan2(p.y - this.pose.y, p.x - this.pose.x) - this.pose.yaw };
    } else {
      this.drag = { mode: "move", dx: this.pose.x - p.x, dy: this.pose.y - p.y };
    }
  }

  move(e) {
    if (!this.drag) return;
    const p = this.view.pointOnPlane(e, this.tableZ);
    if (!p) return;
    if (this.drag.mode === "move") {
      this.set({ x: p.x + this.drag.dx, y: p.y + this.drag.dy, yaw: this.pose.yaw }, true, false);
    } else {
      const yaw = wrap(Math.atan2(p.y - this.pose.y, p.x - this.pose.x) - this.drag.offset);
      this.set({ x: this.pose.x, y: this.pose.y, yaw }, true, false);
    }
  }

  up() {
    if (!this.drag) return;
    this.drag = null;
    this.view.viewer.controls.enabled = true;
    this.onChange(this.pose, true);
  }
}

export function wrap(a) { return Math.atan2(Math.sin(a), Math.cos(a)); }
