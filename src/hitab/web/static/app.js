// hitab trainer page: one WebSocket for frames and commands, plain HTTP reads for the rest.
// No framework and nothing fetched from elsewhere: the package serves every byte of the page.
"use strict";

(() => {
  const $ = (sel) => document.querySelector(sel);
  const el = (tag, attrs = {}, ...kids) => {
    const e = document.createElement(tag);
    for (const [k, v] of Object.entries(attrs)) {
      if (v === undefined || v === null || v === false) continue;
      if (k === "class") e.className = v;
      else if (k === "text") e.textContent = v;
      else if (k.startsWith("on")) e.addEventListener(k.slice(2), v);
      else if (k === "dataset") Object.assign(e.dataset, v);
      else e.setAttribute(k, v === true ? "" : v);
    }
    for (const k of kids.flat()) if (k !== null && k !== undefined) e.append(k instanceof Node ? k : String(k));
    return e;
  };
  const SVG = "http://www.w3.org/2000/svg";
  const svg = (tag, attrs = {}, ...kids) => {
    const e = document.createElementNS(SVG, tag);
    for (const [k, v] of Object.entries(attrs)) if (v !== undefined && v !== null) e.setAttribute(k, v);
    for (const k of kids) e.append(k instanceof Node ? k : document.createTextNode(String(k)));
    return e;
  };
  const FLAGS = new Set(["start", "done", "failed"]);
  const STATE_KEYS = ["1", "2", "3", "4", "5", "6", "7", "8", "9", "0"];

  // ------------------------------------------------------------------ state of the page

  const app = {
    ws: null, connected: false, youDrive: false, driver: false, nextId: 1, pending: new Map(),
    scene: null, info: null, header: null, robots: null, objects: null, dirty: false,
    hfa: undefined, hfaDoc: null, library: null, picked: null, tab: "diagram",
    framesSeen: 0, painted: 0, fpsShown: 0, fpsT0: performance.now(), lastTick: -1, retry: 500,
    stateKeys: new Map(), currentState: null, mode: "training", lastLevel: 0,
  };
  window.hitabPage = app; // for a curious developer's console; the page itself never reads it back

  // ------------------------------------------------------------------ the connection

  function wsURL() {
    const u = new URL("/ws", location.href);
    u.protocol = location.protocol === "https:" ? "wss:" : "ws:";
    u.search = "";
    return u.toString();
  }

  function connect() {
    setConn(false, "connecting…");
    const ws = new WebSocket(wsURL());
    ws.binaryType = "arraybuffer";
    app.ws = ws;
    ws.onopen = () => {
      app.retry = 500;
      ws.send(JSON.stringify({ cmd: "hello", client: "page", drive: true, id: app.nextId++ }));
    };
    ws.onmessage = (ev) => {
      if (typeof ev.data === "string") onMessage(JSON.parse(ev.data));
      else onFrame(ev.data);
    };
    ws.onclose = (ev) => {
      app.connected = false;
      for (const { reject } of app.pending.values()) reject(new Error("the connection closed"));
      app.pending.clear();
      const why = ev.reason ? `: ${ev.reason}` : "";
      setConn(false, `disconnected${why}; retrying…`);
      if (ev.code === 1008 && ev.reason.startsWith("refused")) { status(ev.reason, "error"); }
      setTimeout(connect, app.retry);
      app.retry = Math.min(app.retry * 2, 5000);
    };
  }

  function setConn(on, text) {
    $("#conn-dot").classList.toggle("off", !on);
    $("#conn-text").textContent = text;
  }

  /** Send a command; resolves with the ok reply, rejects (after showing it) with the error. */
  function send(cmd, fields = {}) {
    if (!app.ws || app.ws.readyState !== WebSocket.OPEN) {
      status("not connected: the command was not sent", "error");
      return Promise.reject(new Error("not connected"));
    }
    const id = app.nextId++;
    app.ws.send(JSON.stringify({ cmd, id, ...fields }));
    return new Promise((resolve, reject) => app.pending.set(id, { resolve, reject, cmd }));
  }

  function quiet(p) { p.catch(() => {}); return p; }

  function onMessage(m) {
    const waiting = m.id !== undefined ? app.pending.get(m.id) : undefined;
    if (waiting) app.pending.delete(m.id);
    switch (m.type) {
      case "welcome":
        app.connected = true;
        app.info = m.info;
        setConn(true, "connected");
        $("#scenario-name").textContent = m.info.scenario || m.info.title;
        document.title = `hitab · ${m.info.scenario || m.info.title}`;
        $("#scenario-name").title = m.info.description || "";
        $("#project-path").textContent = m.info.project;
        $("#project-path").title = m.info.project;
        setScene(m.scene);
        setControl(m.you_drive, m.driver);
        fillLevels();
        refreshLibrary();
        status(m.info.description || "connected");
        break;
      case "control":
        setControl(m.you_drive, m.driver);
        break;
      case "scene":
        setScene(m.scene);
        break;
      case "ok":
        // What the command caused, every page hears as events; the reply's words are for the rest.
        if (m.text && !m.events) status(m.text);
        if (waiting) waiting.resolve(m);
        break;
      case "pong":
        if (waiting) waiting.resolve(m);
        break;
      case "error":
        status(m.error, "error");
        if (waiting) waiting.reject(new Error(m.error));
        break;
      case "event":
        onEvent(m);
        break;
      default:
        log(`unexpected message ${m.type}`, "error");
    }
  }

  function onEvent(m) {
    if (m.text) status(m.text, m.event === "error" ? "error" : "", m.event);
    switch (m.event) {
      case "recorded": case "examples":
        soon("examples", refreshExamples, 250);
        soon("hfa", () => refreshHFA(true), 250);
        break;
      case "learned":
        soon("hfa", () => refreshHFA(true), 50);
        if (app.picked) soon("rules", showRules, 80);
        break;
      case "saved":
        soon("library", refreshLibrary, 50);
        soon("hfa", () => refreshHFA(true), 60);
        break;
      case "mode":
        setMode(m.mode);
        break;
    }
  }

  const timers = {};
  function soon(key, fn, ms) {
    clearTimeout(timers[key]);
    timers[key] = setTimeout(fn, ms);
  }

  function setControl(youDrive, driver) {
    app.youDrive = youDrive;
    app.driver = driver;
    const badge = $("#drive-badge");
    badge.textContent = youDrive ? "driving" : "watching";
    badge.classList.toggle("drive", youDrive);
    badge.title = youDrive ? "this page drives the session" : "another page drives; this one watches";
    $("#take-control").hidden = youDrive;
    document.body.classList.toggle("watching", !youDrive);
  }

  async function api(path) {
    const r = await fetch(path, { cache: "no-store" });
    if (!r.ok) {
      let detail = r.statusText;
      try { detail = (await r.json()).detail || detail; } catch { /* plain text */ }
      throw new Error(detail);
    }
    return r.json();
  }

  // ------------------------------------------------------------------ status line

  let lastEvent = { event: "", text: "", t: 0 };
  function status(text, kind = "", event = "") {
    const s = $("#status");
    const now = performance.now();
    // Switching to testing says two things at once: what was learned, and the new mode.
    const shown = event === "mode" && lastEvent.event === "learned" && now - lastEvent.t < 500 ? `${lastEvent.text}; ${text}` : text;
    s.textContent = shown;
    s.classList.toggle("error", kind === "error");
    lastEvent = { event, text, t: now };
    log(text, kind);
  }

  function log(text, kind = "") {
    const ol = $("#log");
    const t = new Date();
    const hh = t.toTimeString().slice(0, 8);
    app.logged = (app.logged || 0) + 1;
    const top = ol.firstElementChild;
    if (top && top.dataset.text === text) {
      // The same thing again (a flag raised every tick at the ball): one line, counted.
      const times = Number(top.dataset.times) + 1;
      top.dataset.times = String(times);
      top.dataset.n = String(app.logged);
      top.querySelector("time").textContent = hh;
      top.querySelector(".times").textContent = `×${times}`;
      return;
    }
    ol.prepend(el("li", { class: kind, dataset: { n: app.logged, text, times: 1 } },
      el("time", { text: hh }), el("span", { text }), el("span", { class: "times" })));
    while (ol.children.length > 60) ol.lastChild.remove();
  }

  // ------------------------------------------------------------------ frames

  const dec = new TextDecoder();
  function onFrame(buf) {
    const dv = new DataView(buf);
    const magic = String.fromCharCode(dv.getUint8(0), dv.getUint8(1), dv.getUint8(2), dv.getUint8(3));
    if (magic !== "HTF1") { log(`a frame with an unknown format (${magic})`, "error"); return; }
    const size = dv.getUint32(4, true);
    const head = JSON.parse(dec.decode(new Uint8Array(buf, 8, size)));
    const n = head.n, m = head.m;
    app.robots = new Float32Array(buf, 8 + size, n * 5);
    app.objects = new Float32Array(buf, 8 + size + n * 20, m * 3);
    app.header = head;
    app.dirty = true;
    onHeader(head);
  }

  function onHeader(h) {
    $("#hud-tick").textContent = `tick ${h.tick}`;
    $("#hud-episode").textContent = `episode ${h.episode}`;
    if (h.paused !== app.paused) {
      app.paused = h.paused;
      $("#pause-label").textContent = h.paused ? "Run" : "Pause";
      $("#pause-ico").textContent = h.paused ? "▶" : "❚❚";
    }
    if (document.activeElement !== $("#speed") && Number($("#speed").value) !== h.tps) {
      $("#speed").value = String(h.tps);
      $("#speed-out").textContent = fmt(h.tps);
    }
    if (h.mode !== app.mode) setMode(h.mode);
    if (h.hfa !== app.hfa) {
      app.hfa = h.hfa;
      $("#hfa-name").textContent = h.hfa || "nothing yet";
      setMode(h.mode);
      for (const id of ["#btn-undo", "#btn-redo", "#btn-save", "#mode-training", "#mode-testing"]) $(id).disabled = !h.hfa;
      app.picked = null;
      $("#rules").textContent = "";
      $("#rules-state").textContent = "click a state";
      refreshHFA(true);
      refreshExamples();
    }
    const who = h.level ? `coordinator ${h.agent} (level ${h.level})` : `agent ${h.agent}`;
    $("#agent-line").textContent = h.hfa ? `on ${who}` : who;
    if (document.activeElement !== $("#agent-select")) $("#agent-select").value = String(h.agent);
    if (Number($("#level-select").value || 0) !== h.level) $("#level-select").value = String(h.level);
    const top = h.stack && h.stack.length ? h.stack[0][1] : null;
    const inHfa = h.stack && h.stack.length && h.stack[0][0] === h.hfa;
    setCurrent(inHfa ? top : null, h.stack || []);
    showFeatures(h.features || {});
    showCoordinators(h);
  }

  function fmt(x) { return Number.isInteger(x) ? String(x) : x.toFixed(1); }

  function setMode(mode) {
    app.mode = mode;
    $("#mode-training").classList.toggle("on", mode === "training");
    $("#mode-testing").classList.toggle("on", mode === "testing");
    document.body.classList.toggle("testing", mode === "testing");
    const hint = $("#hint");
    hint.classList.toggle("testing", mode === "testing");
    if (!app.hfa) hint.textContent = "Pick a lesson in the Library, or define a new HFA.";
    else if (mode === "testing") hint.textContent = "Testing: the learned HFA runs on its own. Press a state's key to correct it (back to training). T: training.";
    else hint.textContent = "Training: press a state's key whenever the agent should change what it does. T: test what it learned.";
  }

  function setCurrent(state, stack) {
    if (state === app.currentState && stack.length === (app.stackLen || 0)) return;
    app.currentState = state;
    app.stackLen = stack.length;
    for (const b of document.querySelectorAll("#state-buttons .state-btn")) {
      b.classList.toggle("current", b.dataset.state === state);
    }
    for (const g of document.querySelectorAll("#diagram .node")) {
      g.classList.toggle("current", g.dataset.state === state);
    }
    $("#stack-line").textContent = stack.length ? stack.map(([h, s]) => `${h}:${s}`).join("  ›  ") : "";
  }

  function showFeatures(f) {
    const body = $("#features tbody");
    const keys = Object.keys(f);
    if (body.dataset.keys !== keys.join("|")) {
      body.replaceChildren(...keys.map((k) => el("tr", { dataset: { col: k } }, el("td", { text: k }), el("td"))));
      body.dataset.keys = keys.join("|");
    }
    for (const tr of body.children) {
      const v = f[tr.dataset.col];
      const td = tr.lastChild;
      const text = v === null || v === undefined ? "—" : (Number.isInteger(v) ? String(v) : v.toFixed(2));
      if (td.textContent !== text) td.textContent = text;
      tr.classList.toggle("on", v === 1);
    }
  }

  function showCoordinators(h) {
    const box = $("#coordinators");
    const levels = h.levels || [];
    if (!levels.length) { box.hidden = true; return; }
    box.hidden = false;
    const chips = [];
    levels.forEach((lv, i) => {
      for (let a = 0; a < lv.n; a++) {
        const label = lv.labels[lv.index[a]];
        const on = h.level === i + 1 && h.agent === a;
        chips.push(`${i + 1}:${a}:${label}:${on}`);
      }
    });
    const key = chips.join("|");
    if (box.dataset.key === key) return;
    box.dataset.key = key;
    box.replaceChildren(el("span", { class: "label", text: "Coordinators" }), ...chips.map((c) => {
      const [lv, a, label, on] = c.split(":");
      return el("button", {
        class: "chip link" + (on === "true" ? " on" : ""), title: `train coordinator ${a} of level ${lv}`,
        onclick: () => quiet(send("select", { level: Number(lv), index: Number(a) })),
      }, levels.length > 1 ? `L${lv} #${a} ${label}` : `#${a} ${label}`);
    }));
  }

  // ------------------------------------------------------------------ the world canvas

  const canvas = $("#world");
  const ctx = canvas.getContext("2d");
  const KIND = { ball: "#ff8c00", intruder: "#d72828", boss: "#8232aa", home: "#3caa50", box: "#966432" };
  const PALETTE = ["#3b5bdb", "#0c8599", "#e8590c", "#2f9e44", "#ae3ec9", "#f08c00", "#c2255c", "#1098ad",
    "#5c940d", "#6741d9", "#d9480f", "#495057"];
  // Colours go to states in the order they first appear, so the few on screen never share one.
  const colourOf = new Map();
  function stateColour(label) {
    const leaf = label.split("/").pop();
    if (!colourOf.has(leaf)) colourOf.set(leaf, PALETTE[colourOf.size % PALETTE.length]);
    return colourOf.get(leaf);
  }

  function setScene(scene) {
    app.scene = scene;
    layout();
    app.dirty = true;
  }

  /** Where each copy of the world goes on the canvas (copies side by side in a grid). */
  function layout() {
    const s = app.scene;
    if (!s) return;
    const wrap = $("#canvas-wrap");
    const cssW = Math.max(200, wrap.clientWidth);
    let W = 1, H = 1, cols = 1, rows = 1;
    if (s.world === "arena") {
      cols = Math.ceil(Math.sqrt(s.copies));
      rows = Math.ceil(s.copies / cols);
      W = s.width; H = s.height;
    } else if (s.world === "line") {
      W = s.length; H = s.length / 4;
    } else if (s.world === "points") {
      W = s.width || 1; H = s.height || 1;
    }
    const pad = 10, gap = cols > 1 ? 6 : 0;
    const cell = (cssW - 2 * pad - gap * (cols - 1)) / cols;
    const scale = cell / W;
    // Leave room under the canvas for the controls and the status line.
    const cssH = Math.min(2 * pad + rows * H * scale + gap * (rows - 1), Math.max(260, window.innerHeight - 300));
    const dpr = window.devicePixelRatio || 1;
    canvas.style.height = `${cssH}px`;
    canvas.width = Math.round(cssW * dpr);
    canvas.height = Math.round(cssH * dpr);
    const fit = Math.min(scale, (cssH - 2 * pad - gap * (rows - 1)) / (rows * H));
    const used = cols * W * fit + gap * (cols - 1);
    const left = Math.max(pad, (cssW - used) / 2);
    app.view = { cols, rows, W, H, scale: fit, pad, left, gap, dpr, cssW, cssH };
    drawLegend();
  }

  function toScreen(copy, x, y) {
    const v = app.view;
    const c = copy % v.cols, r = Math.floor(copy / v.cols);
    const ox = v.left + c * (v.W * v.scale + v.gap), oy = v.pad + r * (v.H * v.scale + v.gap);
    return [ox + x * v.scale, oy + (v.H - y) * v.scale];
  }

  function draw() {
    requestAnimationFrame(draw);
    const now = performance.now();
    if (now - app.fpsT0 >= 1000) {
      app.fpsShown = (app.framesSeen * 1000) / (now - app.fpsT0);
      app.framesSeen = 0;
      app.fpsT0 = now;
      $("#hud-fps").textContent = `${app.fpsShown.toFixed(0)} fps`;
      $("#hud-fps").title = "frames painted per second";
    }
    if (!app.dirty || !app.scene || !app.view || !app.robots) return;
    app.dirty = false;
    app.framesSeen++;
    app.painted++;
    const v = app.view, s = app.scene;
    ctx.setTransform(v.dpr, 0, 0, v.dpr, 0, 0);
    ctx.clearRect(0, 0, v.cssW, v.cssH);
    if (s.world === "arena") drawArena(s);
    else if (s.world === "line") drawLine(s);
    else drawPoints(s);
    drawLegend();
  }

  function drawArena(s) {
    const v = app.view, h = app.header, R = app.robots, O = app.objects;
    const copies = s.copies, k = s.objects.length;
    const many = h.n > 24;
    for (let c = 0; c < copies; c++) {
      const [x0, y0] = toScreen(c, 0, s.height);
      const w = s.width * v.scale, hh = s.height * v.scale;
      ctx.fillStyle = "#fdfcf9";
      ctx.fillRect(x0, y0, w, hh);
      ctx.strokeStyle = "#3c3c3c";
      ctx.lineWidth = many ? 1 : 2;
      ctx.strokeRect(x0, y0, w, hh);
      ctx.fillStyle = "#a6a6a6";
      for (const [ox, oy, orad] of s.obstacles[c] || []) {
        const [px, py] = toScreen(c, ox, oy);
        ctx.beginPath(); ctx.arc(px, py, orad * v.scale, 0, 2 * Math.PI); ctx.fill();
      }
    }
    // fields of view first, under everything, clipped to each copy's walls
    for (let a = 0; a < h.n; a++) {
      const c = Math.floor(a / s.per_copy);
      const x = R[a * 5], y = R[a * 5 + 1], hd = R[a * 5 + 2];
      const fov = s.robots.fov[a], rng = s.robots.range[a];
      const [px, py] = toScreen(c, x, y);
      const [x0, y0] = toScreen(c, 0, s.height);
      ctx.save();
      ctx.beginPath(); ctx.rect(x0, y0, s.width * v.scale, s.height * v.scale); ctx.clip();
      const mine = a === h.agent && h.level === 0;
      ctx.fillStyle = mine ? "rgba(59,91,219,0.09)" : "rgba(59,91,219,0.05)";
      ctx.beginPath(); ctx.moveTo(px, py);
      ctx.arc(px, py, rng * v.scale, -hd - fov / 2, -hd + fov / 2);
      ctx.closePath(); ctx.fill();
      if (mine && !many) { ctx.strokeStyle = "rgba(59,91,219,0.35)"; ctx.lineWidth = 1; ctx.stroke(); }
      ctx.restore();
    }
    for (let c = 0; c < copies; c++) {
      for (let j = 0; j < k; j++) {
        const i = c * k + j;
        if (!O[i * 3 + 2]) continue;
        const spec = s.objects[j];
        const [px, py] = toScreen(c, O[i * 3], O[i * 3 + 1]);
        const col = KIND[spec.kind] || "#5a5a5a";
        if (spec.reach > 0) {
          ctx.fillStyle = col + "22"; ctx.strokeStyle = col + "99"; ctx.lineWidth = 1;
          ctx.beginPath(); ctx.arc(px, py, spec.reach * v.scale, 0, 2 * Math.PI); ctx.fill(); ctx.stroke();
        }
        const r = Math.max(spec.radius * v.scale, 2.5);
        if (spec.kind === "home") {
          ctx.strokeStyle = col; ctx.lineWidth = 3; ctx.strokeRect(px - r, py - r, 2 * r, 2 * r);
        } else {
          ctx.fillStyle = col; ctx.beginPath(); ctx.arc(px, py, r, 0, 2 * Math.PI); ctx.fill();
        }
        if (!many && copies === 1) {
          ctx.fillStyle = "#6b7280"; ctx.font = "11px system-ui, sans-serif";
          ctx.fillText(spec.name, px + r + 3, py + r + 10);
        }
      }
    }
    for (let a = 0; a < h.n; a++) {
      const c = Math.floor(a / s.per_copy);
      const x = R[a * 5], y = R[a * 5 + 1], hd = R[a * 5 + 2], lab = h.labels[R[a * 5 + 3]] || "", fl = R[a * 5 + 4];
      const [px, py] = toScreen(c, x, y);
      const r = Math.max(s.robots.radius[a] * v.scale, 3);
      const chosen = a === h.agent && h.level === 0;
      ctx.fillStyle = stateColour(lab);
      ctx.beginPath(); ctx.arc(px, py, r, 0, 2 * Math.PI); ctx.fill();
      ctx.lineWidth = chosen ? 3 : 1.5;
      ctx.strokeStyle = fl & 1 ? "#d72828" : chosen ? "#111" : "#222";
      ctx.stroke();
      if (chosen) {
        ctx.strokeStyle = "rgba(17,17,17,0.35)"; ctx.lineWidth = 1; ctx.setLineDash([3, 3]);
        ctx.beginPath(); ctx.arc(px, py, r + 6, 0, 2 * Math.PI); ctx.stroke(); ctx.setLineDash([]);
      }
      ctx.strokeStyle = "#fff"; ctx.lineWidth = Math.max(1.5, r / 4);
      ctx.beginPath(); ctx.moveTo(px, py); ctx.lineTo(px + Math.cos(hd) * r * 1.5, py - Math.sin(hd) * r * 1.5); ctx.stroke();
      if (fl & 2) { ctx.strokeStyle = "#e8590c"; ctx.lineWidth = 2; ctx.beginPath(); ctx.arc(px, py, r + 3, 0, 2 * Math.PI); ctx.stroke(); }
      if (!many) {
        ctx.font = chosen ? "600 13px system-ui, sans-serif" : "12px system-ui, sans-serif";
        const text = lab;
        const tw = ctx.measureText(text).width;
        // Above and to the right, clear of what the robot is touching (to the left near the right wall).
        const [wallX] = toScreen(c, s.width, 0);
        const lx = px + r * 0.7 + 4 + tw + 8 > wallX ? px - r * 0.7 - 10 - tw : px + r * 0.7 + 4, ly = py - r - 10;
        ctx.fillStyle = "rgba(255,255,255,0.85)";
        ctx.fillRect(lx, ly - 9, tw + 6, 17);
        ctx.fillStyle = "#1f2328";
        ctx.fillText(text, lx + 3, ly + 4);
      }
    }
  }

  function drawLine(s) {
    const v = app.view, h = app.header, R = app.robots;
    const y = s.length / 8;
    const [x0, py] = toScreen(0, 0, y), [x1] = toScreen(0, s.length, y);
    ctx.strokeStyle = "#3c3c3c"; ctx.lineWidth = 2;
    ctx.beginPath(); ctx.moveTo(x0, py); ctx.lineTo(x1, py); ctx.stroke();
    for (const o of s.objects) {
      const [px] = toScreen(0, o.x, y);
      ctx.fillStyle = KIND[o.kind] || "#3caa50";
      ctx.fillRect(px - 4, py - 14, 8, 28);
      ctx.fillStyle = "#6b7280"; ctx.font = "11px system-ui, sans-serif"; ctx.fillText(o.name, px - 10, py + 28);
    }
    for (let a = 0; a < h.n; a++) {
      const [px] = toScreen(0, R[a * 5], y);
      const lab = h.labels[R[a * 5 + 3]] || "";
      const yy = py - 22 - (a % 4) * 14;
      ctx.fillStyle = stateColour(lab);
      ctx.beginPath(); ctx.arc(px, yy, 7, 0, 2 * Math.PI); ctx.fill();
      const dir = Math.cos(R[a * 5 + 2]) >= 0 ? 1 : -1;
      ctx.strokeStyle = "#fff"; ctx.lineWidth = 2;
      ctx.beginPath(); ctx.moveTo(px, yy); ctx.lineTo(px + 8 * dir, yy); ctx.stroke();
      if (h.n <= 8) { ctx.fillStyle = "#1f2328"; ctx.font = "12px system-ui, sans-serif"; ctx.fillText(lab, px + 10, yy - 8); }
    }
    void v;
  }

  function drawPoints(s) {
    const h = app.header, R = app.robots;
    for (let a = 0; a < h.n; a++) {
      const [px, py] = toScreen(0, R[a * 5], R[a * 5 + 1]);
      ctx.fillStyle = stateColour(h.labels[R[a * 5 + 3]] || "");
      ctx.beginPath(); ctx.arc(px, py, 5, 0, 2 * Math.PI); ctx.fill();
    }
    void s;
  }

  function drawLegend() {
    const h = app.header;
    if (!h) return;
    const key = h.labels.join("|");
    const box = $("#legend");
    if (box.dataset.key === key) return;
    box.dataset.key = key;
    box.replaceChildren(...h.labels.map((l) => el("span", {}, el("i", { style: `background:${stateColour(l)}` }), l)));
  }

  canvas.addEventListener("click", (ev) => {
    const s = app.scene, h = app.header, R = app.robots;
    if (!s || !h || !R || s.world !== "arena") return;
    const rect = canvas.getBoundingClientRect();
    const mx = ev.clientX - rect.left, my = ev.clientY - rect.top;
    let best = -1, bestD = 1e9;
    for (let a = 0; a < h.n; a++) {
      const [px, py] = toScreen(Math.floor(a / s.per_copy), R[a * 5], R[a * 5 + 1]);
      const d = Math.hypot(px - mx, py - my);
      if (d < bestD) { bestD = d; best = a; }
    }
    if (best >= 0 && bestD < 24) quiet(send("select", { level: 0, index: best }));
  });
  window.addEventListener("resize", () => { layout(); app.dirty = true; });

  // ------------------------------------------------------------------ training controls

  function fillLevels() {
    const sel = $("#level-select");
    const levels = (app.info && app.info.levels) || 1;
    sel.replaceChildren(...Array.from({ length: levels }, (_, i) =>
      el("option", { value: String(i), text: i === 0 ? "agents" : `coordinators (level ${i})` })));
    $("#select-row").classList.toggle("single", levels === 1 && app.info.agents === 1);
  }

  $("#level-select").addEventListener("change", () => {
    quiet(send("select", { level: Number($("#level-select").value), index: 0 }));
  });
  $("#agent-select").addEventListener("change", () => {
    quiet(send("select", { level: Number($("#level-select").value || 0), index: Number($("#agent-select").value) }));
  });

  function stateButtons(doc) {
    const box = $("#state-buttons");
    app.stateKeys.clear();
    if (!doc) { box.replaceChildren(); return; }
    let i = 0;
    const btns = [];
    for (const st of doc.states) {
      if (st.name === "start") continue;
      const key = i < STATE_KEYS.length ? STATE_KEYS[i] : null;
      i++;
      if (key) app.stateKeys.set(key, st.name);
      btns.push(el("button", {
        class: "state-btn" + (st.kind === "flag" ? " flag" : "") + (st.name === app.currentState ? " current" : ""),
        dataset: { state: st.name }, title: `${st.signature}${key ? ` (key ${key})` : ""}`,
        onclick: () => chooseState(st.name),
      }, el("span", { class: "nm", text: st.name }), el("span", { class: "bh", text: st.signature }),
      key ? el("kbd", { text: key }) : null));
    }
    box.replaceChildren(...btns);
  }

  function chooseState(name) {
    const b = document.querySelector(`#state-buttons .state-btn[data-state="${CSS.escape(name)}"]`);
    if (b) { b.classList.remove("pulse"); void b.offsetWidth; b.classList.add("pulse"); }
    quiet(send(app.mode === "testing" ? "correct" : "choose", { state: name }));
  }

  $("#mode-training").addEventListener("click", () => quiet(send("mode", { mode: "training" })));
  $("#mode-testing").addEventListener("click", () => quiet(send("mode", { mode: "testing" })));
  $("#btn-undo").addEventListener("click", () => quiet(send("undo")));
  $("#btn-redo").addEventListener("click", () => quiet(send("redo")));
  $("#btn-save").addEventListener("click", openSave);
  $("#take-control").addEventListener("click", () => quiet(send("take_control", { force: true })));

  $("#btn-pause").addEventListener("click", () => quiet(send(app.paused ? "resume" : "pause")));
  $("#btn-step").addEventListener("click", () => quiet(send("step", { n: 1 })));
  $("#btn-reset").addEventListener("click", () => {
    const seed = $("#seed").value.trim();
    quiet(send("reset", seed === "" ? {} : { seed: Number(seed) }));
  });
  $("#speed").addEventListener("input", () => {
    $("#speed-out").textContent = $("#speed").value;
    soon("speed", () => quiet(send("speed", { tps: Number($("#speed").value) })), 120);
  });
  function nudgeSpeed(factor) {
    const v = Math.max(1, Math.min(300, Math.round(Number($("#speed").value) * factor) || 1));
    $("#speed").value = String(v);
    $("#speed-out").textContent = String(v);
    quiet(send("speed", { tps: v }));
  }

  document.addEventListener("keydown", (ev) => {
    if (ev.ctrlKey || ev.metaKey || ev.altKey) return;
    const t = ev.target;
    // Keys train unless the demonstrator is typing (a slider or a checkbox in focus still lets them through).
    const typing = t && ((t.tagName === "INPUT" && !["range", "checkbox", "radio", "button"].includes(t.type)) ||
      t.tagName === "SELECT" || t.tagName === "TEXTAREA");
    if (typing) return;
    if ($("#save-dialog").open) return;
    const k = ev.key;
    let handled = true;
    if (app.stateKeys.has(k)) chooseState(app.stateKeys.get(k));
    else if (k === "t" || k === "T") quiet(send("toggle"));
    else if (k === " ") quiet(send(app.paused ? "resume" : "pause"));
    else if (k === ".") quiet(send("step", { n: 1 }));
    else if (k === "r" || k === "R") $("#btn-reset").click();
    else if (k === "z" || k === "Z") quiet(send("undo"));
    else if (k === "y" || k === "Y") quiet(send("redo"));
    else if (k === "s" || k === "S") openSave();
    else if (k === "[") nudgeSpeed(1 / 1.5);
    else if (k === "]") nudgeSpeed(1.5);
    else handled = false;
    if (handled) ev.preventDefault();
  });

  // ------------------------------------------------------------------ the HFA: diagram and rules

  async function refreshHFA(force = false) {
    if (!app.hfa) { app.hfaDoc = null; stateButtons(null); drawDiagram(null); fillExampleFilter(null); return; }
    if (!force && app.hfaDoc && app.hfaDoc.name === app.hfa) return;
    const name = app.hfa;
    try {
      const doc = await api(`/api/hfa/${encodeURIComponent(name)}`);
      if (name !== app.hfa) return;
      const changed = !app.hfaDoc || app.hfaDoc.name !== doc.name ||
        JSON.stringify(app.hfaDoc.states) !== JSON.stringify(doc.states);
      app.hfaDoc = doc;
      if (changed) { stateButtons(doc); fillExampleFilter(doc); }
      drawDiagram(doc);
      app.currentState = undefined; // re-apply the highlight to the new elements
      if (app.header) onHeader(app.header);
    } catch (e) {
      status(`could not read ${name}: ${e.message}`, "error");
    }
  }

  /** Columns by distance from start along the edges; flags at the right. */
  function placeStates(doc) {
    const names = doc.states.map((s) => s.name);
    const kind = Object.fromEntries(doc.states.map((s) => [s.name, s.kind]));
    const out = new Map(names.map((n) => [n, []]));
    for (const e of doc.edges) if (out.has(e.from) && e.from !== e.to) out.get(e.from).push(e.to);
    const depth = new Map([["start", 0]]);
    const queue = ["start"];
    while (queue.length) {
      const n = queue.shift();
      for (const m of out.get(n) || []) if (!depth.has(m) && !FLAGS.has(m) && kind[m] !== "flag") { depth.set(m, depth.get(n) + 1); queue.push(m); }
    }
    const plain = names.filter((n) => n !== "start" && kind[n] !== "flag");
    // At most two columns between start and the flags, so the diagram stays readable in its panel.
    for (const n of plain) depth.set(n, Math.min(depth.get(n) || 1, 2));
    const maxD = Math.max(1, ...plain.map((n) => depth.get(n)));
    for (const n of names) if (kind[n] === "flag" && n !== "start") depth.set(n, maxD + 1);
    const cols = new Map();
    for (const n of names) {
      const d = depth.get(n);
      if (!cols.has(d)) cols.set(d, []);
      cols.get(d).push(n);
    }
    return { depth, cols, ncols: Math.max(...cols.keys()) + 1 };
  }

  function drawDiagram(doc) {
    const box = $("#diagram");
    if (!doc) { box.replaceChildren(el("p", { class: "dim", text: "The HFA being trained is drawn here." })); return; }
    const { cols, ncols } = placeStates(doc);
    const NW = 112, NH = 44, GX = 44, GY = 22;
    const maxRows = Math.max(...[...cols.values()].map((c) => c.length));
    const W = ncols * NW + (ncols - 1) * GX + 20, H = maxRows * NH + (maxRows - 1) * GY + 24;
    const pos = new Map();
    for (const [d, list] of cols) {
      const colH = list.length * NH + (list.length - 1) * GY;
      list.forEach((n, i) => pos.set(n, { x: 10 + d * (NW + GX) + NW / 2, y: (H - colH) / 2 + i * (NH + GY) + NH / 2 }));
    }
    const root = svg("svg", { viewBox: `0 0 ${W} ${H}`, role: "img", "aria-label": `diagram of ${doc.name}` });
    root.append(svg("defs", {},
      svg("marker", { id: "arrow", viewBox: "0 0 10 10", refX: "9", refY: "5", markerWidth: "7", markerHeight: "7", orient: "auto-start-reverse" },
        svg("path", { d: "M0,0 L10,5 L0,10 z", fill: "#8a8f98" }))));
    const pairs = new Set(doc.edges.map((e) => `${e.from}>${e.to}`));
    const kindOf = Object.fromEntries(doc.states.map((s) => [s.name, s.kind]));
    const edgeLayer = svg("g", {});
    for (const e of doc.edges) {
      const a = pos.get(e.from), b = pos.get(e.to);
      if (!a || !b || e.from === e.to) continue;
      const both = pairs.has(`${e.to}>${e.from}`);
      const dx = b.x - a.x, dy = b.y - a.y, len = Math.hypot(dx, dy) || 1;
      const nx = -dy / len, ny = dx / len;
      // Edges that would run through a node in between (same row or same column) arc around it.
      const skips = (Math.abs(dy) < 1 && Math.abs(dx) > NW + GX + 5) || (Math.abs(dx) < 1 && Math.abs(dy) > NH + GY + 5);
      const bend = (both ? 18 : 0) + (skips ? 70 : 0);
      const mx = (a.x + b.x) / 2 + nx * bend, my = (a.y + b.y) / 2 + ny * bend;
      const p0 = edgePoint(a, mx, my, kindOf[e.from], NW, NH), p1 = edgePoint(b, mx, my, kindOf[e.to], NW, NH);
      edgeLayer.append(svg("path", {
        class: "edge" + (e.learned ? "" : " demo"), d: `M${p0.x},${p0.y} Q${mx},${my} ${p1.x},${p1.y}`, "marker-end": "url(#arrow)",
      }));
      if (e.examples) {
        edgeLayer.append(svg("text", { class: "edge-label", x: mx + nx * 6, y: my + ny * 6 - 2, "text-anchor": "middle" },
          `${e.examples}×`));
      }
    }
    root.append(edgeLayer);
    for (const st of doc.states) {
      const p = pos.get(st.name);
      const g = svg("g", {
        class: `node ${st.kind}${st.name === "start" ? " start" : ""}${st.name === app.picked ? " picked" : ""}`,
        "data-state": st.name, tabindex: "0",
      });
      g.dataset.state = st.name;
      if (st.kind === "flag") {
        g.append(svg("circle", { cx: p.x, cy: p.y, r: NH / 2 }));
        g.append(svg("text", { x: p.x, y: p.y }, st.name));
      } else {
        g.append(svg("rect", { x: p.x - NW / 2, y: p.y - NH / 2, width: NW, height: NH, rx: 9 }));
        g.append(svg("text", { x: p.x, y: p.y - 7 }, st.name));
        g.append(svg("text", { class: "bh", x: p.x, y: p.y + 10 }, clip(st.signature, 19)));
        if (st.learned) g.append(svg("circle", { class: "learned-dot", cx: p.x + NW / 2 - 8, cy: p.y - NH / 2 + 8, r: 3.5 }));
      }
      const title = svg("title", {}, `${st.name}: ${st.signature}${st.learned ? " (learned)" : ""} — click for its rules`);
      g.append(title);
      g.addEventListener("click", () => { app.picked = st.name; showRules(); markPicked(); });
      root.append(g);
    }
    root.style.maxWidth = `${Math.round(W * 1.15)}px`; // small HFAs are not blown up
    box.replaceChildren(root, el("p", { class: "legend-text",
      text: "solid: learned transition · dashed: demonstrated, not yet learned · n×: examples · green dot: the state has learned rules · click a state for its rules" }));
  }

  function clip(s, n) { return s.length > n ? s.slice(0, n - 1) + "…" : s; }

  function edgePoint(c, tx, ty, kind, NW, NH) {
    const dx = tx - c.x, dy = ty - c.y, len = Math.hypot(dx, dy) || 1;
    if (kind === "flag") return { x: c.x + (dx / len) * (NH / 2 + 2), y: c.y + (dy / len) * (NH / 2 + 2) };
    const sx = Math.abs(dx) > 1e-6 ? (NW / 2 + 2) / Math.abs(dx) : Infinity;
    const sy = Math.abs(dy) > 1e-6 ? (NH / 2 + 2) / Math.abs(dy) : Infinity;
    const s = Math.min(sx, sy);
    return { x: c.x + dx * s, y: c.y + dy * s };
  }

  function markPicked() {
    for (const g of document.querySelectorAll("#diagram .node")) g.classList.toggle("picked", g.dataset.state === app.picked);
  }

  async function showRules() {
    if (!app.hfa || !app.picked) return;
    $("#rules-state").textContent = `${app.picked} →`;
    try {
      const r = await api(`/api/rules?hfa=${encodeURIComponent(app.hfa)}&state=${encodeURIComponent(app.picked)}`);
      $("#rules-state").textContent = r.summary;
      $("#rules").textContent = r.rules;
    } catch (e) {
      $("#rules").textContent = e.message;
    }
  }

  // ------------------------------------------------------------------ examples

  function fillExampleFilter(doc) {
    const sel = $("#examples-filter");
    const keep = sel.value;
    const states = doc ? doc.states.filter((s) => s.kind !== "flag" || s.name === "start").map((s) => s.name) : [];
    sel.replaceChildren(el("option", { value: "", text: "all" }), ...states.map((s) => el("option", { value: s, text: s })));
    if (states.includes(keep)) sel.value = keep;
  }
  $("#examples-filter").addEventListener("change", refreshExamples);

  async function refreshExamples() {
    if (!app.hfa) {
      $("#examples thead").replaceChildren(); $("#examples tbody").replaceChildren();
      $("#examples-count").textContent = ""; $("#examples-total").textContent = "";
      return;
    }
    const state = $("#examples-filter").value;
    let doc;
    try {
      doc = await api(`/api/examples?hfa=${encodeURIComponent(app.hfa)}${state ? `&state=${encodeURIComponent(state)}` : ""}&limit=300`);
    } catch (e) { status(`could not read the examples: ${e.message}`, "error"); return; }
    if (!state) $("#examples-count").textContent = String(doc.total);
    $("#examples-total").textContent = `${doc.total} active example${doc.total === 1 ? "" : "s"}` +
      (doc.rows.length < doc.total ? ` (newest ${doc.rows.length} shown)` : "") + " · defaults in grey";
    $("#examples thead").replaceChildren(el("tr", {}, el("th", { text: "#" }), el("th", { text: "from → to" }),
      el("th", { text: "kind" }), el("th", { text: "ep" }), el("th", { text: "tick" }),
      ...doc.columns.map((c) => el("th", { text: c })), el("th")));
    $("#examples tbody").replaceChildren(...doc.rows.map((r) => el("tr", { class: r.kind, dataset: { id: r.id } },
      el("td", { text: r.id }), el("td", { class: "tr", text: `${r.from} → ${r.to}` }), el("td", { text: r.kind }),
      el("td", { text: r.episode }), el("td", { text: r.tick }),
      ...doc.columns.map((c) => el("td", { text: r.features[c] === undefined || r.features[c] === null ? "—" : fmtNum(r.features[c]) })),
      el("td", {}, el("button", {
        class: "small danger", title: `delete example #${r.id} (it stays in the file, out of learning)`,
        onclick: () => quiet(send("delete_example", { example: r.id })), "aria-label": `delete example ${r.id}`,
      }, "×")))));
  }

  function fmtNum(v) { return Number.isInteger(v) ? String(v) : v.toFixed(2); }

  // ------------------------------------------------------------------ the library

  async function refreshLibrary() {
    try {
      app.library = await api("/api/library");
    } catch (e) { status(`could not read the library: ${e.message}`, "error"); return; }
    drawLibrary();
    fillNewForm();
  }

  function chipLinks(names, cls = "") {
    return names.length ? names.map((n) => el("span", { class: `chip ${cls}`, text: n })) : [el("span", { class: "dim", text: "—" })];
  }

  function drawLibrary() {
    const lib = app.library, box = $("#library");
    const lessons = lib.templates.map((t) => {
      const ready = !t.missing.length;
      const btn = t.exists
        ? el("button", { class: "small primary", onclick: () => trainLesson(t) }, "Train again")
        : el("button", { class: "small primary", disabled: !ready, onclick: () => startLesson(t) }, "Start lesson");
      return el("div", { class: "lib-item lesson", dataset: { name: t.name } },
        el("div", { class: "nm", text: t.name + (t.parameters.length ? `(${t.parameters.join(", ")})` : "") }),
        el("div", { class: "doc", text: t.doc }),
        el("div", { class: "meta" }, el("b", { text: "states" }), ...t.states.filter((s) => s.name !== "start").map((s) => el("span", { class: "chip", text: `${s.name}: ${sig(s)}` }))),
        el("div", { class: "meta" }, el("b", { text: "features" }), ...chipLinks(t.features.map(sig))),
        !ready ? el("div", { class: "doc", text: `needs ${t.missing.join(", ")} in the library first` }) : null,
        el("div", { class: "btns" }, btn, el("button", { class: "small", onclick: () => prefillNew(t) }, "Edit as new HFA…")));
    });
    const hfas = lib.hfas.map((h) => el("div", { class: "lib-item", dataset: { name: h.name } },
      el("div", { class: "nm", text: h.name + (h.parameters.length ? `(${h.parameters.join(", ")})` : "") }),
      h.doc ? el("div", { class: "doc", text: h.doc }) : null,
      el("div", { class: "meta" }, el("b", { text: "states" }), ...h.states.filter((s) => s.name !== "start").map((s) => el("span", { class: "chip", text: `${s.name}: ${s.signature}` }))),
      el("div", { class: "meta" }, el("b", { text: "features" }), ...chipLinks(h.features)),
      el("div", { class: "meta" }, el("b", { text: "uses" }), ...chipLinks(h.uses), el("b", { text: "used by" }), ...chipLinks(h.used_by)),
      el("div", { class: "meta" }, el("span", { text: `${h.examples} examples` }), el("span", { text: `${h.learned.length} states learned` })),
      el("div", { class: "btns" }, ...trainControls(h))));
    const basics = lib.basics.map((b) => el("div", {},
      el("code", { text: b.name + (b.parameters.length ? `(${b.parameters.join(", ")})` : "") }), " ",
      el("span", { class: "dim", text: b.doc }),
      b.used_by.length ? el("span", { class: "used" }, " · used by ", ...b.used_by.map((u) => el("span", { class: "chip", text: u }))) : null));
    const feats = lib.features.map((f) => el("div", {},
      el("code", { text: f.name + (f.parameters.length ? `(${f.parameters.join(", ")})` : "") }), " ",
      el("span", { class: "chip", text: f.kind }), " ", el("span", { class: "dim", text: f.doc })));
    box.replaceChildren(
      lessons.length ? el("div", { class: "lib-section" }, el("h4", { text: "Lessons of this scenario" }), ...lessons) : null,
      el("div", { class: "lib-section" }, el("h4", { text: "Trained HFAs" }),
        ...(hfas.length ? hfas : [el("p", { class: "dim", text: "None yet: start a lesson, or define a new HFA." })])),
      el("div", { class: "lib-section" }, el("h4", { text: "Basic behaviours" }), el("div", { class: "basics-list" }, ...basics)),
      el("div", { class: "lib-section" }, el("h4", { text: "Features" }), el("div", { class: "basics-list" }, ...feats)),
      el("div", { class: "lib-section dim small-text", text: `targets in this world: ${lib.targets.join(", ") || "none"}` }));
  }

  function sig(s) {
    const roles = Object.entries(s.roles || {});
    if (roles.length) return roles.map(([r, use]) => `${r} → ${sig(use)}`).join(", ");
    const b = s.behaviour || s.feature;
    const vals = Object.values(s.bindings || {}).map((v) => (typeof v === "string" ? v : v.param));
    return vals.length ? `${b}(${vals.join(", ")})` : b;
  }

  /** A Train button, with a target to pick for each of the HFA's parameters. */
  function trainControls(h) {
    const targets = app.library.targets;
    const picks = h.parameters.map((p) => {
      const sel = el("select", { "aria-label": `${h.name}: target for ${p}` }, ...targets.map((t) => el("option", { value: t, text: t })));
      sel.dataset.param = p;
      return el("label", { class: "small-text" }, `${p} = `, sel);
    });
    const btn = el("button", {
      class: "small primary", onclick: () => {
        const bindings = {};
        for (const lab of picks) { const s = lab.querySelector("select"); bindings[s.dataset.param] = s.value; }
        const lesson = app.library.templates.some((t) => t.name === h.name) ? h.name : undefined;
        quiet(send("train", { name: h.name, bindings, ...(lesson ? { lesson } : {}) }));
      },
    }, h.name === app.hfa ? "Training" : "Train");
    return [...picks, btn];
  }

  function templateSpec(t) {
    return {
      name: t.name, doc: t.doc, parameters: t.parameters, lesson: t.name,
      states: t.states.filter((s) => s.name !== "start").map((s) => ({ name: s.name, behaviour: s.behaviour, bindings: s.bindings, roles: s.roles || {} })),
      features: t.features.map((f) => ({ feature: f.feature, bindings: f.bindings })),
      bindings: t.bindings,
    };
  }

  function startLesson(t) {
    const spec = templateSpec(t);
    quiet(send("new_hfa", spec).then(() => { refreshLibrary(); showTab("diagram"); }));
  }

  function trainLesson(t) {
    quiet(send("train", { name: t.name, lesson: t.name, bindings: t.bindings }).then(() => showTab("diagram")));
  }

  // ------------------------------------------------------------------ New HFA

  const form = $("#new-form");

  function behaviourOptions() {
    const lib = app.library;
    const groups = [
      ["basic behaviours", lib.basics.map((b) => [b.name, b.parameters])],
      ["trained HFAs", lib.hfas.map((h) => [h.name, h.parameters])],
      ["flags", [["done", []], ["failed", []]]],
    ];
    return groups;
  }

  function paramsOf(name) {
    const lib = app.library;
    const b = lib.basics.find((x) => x.name === name) || lib.hfas.find((x) => x.name === name);
    return b ? b.parameters : [];
  }

  function newParams() {
    return $("#new-params").value.split(/[\s,]+/).map((s) => s.trim()).filter(Boolean);
  }

  /** A select of what a parameter can be bound to: a world target, or a parameter of the new HFA. */
  function bindingSelect(label, value) {
    const opts = app.library.targets.map((t) => el("option", { value: `t:${t}`, text: t }));
    const ps = newParams().map((p) => el("option", { value: `p:${p}`, text: `parameter ${p}` }));
    const sel = el("select", { "aria-label": label }, ...opts, ...ps);
    if (value !== undefined) sel.value = typeof value === "string" ? `t:${value}` : `p:${value.param}`;
    return sel;
  }

  function readBinding(sel) {
    const v = sel.value;
    return v.startsWith("p:") ? { param: v.slice(2) } : v.slice(2);
  }

  /** A behaviour from the library and a binding for each of its parameters; read() gives both. */
  function behaviourPicker(label, behaviour, bindings) {
    const beh = el("select", { "aria-label": label }, ...behaviourOptions().map(([g, items]) =>
      el("optgroup", { label: g }, ...items.map(([n, ps]) => el("option", { value: n, text: ps.length ? `${n}(${ps.join(", ")})` : n })))));
    if (behaviour && !paramsOf(behaviour).length && ![...beh.options].some((o) => o.value === behaviour)) {
      beh.append(el("option", { value: behaviour, text: `${behaviour} (not in the library yet)` }));
    }
    if (behaviour) beh.value = behaviour;
    const binds = el("span", { class: "binds" });
    const fill = (values) => {
      binds.replaceChildren(...paramsOf(beh.value).map((p) => {
        const s = bindingSelect(`${p} of ${beh.value}`, values ? values[p] : undefined);
        s.dataset.param = p;
        return el("label", {}, `${p}=`, s);
      }));
    };
    beh.addEventListener("change", () => fill());
    fill(bindings);
    const read = () => ({
      behaviour: beh.value,
      bindings: Object.fromEntries([...binds.querySelectorAll("select")].map((s) => [s.dataset.param, readBinding(s)])),
    });
    return { beh, binds, read };
  }

  function stateRow(spec = {}) {
    const name = el("input", { class: "nm", placeholder: "state name", value: spec.name || "", "aria-label": "state name", required: true });
    const pick = behaviourPicker("behaviour", spec.behaviour, spec.bindings);
    // A coordinator's state may give each role of its children its own behaviour (a heterogeneous team).
    const roles = el("div", { class: "roles" });
    const addRole = (role = "", use = {}) => roles.append(roleRow(role, use));
    for (const [r, use] of Object.entries(spec.roles || {})) addRole(r, use);
    const row = el("div", { class: "state-row" }, name, pick.beh, pick.binds,
      el("button", { type: "button", class: "small", title: "give a role of the children its own behaviour in this state",
        onclick: () => addRole() }, "+ role"),
      el("button", { type: "button", class: "small", title: "remove this state", onclick: () => row.remove() }, "×"),
      roles);
    row.read = () => ({
      name: name.value.trim(), ...pick.read(),
      roles: Object.fromEntries([...roles.children].map((r) => r.read()).filter(([r]) => r)),
    });
    return row;
  }

  function roleRow(role, use) {
    const name = el("input", { class: "nm", placeholder: "role", value: role, "aria-label": "role name" });
    const pick = behaviourPicker("behaviour of the role", use.behaviour, use.bindings);
    const row = el("div", { class: "role-row" }, "role ", name, " runs ", pick.beh, pick.binds,
      el("button", { type: "button", class: "small", title: "remove this role", onclick: () => row.remove() }, "×"));
    row.read = () => [name.value.trim(), pick.read()];
    return row;
  }

  function featureRow(spec = {}) {
    const lib = app.library;
    const f = el("select", { "aria-label": "feature" }, ...lib.features.map((x) =>
      el("option", { value: x.name, text: x.parameters.length ? `${x.name}(${x.parameters.join(", ")})` : x.name, title: x.doc })));
    if (spec.feature) f.value = spec.feature;
    const binds = el("span", { class: "binds" });
    const fill = (values) => {
      const ps = (lib.features.find((x) => x.name === f.value) || { parameters: [] }).parameters;
      binds.replaceChildren(...ps.map((p) => {
        const s = bindingSelect(`${p} of ${f.value}`, values ? values[p] : undefined);
        s.dataset.param = p;
        return el("label", {}, `${p}=`, s);
      }));
    };
    f.addEventListener("change", () => fill());
    fill(spec.bindings);
    const row = el("div", { class: "state-row" }, f, binds,
      el("button", { type: "button", class: "small", title: "remove this feature", onclick: () => row.remove() }, "×"));
    row.read = () => ({
      feature: f.value,
      bindings: Object.fromEntries([...binds.querySelectorAll("select")].map((s) => [s.dataset.param, readBinding(s)])),
    });
    return row;
  }

  function fillNewForm() {
    if (form.dataset.ready) return;
    form.dataset.ready = "1";
    $("#new-states").replaceChildren(stateRow());
    $("#new-features").replaceChildren(featureRow({ feature: "done" }));
    fillTrainBindings();
  }

  function fillTrainBindings() {
    const box = $("#new-bindings");
    const prev = Object.fromEntries([...box.querySelectorAll("select")].map((s) => [s.dataset.param, s.value]));
    box.replaceChildren(...newParams().map((p) => {
      const s = el("select", { "aria-label": `train with ${p} =` }, ...app.library.targets.map((t) => el("option", { value: t, text: t })));
      s.dataset.param = p;
      if (prev[p]) s.value = prev[p];
      return el("label", { class: "small-text" }, `train with ${p} = `, s);
    }));
  }
  $("#new-params").addEventListener("change", () => {
    for (const row of [...$("#new-states").children, ...$("#new-features").children]) {
      const spec = row.read();
      row.replaceWith(spec.behaviour !== undefined ? stateRow(spec) : featureRow(spec));
    }
    fillTrainBindings();
  });

  function prefillNew(t) {
    form.dataset.ready = "1";
    $("#new-name").value = t.name;
    $("#new-params").value = t.parameters.join(", ");
    $("#new-lesson").value = t.name;
    $("#new-states").replaceChildren(...t.states.filter((s) => s.name !== "start").map((s) => stateRow(s)));
    $("#new-features").replaceChildren(...t.features.map((f) => featureRow(f)));
    fillTrainBindings();
    for (const s of $("#new-bindings").querySelectorAll("select")) if (t.bindings[s.dataset.param]) s.value = t.bindings[s.dataset.param];
    showTab("new");
  }

  $("#new-add-state").addEventListener("click", () => $("#new-states").append(stateRow()));
  $("#new-add-feature").addEventListener("click", () => $("#new-features").append(featureRow()));
  form.addEventListener("submit", (ev) => {
    ev.preventDefault();
    const spec = {
      name: $("#new-name").value.trim(),
      parameters: newParams(),
      states: [...$("#new-states").children].map((r) => r.read()),
      features: [...$("#new-features").children].map((r) => r.read()),
      bindings: Object.fromEntries([...$("#new-bindings").querySelectorAll("select")].map((s) => [s.dataset.param, s.value])),
    };
    const lesson = $("#new-lesson").value;
    if (lesson && lesson === spec.name) spec.lesson = lesson;
    quiet(send("new_hfa", spec).then(() => {
      form.dataset.ready = "";
      form.reset();
      $("#new-lesson").value = "";
      fillNewForm();
      refreshLibrary();
      showTab("diagram");
    }));
  });

  // ------------------------------------------------------------------ save

  function boundTargets() {
    const lib = app.library;
    const h = lib && lib.hfas.find((x) => x.name === app.hfa);
    if (!h) return [];
    const out = new Set();
    for (const s of h.states) for (const v of Object.values(s.bindings)) if (typeof v === "string") out.add(v);
    for (const f of h.feature_uses) for (const v of Object.values(f.bindings)) if (typeof v === "string") out.add(v);
    return [...out];
  }

  async function openSave() {
    if (!app.hfa) { status("nothing to save: start a lesson or define a new HFA first", "error"); return; }
    await refreshLibrary();
    $("#save-name").value = app.hfa;
    const taken = new Set((app.library.hfas.find((x) => x.name === app.hfa) || { parameters: [] }).parameters);
    const letters = ["T", "U", "V", "W"].filter((p) => !taken.has(p));
    $("#save-params").replaceChildren(...boundTargets().map((t, i) => el("div", { class: "param-row" },
      el("code", { text: t }), el("span", { text: "→ parameter" }),
      el("input", { "data-target": t, placeholder: letters[i] || "", pattern: "[A-Za-z_][A-Za-z0-9_\\-]*", "aria-label": `parameter for ${t}` }))));
    if (!boundTargets().length) $("#save-params").append(el("p", { class: "dim small-text", text: "It binds no targets: nothing to turn into parameters." }));
    $("#save-dialog").showModal();
    $("#save-name").select();
  }

  $("#save-form").addEventListener("submit", (ev) => {
    if (ev.submitter && ev.submitter.value === "cancel") return;
    ev.preventDefault();
    const parameters = {};
    for (const i of $("#save-params").querySelectorAll("input")) if (i.value.trim()) parameters[i.dataset.target] = i.value.trim();
    const name = $("#save-name").value.trim();
    send("save", { name, parameters }).then(() => { $("#save-dialog").close(); refreshLibrary(); }).catch(() => {});
  });

  // ------------------------------------------------------------------ tabs

  function showTab(name) {
    app.tab = name;
    for (const t of document.querySelectorAll(".tab")) t.classList.toggle("on", t.dataset.tab === name);
    for (const b of document.querySelectorAll(".tab-body")) b.hidden = b.dataset.body !== name;
    if (name === "examples") refreshExamples();
    if (name === "library") refreshLibrary();
  }
  for (const t of document.querySelectorAll(".tab")) t.addEventListener("click", () => showTab(t.dataset.tab));

  // ------------------------------------------------------------------ go

  setMode("training");
  connect();
  requestAnimationFrame(draw);
  setInterval(() => { if (app.connected) quiet(send("ping")); }, 15000);
})();
