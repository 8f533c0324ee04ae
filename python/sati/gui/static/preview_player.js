// The plan preview: a translucent ghost of the moving links, played in a loop, with play /
// pause and a scrub slider (like MoveIt's trajectory slider).

export class PreviewPlayer {
  // view: SceneView; controls: {box, play, scrub, time} DOM elements.
  constructor(view, controls) {
    this.view = view;
    this.c = controls;
    this.p = null;
    controls.play.addEventListener("click", () => (this.p && this.p.paused ? this.play() : this.pause()));
    controls.scrub.addEventListener("input", () => { if (this.p) { this.pause(); this.show(Number(this.c.scrub.value)); } });
  }

  // m: the server's preview message {links, frames, dt}. Starts playing.
  start(m) {
    this.stop();
    if (!m.frames.length) return;
    // only the links that move: a ghost of the whole robot would hide the real one
    const last = m.frames[m.frames.length - 1];
    const moving = m.links.map((_, k) => k).filter((k) => m.frames.some((f) => f[k].some((v, i) => Math.abs(v - last[k][i]) > 1e-4)));
    const ghost = this.view.makeRobotGhost(moving.map((k) => m.links[k]));
    this.p = { m, moving, ghost, timer: null, paused: false, frame: 0, t0: performance.now() };
    this.c.scrub.max = String(m.frames.length - 1);
    this.c.box.hidden = false;
    this.play();
  }

  play() {
    const p = this.p;
    if (!p) return;
    p.paused = false;
    p.t0 = performance.now() - p.frame * p.m.dt * 1000;
    this.c.play.textContent = "Pause";
    document.body.dataset.preview = "playing";
    const step = () => {
      if (this.p !== p || p.paused) return;
      this.show(Math.floor((performance.now() - p.t0) / 1000 / p.m.dt) % p.m.frames.length);
      p.timer = requestAnimationFrame(step);
    };
    step();
  }

  pause() {
    const p = this.p;
    if (!p) return;
    p.paused = true;
    cancelAnimationFrame(p.timer);
    this.c.play.textContent = "Play";
    document.body.dataset.preview = "paused";
  }

  // Shows frame i of the plan (0 = now, last = the end of the first motion).
  show(i) {
    const p = this.p;
    p.frame = i;
    for (const k of p.moving) {
      const link = p.ghost.links.get(p.m.links[k]);
      link.matrix.fromArray(p.m.frames[i][k]);
      link.matrixWorldNeedsUpdate = true;
    }
    this.c.scrub.value = String(i);
    this.c.time.textContent = `${(i * p.m.dt).toFixed(1)} / ${((p.m.frames.length - 1) * p.m.dt).toFixed(1)} s`;
    this.view.viewer.set_dirty();
  }

  stop() {
    if (this.p) { cancelAnimationFrame(this.p.timer); this.view.removeOverlay(this.p.ghost.root); }
    this.p = null;
    this.c.box.hidden = true;
    document.body.dataset.preview = "no";
  }
}
