// The page of `actionwords serve`: one WebSocket, one episode of this tab's own.
"use strict";

const $ = (id) => document.getElementById(id);
const COLOURS = { red: "#d91a1a", green: "#1ab326", blue: "#1a33d9" };
const UNIT_COLOURS = ["#2f6fdb", "#8e44ad", "#e67e22", "#d91a1a", "#1ab326", "#1a33d9", "#7f8c8d", "#16a085", "#c0a000"];

let info = null;          // /api/info, sent again in "hello"
let ws = null;
let commands = new Set(); // the valid two-word commands
let current = null;       // the running command ("command" message)
let scene = null;         // the episode ("episode" message)
let outputs = [];         // the namer's 9 outputs at every step of the stream
let marks = [];           // stream steps at which a command began
let logItem = null;       // the log entry of the running command
let frameUrl = null;
let frames = 0;
let suggestIndex = -1;

// ------------------------------------------------------------------ the socket
function connect() {
  const proto = location.protocol === "https:" ? "wss:" : "ws:";
  ws = new WebSocket(`${proto}//${location.host}/ws`);
  ws.binaryType = "blob";
  ws.onopen = () => setConn("connected", "on");
  ws.onclose = () => { setConn("disconnected: reload the page", "off"); setButtons(); };
  ws.onmessage = (ev) => {
    if (typeof ev.data === "string") handle(JSON.parse(ev.data));
    else showFrame(ev.data);
  };
}

function send(msg) {
  if (ws && ws.readyState === WebSocket.OPEN) ws.send(JSON.stringify(msg));
}

function setConn(text, cls) {
  const el = $("conn");
  el.textContent = text;
  el.className = "conn " + cls;
}

function showFrame(blob) {
  const url = URL.createObjectURL(blob);
  const img = $("view");
  const previous = frameUrl;
  frameUrl = url;
  img.onload = () => { if (previous) URL.revokeObjectURL(previous); };
  img.src = url;
  frames += 1;
  img.dataset.frames = String(frames);
}

// ------------------------------------------------------------------ messages
function handle(msg) {
  switch (msg.type) {
    case "hello": return setup(msg.info);
    case "episode": return onEpisode(msg);
    case "command": return onCommand(msg);
    case "step": return onStep(msg);
    case "end": return onEnd(msg);
    case "chain": return onChain(msg.chain);
    case "error": $("error").textContent = msg.error; return;
  }
}

function setup(i) {
  info = i;
  commands = new Set(i.commands);
  $("runinfo").textContent = `run ${i.run} (seed ${i.seed}, target from the ${i.target_source})`;
  const sc = $("scene");
  sc.innerHTML = "";
  sc.append(new Option("random (drawn from the seed)", "random"));
  for (const s of i.scenes) sc.append(new Option(s, s));
  const cam = $("camera");
  cam.innerHTML = "";
  for (const c of i.cameras) cam.append(new Option(c, c));
  const sp = $("speed");
  sp.innerHTML = "";
  for (const s of i.speeds) sp.append(new Option(s ? `${s} steps/s` : "as fast as it goes", String(s)));
  sp.value = String(i.default_speed);
  $("hint").textContent = `a verb (${i.verbs.join(", ")}) and an object word (${i.object_words.join(", ")})`;
  buildBars(i.units);
  drawHistory();
  fromAddress(i);
  validate();
  send({ type: "settings", speed: Number(sp.value), camera: cam.value });
  send({ type: "preview", scene: sc.value, seed: $("seed").value.trim() || null });
}

// ?scene=...&seed=...&command=...&speed=...&camera=... fill the form (a link can set a page up)
function fromAddress(i) {
  const q = new URLSearchParams(location.search);
  const scene = q.get("scene");
  if (scene && (scene === "random" || i.scenes.includes(scene))) $("scene").value = scene;
  if (/^\d+$/.test(q.get("seed") || "")) $("seed").value = q.get("seed");
  const command = (q.get("command") || "").trim().toLowerCase();
  if (commands.has(command)) $("command").value = command;
  if (q.has("speed") && i.speeds.map(String).includes(q.get("speed"))) $("speed").value = q.get("speed");
  if (q.has("camera") && i.cameras.includes(q.get("camera"))) $("camera").value = q.get("camera");
}

