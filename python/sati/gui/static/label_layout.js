// Where the object labels go on screen: above their object, never over another label nor over
// any object's click point (so that small and stacked objects stay visible and clickable).

const GAP_PX = 10;       // from the object's top point to the label's bottom
const PAD_PX = 6;        // kept free around every object's click point
const STEPS = 8;         // candidate heights tried above the object

// items: [{id, ax, ay, w, h}] (anchor = the object's top point, label size), in CSS px;
// avoid: [{x, y}] points no label may cover. Returns Map id -> {x, y} (label's top-left).
export function layoutLabels(items, avoid) {
  const placed = [];
  const out = new Map();
  const order = [...items].sort((a, b) => a.ay - b.ay);
  for (const it of order) {
    let best = null;
    for (let k = 0; k < STEPS && !best; k++) {
      for (const dx of [0, -0.6, 0.6]) {
        const r = { x: it.ax - it.w / 2 + dx * it.w, y: it.ay - GAP_PX - it.h - k * (it.h + 3), w: it.w, h: it.h };
        if (placed.some((p) => overlaps(p, r)) || avoid.some((q) => covers(r, q))) continue;
        best = r;
        break;
      }
    }
    if (!best) best = { x: it.ax - it.w / 2, y: it.ay - GAP_PX - it.h - STEPS * (it.h + 3), w: it.w, h: it.h };
    placed.push(best);
    out.set(it.id, { x: best.x, y: best.y });
  }
  return out;
}

function overlaps(a, b) {
  return a.x < b.x + b.w + 2 && b.x < a.x + a.w + 2 && a.y < b.y + b.h + 2 && b.y < a.y + a.h + 2;
}

function covers(r, q) {
  return q.x > r.x - PAD_PX && q.x < r.x + r.w + PAD_PX && q.y > r.y - PAD_PX && q.y < r.y + r.h + PAD_PX;
}
