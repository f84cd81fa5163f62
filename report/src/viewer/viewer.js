// MorphoGen viewer: draws robots in 3-D on a <canvas> with a hand-written perspective
// projection and orbit camera (no libraries, no network), plays recorded rollouts, and
// shows a run's lineage tree. Data comes from the JSON block #viewer-data.
//
// Status for tests and users: <body data-viewer-status="ok|error">, data-renders (frames
// drawn), data-pose (pose index shown); errors are listed in #viewer-errors.
"use strict";

(function () {
  const errors = [];
  const body = document.body;
  function recordError(msg) {
    errors.push(String(msg));
    body.dataset.viewerStatus = "error";
    const box = document.getElementById("viewer-errors");
    if (box) {
      box.hidden = false;
      box.textContent = errors.join("\n");
    }
  }
  window.addEventListener("error", (e) => recordError("error: " + (e.message || e)));
  window.addEventListener("unhandledrejection", (e) => recordError("unhandled rejection: " + e.reason));
  const origError = console.error.bind(console);
  console.error = function (...args) { recordError("console.error: " + args.join(" ")); origError(...args); };
  const origWarn = console.warn.bind(console);
  console.warn = function (...args) { recordError("console.warn: " + args.join(" ")); origWarn(...args); };

  const data = JSON.parse(document.getElementById("viewer-data").textContent);
  const scenes = data.scenes || [];

  // ---------- small vector helpers ----------
  const sub = (a, b) => [a[0] - b[0], a[1] - b[1], a[2] - b[2]];
  const add = (a, b) => [a[0] + b[0], a[1] + b[1], a[2] + b[2]];
  const scale = (a, s) => [a[0] * s, a[1] * s, a[2] * s];
  const dot = (a, b) => a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
  const cross = (a, b) => [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]];
  const norm = (a) => { const l = Math.hypot(a[0], a[1], a[2]) || 1; return [a[0] / l, a[1] / l, a[2] / l]; };
  function qmul(a, b) {
    return [
      a[0] * b[0] - a[1] * b[1] - a[2] * b[2] - a[3] * b[3],
      a[0] * b[1] + a[1] * b[0] + a[2] * b[3] - a[3] * b[2],
      a[0] * b[2] - a[1] * b[3] + a[2] * b[0] + a[3] * b[1],
      a[0] * b[3] + a[1] * b[2] - a[2] * b[1] + a[3] * b[0],
    ];
  }
  function qrot(q, v) {
    const [w, x, y, z] = q;
    const t = [2 * (y * v[2] - z * v[1]), 2 * (z * v[0] - x * v[2]), 2 * (x * v[1] - y * v[0])];
    return [
      v[0] + w * t[0] + (y * t[2] - z * t[1]),
      v[1] + w * t[1] + (z * t[0] - x * t[2]),
      v[2] + w * t[2] + (x * t[1] - y * t[0]),
    ];
  }

  const PALETTE = data.palette;
  function rgb(c, k) {
    const f = (x) => Math.max(0, Math.min(255, Math.round(x * k * 255)));
    return "rgb(" + f(c[0]) + "," + f(c[1]) + "," + f(c[2]) + ")";
  }

  // ---------- DOM ----------
  const canvas = document.getElementById("view3d");
  const ctx = canvas.getContext("2d");
  const select = document.getElementById("scene-select");
  const playBtn = document.getElementById("play");
  const slider = document.getElementById("time");
  const timeLabel = document.getElementById("time-label");
  const speedSel = document.getElementById("speed");
  const followBox = document.getElementById("follow");
  const infoBox = document.getElementById("info");
  const lineageCanvas = document.getElementById("lineage");

  // ---------- state ----------
  const state = { scene: 0, pose: 0, playing: false, playhead: 0, renders: 0 };
  const cam = { yaw: -Math.PI / 2 + 0.5, pitch: 0.3, dist: 4, target: [0, 0, 0.5] };

  function poseOf(scene, i) {
    const p = scene.poses[Math.max(0, Math.min(scene.poses.length - 1, i))];
    const n = scene.bodies.length;
    const pos = [], quat = [];
    for (let b = 0; b < n; b++) {
      const o = 7 * b;
      pos.push([p.q[o], p.q[o + 1], p.q[o + 2]]);
      quat.push([p.q[o + 3], p.q[o + 4], p.q[o + 5], p.q[o + 6]]);
    }
    return { t: p.t, episode: p.e, pos, quat };
  }

  function geomFrame(g, pose) {
    if (g.body === null || g.body === undefined) return [g.pos, g.quat];
    const bp = pose.pos[g.body], bq = pose.quat[g.body];
    return [add(bp, qrot(bq, g.pos)), qmul(bq, g.quat)];
  }

  // Fit the camera to the robot's extent in pose 0 of the scene.
  function fitCamera(scene) {
    const pose = poseOf(scene, 0);
    let lo = [Infinity, Infinity, Infinity], hi = [-Infinity, -Infinity, -Infinity];
    for (const g of scene.geoms) {
      if (g.body === null || g.body === undefined) continue;
      const [c] = geomFrame(g, pose);
      const r = Math.max(g.size[0], g.size[1] || 0, g.size[2] || 0);
      for (let k = 0; k < 3; k++) { lo[k] = Math.min(lo[k], c[k] - r); hi[k] = Math.max(hi[k], c[k] + r); }
    }
    if (!isFinite(lo[0])) { lo = [-1, -1, 0]; hi = [1, 1, 1]; }
    cam.target = scale(add(lo, hi), 0.5);
    const span = Math.max(hi[0] - lo[0], hi[1] - lo[1], hi[2] - lo[2], 0.5);
    cam.dist = span * 1.7 + 0.4;
  }

  function cameraBasis() {
    const cp = Math.cos(cam.pitch), sp = Math.sin(cam.pitch);
    const eye = add(cam.target, scale([cp * Math.cos(cam.yaw), cp * Math.sin(cam.yaw), sp], cam.dist));
    const fwd = norm(sub(cam.target, eye));
    const right = norm(cross(fwd, [0, 0, 1]));
    const up = cross(right, fwd);
    const f = 0.9 * Math.min(canvas.width, canvas.height);
    return { eye, fwd, right, up, f, cx: canvas.width / 2, cy: canvas.height / 2 };
  }

  function project(B, p) {
    const d = sub(p, B.eye);
    const z = dot(d, B.fwd);
    if (z < 0.05) return null;
    return { x: B.cx + (B.f * dot(d, B.right)) / z, y: B.cy - (B.f * dot(d, B.up)) / z, z };
  }

  const LIGHT = norm([0.3, -0.5, 0.8]);

  // Collects draw items {z, fn} for one geom.
  function geomItems(B, g, pose, items) {
    const [c, q] = geomFrame(g, pose);
    const isWorld = g.body === null || g.body === undefined;
    const col = isWorld ? [0.72, 0.70, 0.64] : PALETTE[g.body % PALETTE.length];
    const type = g.type;
    if (type === "plane") {
      items.push({ z: Infinity, fn: () => drawGrid(B, c[2]) });
      return;
    }
    if (type === "hfield") return;
    if (type === "box") {
      const s = g.size;
      const corners = [];
      for (const sx of [-1, 1]) for (const sy of [-1, 1]) for (const sz of [-1, 1])
        corners.push(add(c, qrot(q, [sx * s[0], sy * s[1], sz * s[2]])));
      // faces by corner indices (bit 2 = x, bit 1 = y, bit 0 = z)
      const faces = [[0, 1, 3, 2, [-1, 0, 0]], [4, 6, 7, 5, [1, 0, 0]], [0, 4, 5, 1, [0, -1, 0]],
        [2, 3, 7, 6, [0, 1, 0]], [0, 2, 6, 4, [0, 0, -1]], [1, 5, 7, 3, [0, 0, 1]]];
      for (const f of faces) {
        const n = qrot(q, f[4]);
        const center = scale(add(add(corners[f[0]], corners[f[1]]), add(corners[f[2]], corners[f[3]])), 0.25);
        if (dot(n, sub(B.eye, center)) <= 0) continue;
        const pts = [f[0], f[1], f[2], f[3]].map((k) => project(B, corners[k]));
        if (pts.some((p) => p === null)) continue;
        const shade = 0.55 + 0.45 * Math.max(0, dot(n, LIGHT));
        const z = pts.reduce((a, p) => a + p.z, 0) / 4;
        items.push({ z, fn: () => {
          ctx.beginPath();
          ctx.moveTo(pts[0].x, pts[0].y);
          for (let k = 1; k < 4; k++) ctx.lineTo(pts[k].x, pts[k].y);
          ctx.closePath();
          ctx.fillStyle = rgb(col, shade);
          ctx.fill();
          ctx.strokeStyle = rgb(col, shade * 0.6);
          ctx.lineWidth = 1;
          ctx.stroke();
        } });
      }
      return;
    }
    let radius, half, capped;
    if (type === "sphere") { radius = g.size[0]; half = 0; capped = true; }
    else if (type === "capsule") { radius = g.size[0]; half = g.size[1]; capped = true; }
    else if (type === "cylinder") { radius = g.size[0]; half = g.size[1]; capped = false; }
    else if (type === "ellipsoid") {
      // drawn as a capsule along its longest axis
      const s = g.size, k = s.indexOf(Math.max(s[0], s[1], s[2]));
      const others = [0, 1, 2].filter((i) => i !== k).map((i) => s[i]);
      radius = Math.max(...others); half = Math.max(0, s[k] - radius); capped = true;
      const axis = [0, 0, 0]; axis[k] = 1;
      return capsuleItem(B, c, qrot(q, axis), radius, half, capped, col, items);
    } else return;
    return capsuleItem(B, c, qrot(q, [0, 0, 1]), radius, half, capped, col, items);
  }

  function capsuleItem(B, c, axis, radius, half, capped, col, items) {
    const a = project(B, add(c, scale(axis, half)));
    const b = project(B, add(c, scale(axis, -half)));
    if (!a || !b) return;
    const z = (a.z + b.z) / 2;
    const w = Math.max(1, (2 * radius * B.f) / z);
    const shade = 0.7 + 0.3 * Math.abs(dot(norm(cross(axis, B.fwd)), LIGHT));
    items.push({ z, fn: () => {
      ctx.lineCap = capped ? "round" : "butt";
      ctx.beginPath();
      ctx.moveTo(a.x, a.y);
      ctx.lineTo(b.x + 0.01, b.y);
      ctx.strokeStyle = rgb(col, 0.45);
      ctx.lineWidth = w + 2;
      ctx.stroke();
      ctx.strokeStyle = rgb(col, shade);
      ctx.lineWidth = w;
      ctx.stroke();
      // a highlight stripe gives the tube some depth
      ctx.strokeStyle = "rgba(255,255,255,0.25)";
      ctx.lineWidth = Math.max(1, w * 0.25);
      ctx.stroke();
    } });
  }

  function drawGrid(B, h) {
    const step = cam.dist > 12 ? 2 : cam.dist > 5 ? 1 : 0.5;
    const R = Math.max(6, cam.dist * 2.5);
    const cx = Math.round(cam.target[0] / step) * step, cy = Math.round(cam.target[1] / step) * step;
    ctx.lineWidth = 1;
    for (let k = -R; k <= R + 1e-9; k += step) {
      for (const dir of [0, 1]) {
        const p0 = dir === 0 ? [cx + k, cy - R, h] : [cx - R, cy + k, h];
        const p1 = dir === 0 ? [cx + k, cy + R, h] : [cx + R, cy + k, h];
        const seg = clipSegment(B, p0, p1);
        if (!seg) continue;
        const major = Math.abs(((dir === 0 ? cx + k : cy + k) % (step * 4))) < 1e-6;
        ctx.strokeStyle = major ? "rgba(90,90,90,0.45)" : "rgba(120,120,120,0.22)";
        ctx.beginPath();
        ctx.moveTo(seg[0].x, seg[0].y);
        ctx.lineTo(seg[1].x, seg[1].y);
        ctx.stroke();
      }
    }
  }

  // Clips a world segment to the part in front of the camera and projects it.
  function clipSegment(B, p0, p1) {
    const near = 0.1;
    const z0 = dot(sub(p0, B.eye), B.fwd), z1 = dot(sub(p1, B.eye), B.fwd);
    if (z0 < near && z1 < near) return null;
    let a = p0, b = p1;
    if (z0 < near) a = add(p0, scale(sub(p1, p0), (near - z0) / (z1 - z0)));
    if (z1 < near) b = add(p1, scale(sub(p0, p1), (near - z1) / (z0 - z1)));
    const pa = project(B, a), pb = project(B, b);
    return pa && pb ? [pa, pb] : null;
  }

  function jointItems(B, scene, pose, items) {
    for (const j of scene.joints || []) {
      const bp = pose.pos[j.body], bq = pose.quat[j.body];
      if (!bp) continue;
      const anchor = add(bp, qrot(bq, j.pos));
      const axis = qrot(bq, j.axis);
      const p = project(B, anchor);
      if (!p) continue;
      const len = 0.09;
      const a = j.type === "hinge" || j.type === "slide" ? project(B, add(anchor, scale(axis, len))) : null;
      const b = j.type === "hinge" || j.type === "slide" ? project(B, add(anchor, scale(axis, -len))) : null;
      items.push({ z: p.z - 1e3, fn: () => {
        if (a && b) {
          ctx.lineCap = "round";
          ctx.strokeStyle = "#111";
          ctx.lineWidth = 2;
          ctx.beginPath(); ctx.moveTo(a.x, a.y); ctx.lineTo(b.x, b.y); ctx.stroke();
        }
        ctx.beginPath();
        ctx.arc(p.x, p.y, 4, 0, 2 * Math.PI);
        ctx.fillStyle = j.actuated ? "#fff" : "#bbb";
        ctx.fill();
        ctx.strokeStyle = "#111";
        ctx.lineWidth = 1.5;
        ctx.stroke();
      } });
    }
  }

  function render() {
    const scene = scenes[state.scene];
    ctx.setTransform(1, 0, 0, 1, 0, 0);
    const grad = ctx.createLinearGradient(0, 0, 0, canvas.height);
    grad.addColorStop(0, "#f4f7fb");
    grad.addColorStop(1, "#dfe5ec");
    ctx.fillStyle = grad;
    ctx.fillRect(0, 0, canvas.width, canvas.height);
    if (!scene) {
      ctx.fillStyle = "#333";
      ctx.font = "16px monospace";
      ctx.fillText("nothing to show", 20, 30);
      return finishRender();
    }
    const pose = poseOf(scene, state.pose);
    if (followBox.checked && scene.poses.length > 1 && pose.pos.length > 0) {
      cam.target = [pose.pos[0][0], pose.pos[0][1], cam.target[2]];
    }
    const B = cameraBasis();
    const items = [];
    for (const g of scene.geoms) geomItems(B, g, pose, items);
    jointItems(B, scene, pose, items);
    items.sort((u, v) => v.z - u.z);
    for (const it of items) it.fn();
    drawAxes(B);
    finishRender();
  }

  function drawAxes(B) {
    // a small world-axes gizmo in the corner: x red, y green, z blue
    const o = [B.cx - canvas.width / 2 + 40, canvas.height - 40];
    const axes = [[[1, 0, 0], "#d33", "x"], [[0, 1, 0], "#2a2", "y"], [[0, 0, 1], "#36c", "z"]];
    ctx.lineWidth = 2;
    ctx.font = "12px monospace";
    for (const [v, color, name] of axes) {
      const x = o[0] + 24 * dot(v, B.right), y = o[1] - 24 * dot(v, B.up);
      ctx.strokeStyle = color;
      ctx.beginPath(); ctx.moveTo(o[0], o[1]); ctx.lineTo(x, y); ctx.stroke();
      ctx.fillStyle = color;
      ctx.fillText(name, x + 2, y - 2);
    }
  }

  function finishRender() {
    state.renders += 1;
    body.dataset.renders = String(state.renders);
    body.dataset.pose = String(state.pose);
    if (errors.length === 0) body.dataset.viewerStatus = "ok";
  }

  // ---------- scene selection and info ----------
  function esc(s) {
    return String(s).replace(/[&<>"]/g, (c) => ({ "&": "&amp;", "<": "&lt;", ">": "&gt;", '"': "&quot;" }[c]));
  }

  function showInfo() {
    const scene = scenes[state.scene];
    if (!scene) { infoBox.innerHTML = ""; return; }
    let html = "<h3>" + esc(scene.label) + "</h3><table>";
    for (const [k, v] of scene.info || []) html += "<tr><th>" + esc(k) + "</th><td>" + esc(v) + "</td></tr>";
    html += "</table>";
    infoBox.innerHTML = html;
  }

  function selectScene(i) {
    state.scene = i;
    state.pose = 0;
    state.playhead = 0;
    const scene = scenes[i];
    if (scene) {
      fitCamera(scene);
      slider.max = String(Math.max(0, scene.poses.length - 1));
      slider.value = "0";
      const animated = scene.poses.length > 1;
      slider.disabled = !animated;
      playBtn.disabled = !animated;
      setPlaying(animated && data.autoplay);
    }
    select.value = String(i);
    showInfo();
    updateTimeLabel();
    render();
    drawLineage();
  }

  function updateTimeLabel() {
    const scene = scenes[state.scene];
    if (!scene || scene.poses.length < 2) { timeLabel.textContent = "static design"; return; }
    const p = scene.poses[state.pose];
    timeLabel.textContent = "t = " + p.t.toFixed(2) + " s · episode " + (p.e + 1) + " · pose " + (state.pose + 1) + "/" + scene.poses.length;
  }

  for (let i = 0; i < scenes.length; i++) {
    const o = document.createElement("option");
    o.value = String(i);
    o.textContent = scenes[i].label;
    select.appendChild(o);
  }
  select.addEventListener("change", () => selectScene(Number(select.value)));

  // ---------- playback ----------
  function setPlaying(on) {
    state.playing = on;
    playBtn.textContent = on ? "❚❚ pause" : "▶ play";
  }
  playBtn.addEventListener("click", () => setPlaying(!state.playing));
  slider.addEventListener("input", () => {
    state.pose = Number(slider.value);
    state.playhead = state.pose;
    updateTimeLabel();
    render();
  });

  const TICK_MS = 33;
  function tick() {
    const scene = scenes[state.scene];
    if (state.playing && scene && scene.poses.length > 1) {
      const dt = scene.pose_dt > 0 ? scene.pose_dt : 0.04;
      state.playhead += (TICK_MS / 1000) * Number(speedSel.value) / dt;
      if (state.playhead >= scene.poses.length) state.playhead = 0;
      const next = Math.floor(state.playhead);
      if (next !== state.pose) {
        state.pose = next;
        slider.value = String(next);
        updateTimeLabel();
        render();
      }
    }
    setTimeout(tick, TICK_MS);
  }

  // ---------- camera controls ----------
  let drag = null;
  canvas.addEventListener("mousedown", (e) => { drag = { x: e.clientX, y: e.clientY, pan: e.shiftKey || e.button === 2 }; });
  window.addEventListener("mouseup", () => { drag = null; });
  canvas.addEventListener("contextmenu", (e) => e.preventDefault());
  window.addEventListener("mousemove", (e) => {
    if (!drag) return;
    const dx = e.clientX - drag.x, dy = e.clientY - drag.y;
    drag.x = e.clientX; drag.y = e.clientY;
    if (drag.pan) {
      const B = cameraBasis();
      const k = cam.dist / B.f;
      cam.target = add(cam.target, add(scale(B.right, -dx * k), scale(B.up, dy * k)));
    } else {
      cam.yaw -= dx * 0.01;
      cam.pitch = Math.max(-1.45, Math.min(1.45, cam.pitch + dy * 0.01));
    }
    render();
  });
  canvas.addEventListener("wheel", (e) => {
    e.preventDefault();
    cam.dist = Math.max(0.3, Math.min(200, cam.dist * Math.exp(e.deltaY * 0.001)));
    render();
  }, { passive: false });
  document.getElementById("view-side").addEventListener("click", () => { cam.yaw = -Math.PI / 2; cam.pitch = 0.02; render(); });
  document.getElementById("view-top").addEventListener("click", () => { cam.yaw = -Math.PI / 2; cam.pitch = 1.45; render(); });
  document.getElementById("view-fit").addEventListener("click", () => { fitCamera(scenes[state.scene]); cam.yaw = -Math.PI / 2 + 0.5; cam.pitch = 0.3; render(); });

  // ---------- lineage ----------
  const lineage = data.lineage;
  let nodeXY = [];
  function fitnessColor(f, lo, hi) {
    if (f === null || f === undefined) return "#bbb";
    const t = hi > lo ? (f - lo) / (hi - lo) : 1;
    // dark blue → teal → yellow
    const stops = [[0.27, 0.0, 0.33], [0.13, 0.57, 0.55], [0.99, 0.91, 0.15]];
    const s = t < 0.5 ? 0 : 1, u = t < 0.5 ? t * 2 : (t - 0.5) * 2;
    const c = [0, 1, 2].map((k) => stops[s][k] + (stops[s + 1][k] - stops[s][k]) * u);
    return rgb(c, 1);
  }

  function drawLineage() {
    if (!lineage || !lineageCanvas) return;
    const lc = lineageCanvas.getContext("2d");
    const W = lineageCanvas.width, H = lineageCanvas.height;
    lc.fillStyle = "#fff";
    lc.fillRect(0, 0, W, H);
    const nodes = lineage.nodes;
    if (nodes.length === 0) return;
    const maxGen = Math.max(...nodes.map((n) => n.gen));
    const islands = Math.max(...nodes.map((n) => n.island)) + 1;
    const fits = nodes.map((n) => n.fitness).filter((f) => f !== null);
    const lo = Math.min(...fits), hi = Math.max(...fits);
    const top = 24, left = 46, rowH = (H - top - 16) / Math.max(1, maxGen);
    const laneW = (W - left - 10) / islands;
    // positions: per (generation, island), spread in id order
    const groups = new Map();
    for (const n of nodes) {
      const key = n.gen + ":" + n.island;
      if (!groups.has(key)) groups.set(key, []);
      groups.get(key).push(n);
    }
    const pos = new Map();
    for (const [, list] of groups) {
      list.sort((a, b) => a.id - b.id);
      list.forEach((n, k) => {
        const x = left + n.island * laneW + ((k + 0.5) / list.length) * laneW;
        const y = top + (maxGen === 0 ? (H - top) / 2 : n.gen * rowH);
        pos.set(n.id, [x, y]);
      });
    }
    lc.font = "11px monospace";
    lc.fillStyle = "#555";
    for (let i = 0; i < islands; i++) {
      lc.fillText("island " + i, left + i * laneW + 4, 12);
      if (i > 0) {
        lc.strokeStyle = "#eee";
        lc.beginPath(); lc.moveTo(left + i * laneW, 16); lc.lineTo(left + i * laneW, H); lc.stroke();
      }
    }
    const genStep = Math.max(1, Math.ceil(maxGen / 12));
    for (let g = 0; g <= maxGen; g += genStep) lc.fillText("g" + g, 4, top + g * rowH + 4);
    // edges
    for (const n of nodes) {
      const c = pos.get(n.id);
      n.parents.forEach((p, k) => {
        const pp = pos.get(p);
        if (!pp) return;
        lc.strokeStyle = n.op === "migration" ? "rgba(200,80,80,0.5)" : k === 0 ? "rgba(60,60,60,0.35)" : "rgba(60,60,200,0.35)";
        lc.setLineDash(k === 0 ? [] : [3, 3]);
        lc.lineWidth = 1;
        lc.beginPath(); lc.moveTo(pp[0], pp[1]); lc.lineTo(c[0], c[1]); lc.stroke();
      });
    }
    lc.setLineDash([]);
    nodeXY = [];
    const current = scenes[state.scene];
    for (const n of nodes) {
      const [x, y] = pos.get(n.id);
      nodeXY.push([x, y, n]);
      lc.beginPath();
      lc.arc(x, y, n.id === lineage.best ? 6 : 4, 0, 2 * Math.PI);
      lc.fillStyle = fitnessColor(n.fitness, lo, hi);
      lc.fill();
      lc.lineWidth = n.id === lineage.best ? 2 : 1;
      lc.strokeStyle = current && n.scene === state.scene ? "#e00" : "#333";
      lc.stroke();
    }
    lc.fillStyle = "#333";
    lc.fillText("fitness " + (isFinite(lo) ? lo.toFixed(2) : "–") + " … " + (isFinite(hi) ? hi.toFixed(2) : "–") + " (dark → bright)", left, H - 3);
  }

  function nodeAt(e) {
    const r = lineageCanvas.getBoundingClientRect();
    const x = ((e.clientX - r.left) * lineageCanvas.width) / r.width;
    const y = ((e.clientY - r.top) * lineageCanvas.height) / r.height;
    let best = null, bd = 64;
    for (const [nx, ny, n] of nodeXY) {
      const d = (nx - x) ** 2 + (ny - y) ** 2;
      if (d < bd) { bd = d; best = n; }
    }
    return best;
  }

  if (lineage && lineageCanvas) {
    const tip = document.getElementById("lineage-tip");
    lineageCanvas.addEventListener("mousemove", (e) => {
      const n = nodeAt(e);
      tip.textContent = n
        ? "id " + n.id + " · gen " + n.gen + " · island " + n.island + " · " + n.op + " · fitness " + (n.fitness === null ? "–" : n.fitness.toFixed(3)) + (n.change ? " · " + n.change : "")
        : "hover a node for details; click to show its design";
    });
    lineageCanvas.addEventListener("click", (e) => {
      const n = nodeAt(e);
      if (n && n.scene !== null && n.scene !== undefined) selectScene(n.scene);
    });
  } else {
    const sec = document.getElementById("lineage-section");
    if (sec) sec.hidden = true;
  }

  // ---------- start ----------
  function resize() {
    const w = Math.max(320, Math.floor(canvas.parentElement.clientWidth));
    canvas.width = w;
    canvas.height = Math.max(300, Math.floor(w * 0.56));
    render();
  }
  window.addEventListener("resize", resize);
  document.getElementById("title").textContent = data.title;
  document.getElementById("subtitle").textContent = data.subtitle || "";
  resize();
  selectScene(0);
  setTimeout(tick, TICK_MS);
})();