function onEpisode(msg) {
  scene = msg;
  current = null;
  outputs = [];
  marks = [];
  drawHistory();
  setBanner(msg.preview ? "ready" : "running", "idle", msg.preview ? `${msg.scene}` : "");
  buildSlots(msg.objects, null);
  $("step").textContent = "step –";
  $("measures").textContent = "";
  $("sentence").textContent = "…";
  if (!msg.preview) $("log").innerHTML = "";
  showReproduce(null);
}

function onCommand(msg) {
  current = msg;
  $("error").textContent = "";
  marks.push({ step: msg.stream_step, label: msg.command });
  buildSlots(scene.objects, msg);
  const source = msg.target_source === "truth" ? "the true position" : "the localizer's answer";
  $("attended").textContent = `"${msg.command}": the localizer says ${msg.localizer_slot} (truly ${msg.target_slot}); `
    + `the actor is sent to the ${msg.attended_slot} slot (${source})`;
  setBanner("running", "running", `${msg.command}${msg.how === "go" ? "" : " (" + (msg.how === "chain" ? "chained" : "changed") + ", arm not reset)"}`);
  logItem = document.createElement("li");
  logItem.innerHTML = `<b></b> <span class="v-running">running…</span> <span class="small"></span>`;
  logItem.querySelector("b").textContent = msg.command;
  $("log").append(logItem);
  $("log").scrollTop = $("log").scrollHeight;
  showReproduce(msg.how === "go" ? ["actionwords", "act", "RUN", `"${msg.command}"`, "--scene", `"${scene.scene}"`,
                                     "--seed", String(scene.seed)] : null);
  setButtons();
}

// the command line that gives the same episode (each argument kept on one line)
function showReproduce(args) {
  const box = $("reproduce");
  box.innerHTML = "";
  if (!args) return;
  box.append("the same episode on the command line: ");
  const code = document.createElement("code");
  args.forEach((a, k) => {
    if (k) code.append(" ");
    code.append(Object.assign(document.createElement("span"), { textContent: a }));
  });
  box.append(code);
}

function onStep(msg) {
  outputs.push(msg.outputs);
  updateBars(msg.outputs);
  $("sentence").textContent = msg.sentence;
  $("step").textContent = `step ${msg.steps}/${current ? current.steps_allowed : "?"}`;
  $("measures").textContent = (msg.stage ? `stage ${msg.stage} · ` : "")
    + `hand to goal ${(100 * msg.distance).toFixed(1)} cm · target moved `
    + `${(100 * msg.target_displacement).toFixed(1)} cm${msg.touch ? " · touching" : ""}`;
  drawHistory();
}

function onEnd(msg) {
  const cls = msg.verdict.toLowerCase();
  setBanner(msg.verdict, cls, msg.reason);
  if (logItem) {
    const v = logItem.querySelector("span");
    v.className = "v-" + msg.verdict;
    v.textContent = msg.verdict;
    logItem.querySelector(".small").textContent = msg.reason;
  }
  $("result").textContent = JSON.stringify(msg.result, null, 1);
  current = null;
  setButtons();
}

function onChain(chain) {
  $("chainlist").textContent = chain.length ? "then: " + chain.join(" → ") : "";
}

function setBanner(verdict, cls, reason) {
  $("verdict").textContent = verdict;
  $("reason").textContent = reason || "";
  $("banner").className = "banner " + cls;
}

// ------------------------------------------------------------------ namer bars and history
const LOW = -0.5, HIGH = 1.5;
const pos = (v) => 100 * (Math.min(HIGH, Math.max(LOW, v)) - LOW) / (HIGH - LOW);

function buildBars(units) {
  const box = $("bars");
  box.innerHTML = "";
  units.forEach((u, k) => {
    if (k === info.verbs.length) box.append(Object.assign(document.createElement("div"), { className: "sep" }));
    const name = Object.assign(document.createElement("div"), { className: "name", textContent: u });
    const track = Object.assign(document.createElement("div"), { className: "track" });
    track.innerHTML = `<div class="zero" style="left:${pos(0)}%"></div><div class="one" style="left:${pos(1)}%"></div>`
      + `<div class="bar" style="left:${pos(0)}%;width:0"></div>`;
    const val = Object.assign(document.createElement("div"), { className: "val mono", textContent: "" });
    name.dataset.unit = track.dataset.unit = val.dataset.unit = u;
    box.append(name, track, val);
  });
}

