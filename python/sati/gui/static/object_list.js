// The object list: every perceived object by name, with where it is (held, stacked on another
// object, on the table); clicking a row acts like clicking the object in the 3D view.

const STACK_TOL_M = 0.015;   // a box whose bottom is this far above the table rests on something

// Where an object is, in plain words. objects: Map id -> object dict; tableZ: table top (m).
export function whereIs(o, objects, tableZ) {
  const bottom = o.position[2] - o.size[2] / 2;
  if (bottom > tableZ + STACK_TOL_M) {
    const below = [...objects.values()].filter((b) => b.id !== o.id && insideFootprint(o.position, b)
      && b.position[2] + b.size[2] / 2 <= bottom + STACK_TOL_M);
    below.sort((a, b) => (b.position[2] + b.size[2] / 2) - (a.position[2] + a.size[2] / 2));
    if (below.length) return `on ${below[0].name}`;
  }
  return "on the table";
}

function insideFootprint(p, b) {
  const r = Math.hypot(b.size[0], b.size[1]) / 2;
  return Math.hypot(p[0] - b.position[0], p[1] - b.position[1]) < r;
}

export class ObjectList {
  // el: the <ul>; onChoose(id, x, y): a row was clicked (page coordinates of the click).
  constructor(el, onChoose) {
    this.el = el;
    this.onChoose = onChoose;
  }

  // objects: Map id -> object dict; held: the held object dict or null; selected: an id or null.
  render(objects, held, tableZ, selected) {
    const rows = [];
    if (held) rows.push(this.row(held, "held", selected, false));
    for (const o of objects.values()) {
      if (held && o.id === held.id) continue;
      rows.push(this.row(o, whereIs(o, objects, tableZ), selected, true));
    }
    this.el.replaceChildren(...rows);
  }

  row(o, where, selected, clickable) {
    const li = document.createElement("li");
    li.dataset.testid = `object-row-${o.id}`;
    li.dataset.where = where;
    li.classList.toggle("selected", o.id === selected);
    const dot = document.createElement("span");
    dot.className = "dot";
    dot.style.background = `rgb(${o.color.map((c) => Math.round(c * 255)).join(",")})`;
    const name = document.createElement("span");
    name.textContent = o.name;
    const w = document.createElement("span");
    w.className = "where";
    w.textContent = where;
    li.append(dot, name, w);
    if (clickable) li.addEventListener("click", (e) => this.onChoose(o.id, e.clientX, e.clientY));
    else li.title = "in the hand: use the pop-up or the toolbar";
    return li;
  }
}
