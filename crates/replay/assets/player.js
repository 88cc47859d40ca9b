"use strict";
// The replay player: reads the embedded document and moves the map's movers and robots
// to the chosen step. Step k shows the state after the k-th control step; step 0 is the
// start. Nothing here is fetched: the page works from file://.
(function () {
  const D = JSON.parse(document.getElementById("replay-data").textContent);
  const NS = "http://www.w3.org/2000/svg";
  const $ = (id) => document.getElementById(id);
  const tracks = D.tracks;
  const last = Math.max(...tracks.map((t) => t.x.length));
  const TERM_COLOURS = ["#0072b2", "#d55e00", "#009e73", "#cc79a7", "#e69f00", "#56b4e9", "#999999", "#000000"];
  let frame = 0;
  let focus = 0;
  let playing = false;
  let speed = 1;
  let carry = 0;
  let then = null;

  function svg(tag, attrs, parent) {
    const e = document.createElementNS(NS, tag);
    for (const k in attrs) e.setAttribute(k, attrs[k]);
    if (parent) parent.appendChild(e);
    return e;
  }
  const fix = (v, d) => (v === null || v === undefined || Number.isNaN(v) ? "–" : Number(v).toFixed(d));
  const clamp = (v, lo, hi) => Math.min(hi, Math.max(lo, v));

  // Per-track lookups built once: the trail's points and the running return.
  for (const t of tracks) {
    t.points = [D.start[0].toFixed(3) + "," + D.start[1].toFixed(3)];
    t.ret = [0];
    for (let i = 0; i < t.x.length; i++) {
      t.points.push(t.x[i].toFixed(3) + "," + t.y[i].toFixed(3));
      t.ret.push(t.ret[i] + t.reward[i]);
    }
  }

  // The state of track `t` at step `f`: its last recorded step once its episode ended.
  function state(t, f) {
    const n = t.x.length;
    if (f === 0 || n === 0) {
      return { step: 0, x: D.start[0], y: D.start[1], theta: D.start[2], vx: 0, vy: 0, omega: 0,
        cvx: 0, cvy: 0, comega: 0, reward: null, ret: 0, clearance: null, target: 0, contact: 0,
        sectors: null, ended: f > n };
    }
    const i = Math.min(f, n) - 1;
    return { step: i + 1, x: t.x[i], y: t.y[i], theta: t.theta[i], vx: t.vx[i], vy: t.vy[i],
      omega: t.omega[i], cvx: t.cmd_vx[i], cvy: t.cmd_vy[i], comega: t.cmd_omega[i],
      reward: t.reward[i], ret: t.ret[i + 1], clearance: t.clearance[i], target: t.target[i],
      contact: t.contact[i], sectors: t.sectors[i], ended: f > n };
  }

  function transform(s) {
    return "translate(" + s.x.toFixed(3) + " " + s.y.toFixed(3) + ") rotate(" +
      (s.theta * 180 / Math.PI).toFixed(2) + ")";
  }

  // The sector fan in the body frame: each sector's minimum drawn across its span, and a
  // ray to it from the sensor.
  function fan(sectors) {
    if (!sectors || sectors.length === 0) return ["", ""];
    let area = "";
    let rays = "";
    sectors.forEach((r, k) => {
      const [a0, a1] = D.sector_spans[k];
      const m = (a0 + a1) / 2;
      const p = (a) => (r * Math.cos(a)).toFixed(3) + " " + (r * Math.sin(a)).toFixed(3);
      area += (k === 0 ? "M " : " L ") + p(a0) + " L " + p(a1);
      rays += "M 0 0 L " + p(m) + " ";
    });
    return [area + " Z", rays];
  }

  // ---- the readout table -------------------------------------------------------------
  const readout = $("readout");
  readout.innerHTML = "<thead><tr><th>track</th><th>step</th><th>x, y (m)</th><th>θ (°)</th>" +
    "<th>speed act / cmd (m/s)</th><th>ω act / cmd (rad/s)</th><th>clearance (m)</th>" +
    "<th>reward</th><th>return</th><th>target</th><th>contact</th></tr></thead>";
  const body = document.createElement("tbody");
  readout.appendChild(body);
  const cells = tracks.map((t, k) => {
    const tr = document.createElement("tr");
    tr.style.setProperty("--c", t.colour);
    tr.innerHTML = "<td><span class=\"swatch\"></span>" + (k + 1) + "</td>" + "<td></td>".repeat(10);
    body.appendChild(tr);
    return Array.from(tr.children);
  });

  // ---- the timeline strip ------------------------------------------------------------
  const strip = $("strip");
  const W = 760;
  const rowH = 8;
  strip.setAttribute("height", String(tracks.length * (rowH + 2)));
  strip.setAttribute("viewBox", "0 0 " + W + " " + tracks.length * (rowH + 2));
  const xOf = (f) => (last === 0 ? 0 : (f / last) * W);
  const cell = Math.max(1, W / Math.max(1, last));
  tracks.forEach((t, k) => {
    const y = k * (rowH + 2);
    svg("rect", { class: "row", x: 0, y: y, width: xOf(t.x.length).toFixed(2), height: rowH }, strip);
    for (let i = 0; i < t.x.length; i++) {
      if (t.contact[i] > 0) {
        svg("rect", { class: t.contact[i] === 2 ? "contact-mover" : "contact", x: xOf(i + 1 - 0.5).toFixed(2), y: y, width: cell.toFixed(2), height: rowH }, strip);
      }
      if (i > 0 && t.target[i] > t.target[i - 1]) {
        svg("rect", { class: "reach", x: xOf(i + 1).toFixed(2), y: y, width: 2, height: rowH }, strip);
      }
    }
  });
  const stripCursor = svg("line", { class: "plot-cursor", x1: 0, x2: 0, y1: 0, y2: tracks.length * (rowH + 2) }, strip);

  // ---- the plots ---------------------------------------------------------------------
  const plots = $("plots");
  let cursors = [];

  // `marks`: [{ at, text }] drawn as labelled ticks (the event term's spikes, which
  // would flatten every other term's line).
  function chart(title, series, contactOf, marks) {
    const labelled = series.some((s) => s.label);
    const H = labelled ? 132 : 120, L = 48, R = 8, T = labelled ? 30 : 16, B = 18;
    const g = svg("svg", { width: W, height: H, viewBox: "0 0 " + W + " " + H }, plots);
    let lo = Infinity, hi = -Infinity;
    for (const s of series) for (const v of s.values) if (v !== null) { lo = Math.min(lo, v); hi = Math.max(hi, v); }
    if (!Number.isFinite(lo)) { lo = 0; hi = 1; }
    if (hi - lo < 1e-6) { hi += 0.5; lo -= 0.5; }
    const px = (f) => L + (last === 0 ? 0 : (f / last) * (W - L - R));
    const py = (v) => T + (1 - (v - lo) / (hi - lo)) * (H - T - B);
    if (contactOf) {
      contactOf.forEach((c, i) => {
        if (c > 0) svg("rect", { class: "plot-contact", x: px(i + 0.5).toFixed(1), y: T, width: Math.max(1, px(1) - px(0)).toFixed(1), height: H - T - B }, g);
      });
    }
    svg("line", { class: "plot-axis", x1: L, x2: W - R, y1: H - B, y2: H - B }, g);
    svg("line", { class: "plot-axis", x1: L, x2: L, y1: T, y2: H - B }, g);
    const ticks = [lo, hi];
    if (lo < 0 && hi > 0) ticks.push(0);
    for (const v of ticks) {
      const t = svg("text", { class: "plot-tick", x: L - 4, y: (py(v) + 3).toFixed(1), "text-anchor": "end" }, g);
      t.textContent = Math.abs(hi - lo) >= 10 ? v.toFixed(0) : v.toFixed(2);
    }
    const end = svg("text", { class: "plot-tick", x: W - R, y: H - 4, "text-anchor": "end" }, g);
    end.textContent = "step " + last;
    const head = svg("text", { class: "plot-title", x: L, y: 11 }, g);
    head.textContent = title;
    let lx = L;
    for (const s of series) {
      let d = "";
      s.values.forEach((v, i) => {
        if (v === null) return;
        d += (d === "" ? "M " : " L ") + px(i + s.offset).toFixed(1) + " " + py(v).toFixed(1);
      });
      svg("path", { class: s.dashed ? "plot-cmd" : "plot-line", d: d, stroke: s.colour }, g);
      if (s.label) {
        const k = svg("text", { class: "plot-tick", x: lx.toFixed(0), y: 24, style: "fill: " + s.colour }, g);
        k.textContent = s.label;
        lx += s.label.length * 6 + 12;
      }
    }
    for (const m of marks || []) {
      svg("line", { class: "plot-event", x1: px(m.at).toFixed(1), x2: px(m.at).toFixed(1), y1: T, y2: H - B }, g);
      const e = svg("text", { class: "plot-tick", x: (px(m.at) + 2).toFixed(1), y: T + 9 }, g);
      e.textContent = m.text;
    }
    const cursor = svg("line", { class: "plot-cursor", x1: 0, x2: 0, y1: T, y2: H - B }, g);
    cursors.push({ line: cursor, px: px });
    const seekAt = (ev) => {
      const box = g.getBoundingClientRect();
      const x = (ev.clientX - box.left) * (W / box.width);
      seek(Math.round(((x - L) / (W - L - R)) * last));
    };
    g.addEventListener("mousedown", (ev) => {
      seekAt(ev);
      const move = (e) => seekAt(e);
      const up = () => { window.removeEventListener("mousemove", move); window.removeEventListener("mouseup", up); };
      window.addEventListener("mousemove", move);
      window.addEventListener("mouseup", up);
    });
  }

  function buildPlots() {
    plots.innerHTML = "";
    cursors = [];
    const t = tracks[focus];
    const event = D.term_names.indexOf("event");
    const marks = [];
    if (event >= 0) {
      t.terms[event].forEach((v, i) => {
        if (v !== 0) marks.push({ at: i + 1, text: (v > 0 ? "+" : "") + v.toFixed(0) });
      });
    }
    const shaping = D.term_names.map((name, k) => ({ values: t.terms[k], offset: 1, colour: TERM_COLOURS[k % TERM_COLOURS.length], label: name }))
      .filter((_, k) => k !== event);
    chart("reward terms of track " + (focus + 1) + " per step (ticks: event term)", shaping, t.contact, marks);
    chart("clearance (m)", tracks.map((u, k) => ({ values: u.clearance, offset: 1, colour: u.colour, label: tracks.length > 1 ? String(k + 1) : "" })), t.contact);
    const speedOf = (xs, ys) => xs.map((v, i) => Math.hypot(v, ys[i]));
    const speedSeries = tracks.map((u) => ({ values: speedOf(u.vx, u.vy), offset: 1, colour: u.colour, label: "" }));
    speedSeries.push({ values: speedOf(t.cmd_vx, t.cmd_vy), offset: 1, colour: t.colour, dashed: true, label: "commanded (track " + (focus + 1) + ")" });
    chart("linear speed (m/s)", speedSeries, t.contact);
  }

  // ---- drawing one step --------------------------------------------------------------
  const showLidar = $("show-lidar");
  const showTrails = $("show-trails");

  function render() {
    const mv = D.movers[Math.min(frame, D.movers.length - 1)];
    for (let i = 0; i < D.mover_radii.length; i++) {
      const c = $("mover-" + i);
      c.setAttribute("cx", mv[2 * i].toFixed(3));
      c.setAttribute("cy", mv[2 * i + 1].toFixed(3));
    }
    tracks.forEach((t, k) => {
      const s = state(t, frame);
      const robot = $("robot-" + k);
      robot.setAttribute("transform", transform(s));
      robot.setAttribute("class", "robot" + (s.contact === 1 ? " contact" : "") +
        (s.contact === 2 ? " contact-mover" : "") + (s.ended ? " ended" : ""));
      const vel = robot.querySelector(".vel");
      vel.setAttribute("x2", s.vx.toFixed(3));
      vel.setAttribute("y2", s.vy.toFixed(3));
      const cmd = robot.querySelector(".cmd");
      cmd.setAttribute("x2", s.cvx.toFixed(3));
      cmd.setAttribute("y2", s.cvy.toFixed(3));
      const f = $("fan-" + k);
      f.setAttribute("transform", transform(s));
      f.setAttribute("class", "fan" + (showLidar.checked && k === focus ? "" : " hidden"));
      if (k === focus) {
        const [area, rays] = fan(s.sectors);
        f.querySelector(".fan-area").setAttribute("d", area);
        f.querySelector(".fan-rays").setAttribute("d", rays);
      }
      const trail = $("trail-" + k);
      trail.setAttribute("points", t.points.slice(0, s.step + 1).join(" "));
      trail.setAttribute("class", "trail" + (showTrails.checked ? "" : " hidden"));
      const c = cells[k];
      const v = Math.hypot(s.vx, s.vy);
      const cv = Math.hypot(s.cvx, s.cvy);
      c[1].textContent = s.step + (s.ended ? " (ended)" : "");
      c[2].textContent = fix(s.x, 2) + ", " + fix(s.y, 2);
      c[3].textContent = fix(s.theta * 180 / Math.PI, 0);
      c[4].textContent = fix(v, 2) + " / " + fix(cv, 2);
      c[5].textContent = fix(s.omega, 2) + " / " + fix(s.comega, 2);
      c[6].textContent = fix(s.clearance, 2);
      c[7].textContent = fix(s.reward, 3);
      c[8].textContent = fix(s.ret, 1);
      c[9].textContent = Math.min(s.target, D.targets.length) + "/" + D.targets.length;
      c[10].textContent = s.contact === 2 ? "mover" : s.contact === 1 ? "fixed" : "";
      c[10].className = s.contact > 0 ? "contact" : "";
    });
    const target = state(tracks[focus], frame).target;
    D.targets.forEach((_, i) => {
      $("target-" + i).setAttribute("class", "target" + (i < target ? " reached" : i === target ? " current" : ""));
    });
    $("scrub").value = String(frame);
    $("clock").textContent = "step " + frame + " / " + last + " · t = " + (frame * D.dt).toFixed(1) + " s";
    const x = xOf(frame).toFixed(1);
    stripCursor.setAttribute("x1", x);
    stripCursor.setAttribute("x2", x);
    for (const c of cursors) {
      const px = c.px(frame).toFixed(1);
      c.line.setAttribute("x1", px);
      c.line.setAttribute("x2", px);
    }
    document.querySelectorAll("#legend li").forEach((li, k) => li.classList.toggle("focused", k === focus));
    document.body.dataset.step = String(frame);
    followFocus();
  }

  // ---- zoom and pan: the map's viewBox, in the page's own pixel units -----------------
  const map = $("map");
  const full = { x: 0, y: 0, w: Number(map.getAttribute("width")), h: Number(map.getAttribute("height")) };
  let view = Object.assign({}, full);
  const follow = $("follow");

  function setView(v) {
    const w = clamp(v.w, full.w / 40, full.w);
    const h = w * full.h / full.w;
    view = { x: clamp(v.x, -full.w, 2 * full.w - w), y: clamp(v.y, -full.h, 2 * full.h - h), w: w, h: h };
    map.setAttribute("viewBox", [view.x, view.y, view.w, view.h].map((n) => n.toFixed(2)).join(" "));
  }

  // The page pixel of world point (x, y): the world group's matrix, read from the page.
  const m = $("world").transform.baseVal.consolidate().matrix;
  const toMap = (x, y) => [m.a * x + m.c * y + m.e, m.b * x + m.d * y + m.f];

  function followFocus() {
    if (!follow.checked || view.w >= full.w) return;
    const s = state(tracks[focus], frame);
    const [px, py] = toMap(s.x, s.y);
    setView({ x: px - view.w / 2, y: py - view.h / 2, w: view.w, h: view.h });
  }

  function zoom(factor, cx, cy) {
    const w = clamp(view.w * factor, full.w / 40, full.w);
    const k = w / view.w;
    setView({ x: cx - (cx - view.x) * k, y: cy - (cy - view.y) * k, w: w, h: view.h * k });
  }

  function mapPoint(ev) {
    const b = map.getBoundingClientRect();
    return [view.x + (ev.clientX - b.left) / b.width * view.w, view.y + (ev.clientY - b.top) / b.height * view.h];
  }

  map.addEventListener("wheel", (ev) => {
    ev.preventDefault();
    const [cx, cy] = mapPoint(ev);
    zoom(ev.deltaY < 0 ? 1 / 1.25 : 1.25, cx, cy);
  }, { passive: false });
  map.addEventListener("mousedown", (ev) => {
    const b = map.getBoundingClientRect();
    const from = Object.assign({}, view);
    const move = (e) => {
      const dx = (e.clientX - ev.clientX) / b.width * from.w;
      const dy = (e.clientY - ev.clientY) / b.height * from.h;
      setView({ x: from.x - dx, y: from.y - dy, w: from.w, h: from.h });
    };
    const up = () => { window.removeEventListener("mousemove", move); window.removeEventListener("mouseup", up); };
    window.addEventListener("mousemove", move);
    window.addEventListener("mouseup", up);
  });
  map.addEventListener("dblclick", () => setView(full));
  follow.addEventListener("change", () => { if (follow.checked && view.w >= full.w) zoom(1 / 4, full.w / 2, full.h / 2); followFocus(); });

  // ---- control -----------------------------------------------------------------------
  function remember() {
    if (playing) return;
    const h = "#step=" + frame + (focus ? "&track=" + (focus + 1) : "") + (speed !== 1 ? "&speed=" + speed : "");
    try {
      if (location.hash !== h) history.replaceState(null, "", h);
    } catch (_) {
      // Some browsers refuse history changes on file:// pages; the page still plays.
    }
  }

  function seek(f) {
    frame = clamp(Math.round(f), 0, last);
    render();
    remember();
  }

  function setFocus(k) {
    if (k < 0 || k >= tracks.length) return;
    focus = k;
    buildPlots();
    render();
    remember();
  }

  function setSpeed(v) {
    const options = Array.from($("speed").options).map((o) => Number(o.value));
    speed = options.reduce((best, o) => (Math.abs(o - v) < Math.abs(best - v) ? o : best), options[0]);
    $("speed").value = String(speed);
    remember();
  }

  function play(on) {
    playing = on && last > 0;
    if (playing && frame >= last) frame = 0;
    $("play").textContent = playing ? "pause" : "play";
    then = null;
    carry = 0;
    if (playing) requestAnimationFrame(tick);
    else remember();
  }

  function tick(now) {
    if (!playing) return;
    if (then !== null) {
      carry += ((now - then) / 1000) * speed / D.dt;
      const n = Math.floor(carry);
      if (n > 0) {
        carry -= n;
        frame = Math.min(last, frame + n);
        render();
        if (frame >= last) { play(false); return; }
      }
    }
    then = now;
    requestAnimationFrame(tick);
  }

  function fromHash() {
    const p = new URLSearchParams(location.hash.replace(/^#/, ""));
    if (p.has("track")) focus = clamp(parseInt(p.get("track"), 10) - 1 || 0, 0, tracks.length - 1);
    if (p.has("speed")) setSpeed(Number(p.get("speed")) || 1);
    if (p.has("step")) frame = clamp(parseInt(p.get("step"), 10) || 0, 0, last);
  }

  $("scrub").max = String(last);
  $("scrub").addEventListener("input", (e) => { play(false); seek(Number(e.target.value)); });
  $("play").addEventListener("click", () => play(!playing));
  $("back").addEventListener("click", () => { play(false); seek(frame - 1); });
  $("forward").addEventListener("click", () => { play(false); seek(frame + 1); });
  $("speed").addEventListener("change", (e) => setSpeed(Number(e.target.value)));
  showLidar.addEventListener("change", render);
  showTrails.addEventListener("change", render);
  document.querySelectorAll("#legend li").forEach((li) => li.addEventListener("click", () => setFocus(Number(li.dataset.track))));
  window.addEventListener("hashchange", () => { fromHash(); buildPlots(); render(); });
  document.addEventListener("keydown", (e) => {
    if (e.target instanceof HTMLInputElement && e.target.type === "range" && e.key.startsWith("Arrow")) return;
    const jump = e.shiftKey ? 10 : 1;
    const speeds = Array.from($("speed").options).map((o) => Number(o.value));
    const at = speeds.indexOf(speed);
    switch (e.key) {
      case " ": play(!playing); break;
      case "ArrowLeft": play(false); seek(frame - jump); break;
      case "ArrowRight": play(false); seek(frame + jump); break;
      case "Home": play(false); seek(0); break;
      case "End": play(false); seek(last); break;
      case "-": case "_": setSpeed(speeds[Math.max(0, at - 1)]); break;
      case "+": case "=": setSpeed(speeds[Math.min(speeds.length - 1, at + 1)]); break;
      case "l": showLidar.checked = !showLidar.checked; render(); break;
      case "t": showTrails.checked = !showTrails.checked; render(); break;
      case "f": follow.checked = !follow.checked; follow.dispatchEvent(new Event("change")); break;
      case "0": setView(full); break;
      default:
        if (/^[1-9]$/.test(e.key)) setFocus(Number(e.key) - 1);
        else return;
    }
    e.preventDefault();
  });

  fromHash();
  buildPlots();
  render();
  document.body.dataset.ready = "1";
})();