function updateBars(y) {
  const nv = info.verbs.length;
  const argmax = (a, b) => { let k = a; for (let i = a; i < b; i++) if (y[i] > y[k]) k = i; return k; };
  const wins = new Set([argmax(0, nv), argmax(nv, y.length)]);
  const names = $("bars").querySelectorAll(".name");
  const bars = $("bars").querySelectorAll(".bar");
  const vals = $("bars").querySelectorAll(".val");
  y.forEach((v, k) => {
    const a = pos(Math.min(0, v)), b = pos(Math.max(0, v));
    bars[k].style.left = a + "%";
    bars[k].style.width = (b - a) + "%";
    bars[k].classList.toggle("win", wins.has(k));
    names[k].classList.toggle("win", wins.has(k));
    vals[k].textContent = (v >= 0 ? "+" : "") + v.toFixed(2);
  });
}

function drawHistory() {
  const c = $("history"), g = c.getContext("2d");
  const W = c.width, H = c.height, left = 26, right = 6, top = 6, bottom = 16;
  g.clearRect(0, 0, W, H);
  g.font = "10px sans-serif";
  const n = Math.max(outputs.length, info ? info.episode_steps : 60);
  const X = (t) => left + (W - left - right) * t / Math.max(1, n);
  const Y = (v) => top + (H - top - bottom) * (1 - (Math.min(HIGH, Math.max(LOW, v)) - LOW) / (HIGH - LOW));
  g.strokeStyle = "#ddd"; g.fillStyle = "#888";
  for (const v of [0, 1]) {
    g.beginPath(); g.moveTo(left, Y(v)); g.lineTo(W - right, Y(v)); g.stroke();
    g.fillText(String(v), 4, Y(v) + 3);
  }
  g.fillText("namer outputs over the steps", left + 4, H - 4);
  g.setLineDash([3, 3]); g.strokeStyle = "#aaa";
  for (const m of marks) {
    g.beginPath(); g.moveTo(X(m.step), top); g.lineTo(X(m.step), H - bottom); g.stroke();
  }
  g.setLineDash([]);
  if (!info || outputs.length === 0) return;
  info.units.forEach((u, k) => {
    g.strokeStyle = UNIT_COLOURS[k % UNIT_COLOURS.length];
    g.lineWidth = 1.3;
    g.beginPath();
    outputs.forEach((y, t) => { const x = X(t + 1), yy = Y(y[k]); if (t === 0) g.moveTo(x, yy); else g.lineTo(x, yy); });
    g.stroke();
  });
  const last = outputs[outputs.length - 1];
  info.units.forEach((u, k) => {
    if (k === argmaxGroup(last, k)) { g.fillStyle = UNIT_COLOURS[k]; g.fillText(u, Math.min(X(outputs.length) + 2, W - 40), Y(last[k]) - 2); }
  });
}

function argmaxGroup(y, k) {
  const nv = info.verbs.length;
  const [a, b] = k < nv ? [0, nv] : [nv, y.length];
  let best = a;
  for (let i = a; i < b; i++) if (y[i] > y[best]) best = i;
  return best;
}

// ------------------------------------------------------------------ localizer slots
function buildSlots(objects, cmd) {
  const box = $("slots");
  box.innerHTML = "";
  (info ? info.slots : ["left", "middle", "right"]).forEach((where, k) => {
    const obj = objects ? objects[k] : "";
    const colour = obj.split(" ")[0];
    const div = document.createElement("div");
    div.className = "slot" + (cmd && cmd.attended_slot === where ? " attended" : "");
    div.dataset.slot = where;
    const out = cmd ? cmd.localizer_output[k] : null;
    div.innerHTML = `<div class="where"></div><div class="what"><span class="dot"></span><span class="obj"></span></div>`
      + `<div class="lbar"><div style="width:${out === null ? 0 : Math.max(0, Math.min(1, out)) * 100}%"></div></div>`
      + `<div class="lval"></div>`;
    div.querySelector(".where").textContent = where;
    div.querySelector(".dot").style.background = COLOURS[colour] || "#999";
    div.querySelector(".obj").textContent = obj;
    if (cmd) {
      div.querySelector(".lval").textContent = `localizer ${out.toFixed(2)}`;
      if (cmd.target_slot === where) {
        const tag = Object.assign(document.createElement("span"), { className: "tag", textContent: "✓ named" });
        div.querySelector(".what").append(tag);
      }
    }
    box.append(div);
  });
}

// ------------------------------------------------------------------ the command box
function normalized() {
  return $("command").value.trim().toLowerCase().split(/\s+/).join(" ");
}

function validate() {
  const text = normalized();
  const ok = commands.has(text);
  $("command").classList.toggle("invalid", text.length > 0 && !ok);
  setButtons();
  return ok;
}

function setButtons() {
  const open = ws && ws.readyState === WebSocket.OPEN;
  const ok = commands.has(normalized());
  $("go").disabled = !(open && ok);
  $("change").disabled = !(open && ok);
  $("chain").disabled = !(open && ok);
  $("stop").disabled = !open;
}

function matches(text) {
  const q = text.trim().toLowerCase().replace(/\s+/g, " ");
  if (!q) return [...commands];
  const words = q.split(" ");
  return [...commands].filter((c) => {
    if (c.startsWith(q)) return true;
    const [verb, word] = c.split(" ");
    if (words.length === 1) return word.startsWith(words[0]);  // "red" finds "point red", "touch red", ...
    return verb.startsWith(words[0]) && word.startsWith(words[1]);
  });
}

function showSuggestions() {
  const list = $("suggest");
  const found = matches($("command").value);
  list.innerHTML = "";
  suggestIndex = -1;
  if (found.length === 0 || (found.length === 1 && found[0] === normalized())) { list.hidden = true; return; }
  for (const c of found) {
    const li = Object.assign(document.createElement("li"), { textContent: c, role: "option" });
    li.addEventListener("mousedown", (ev) => { ev.preventDefault(); pick(c); });
    list.append(li);
  }
  list.hidden = false;
}

function pick(c) {
  $("command").value = c;
  $("suggest").hidden = true;
  validate();
}

function moveSuggestion(delta) {
  const items = $("suggest").querySelectorAll("li");
  if ($("suggest").hidden || items.length === 0) return false;
  suggestIndex = (suggestIndex + delta + items.length) % items.length;
  items.forEach((li, k) => li.classList.toggle("active", k === suggestIndex));
  items[suggestIndex].scrollIntoView({ block: "nearest" });
  return true;
}

function commandMessage(type) {
  return { type, command: normalized(), scene: $("scene").value, seed: $("seed").value.trim() || null };
}

function wire() {
  const box = $("command");
  box.addEventListener("input", () => { validate(); showSuggestions(); });
  box.addEventListener("focus", showSuggestions);
  box.addEventListener("blur", () => { $("suggest").hidden = true; });
  box.addEventListener("keydown", (ev) => {
    if (ev.key === "ArrowDown") { if (moveSuggestion(1)) ev.preventDefault(); }
    else if (ev.key === "ArrowUp") { if (moveSuggestion(-1)) ev.preventDefault(); }
    else if (ev.key === "Escape") { $("suggest").hidden = true; }
    else if (ev.key === "Enter") {
      ev.preventDefault();
      const items = $("suggest").querySelectorAll("li");
      if (!$("suggest").hidden && suggestIndex >= 0) pick(items[suggestIndex].textContent);
      else if (validate()) send(commandMessage(current ? "change" : "go"));
    }
  });
  $("go").addEventListener("click", () => { if (validate()) send(commandMessage("go")); });
  $("change").addEventListener("click", () => { if (validate()) send(commandMessage("change")); });
  $("chain").addEventListener("click", () => { if (validate()) send(commandMessage("chain")); });
  $("stop").addEventListener("click", () => send({ type: "stop" }));
  $("scene").addEventListener("change", () => send({ type: "preview", scene: $("scene").value, seed: $("seed").value.trim() || null }));
  $("camera").addEventListener("change", () => send({ type: "settings", camera: $("camera").value }));
  $("speed").addEventListener("change", () => send({ type: "settings", speed: Number($("speed").value) }));
  setButtons();
}

wire();
connect();
