// benchsuite teleop: the page. Draws the state, sends the person's command.
"use strict";
(function () {
  const token = new URLSearchParams(location.search).get("token");
  const wsUrl = "ws://" + location.host + "/ws" + (token ? "?token=" + encodeURIComponent(token) : "");
  const held = new Set();
  const state = { gripper: -1, gamepadGrip: false, last: null };
  const teleop = { ws: null, states: 0, state: null, frames: 0 };
  const frameTimes = [];  // when the frames of the last FPS_WINDOW_MS came
  window.teleop = teleop;

  function connect() {
    const ws = new WebSocket(wsUrl);
    ws.binaryType = "blob";
    teleop.ws = ws;
    ws.onmessage = (event) => {
      if (event.data instanceof Blob) { frame(event.data); return; }
      try { const s = JSON.parse(event.data); teleop.state = s; teleop.states += 1; draw(s); }
      catch (e) { console.error(e); }
    };
    ws.onclose = () => { teleop.ws = null; show("who", "disconnected", "waiting"); setTimeout(connect, 1000); };
  }

  // --camera: each binary message is a JPEG of the scene.
  const FPS_WINDOW_MS = 2000;
  function frame(blob) {
    const img = document.getElementById("camera"), old = img.src;
    img.src = URL.createObjectURL(blob);
    if (old) URL.revokeObjectURL(old);
    document.getElementById("camera_view").hidden = false;
    teleop.frames += 1;
    frameTimes.push(performance.now());
  }
  setInterval(() => {
    const since = performance.now() - FPS_WINDOW_MS;
    while (frameTimes.length && frameTimes[0] < since) frameTimes.shift();
    if (teleop.frames) show("camera_fps", (frameTimes.length * 1000 / FPS_WINDOW_MS).toFixed(1));
  }, 500);

  function command() {
    const pad = gamepad();
    const axis = (plus, minus) => (held.has(plus) ? 1 : 0) - (held.has(minus) ? 1 : 0);
    let action = [axis("KeyD", "KeyA"), axis("KeyW", "KeyS"), axis("KeyR", "KeyF"), state.gripper];
    let takeover = held.has("Space");
    if (pad && pad.takeover) { takeover = true; action = pad.action; }
    return { type: "command", takeover: takeover, action: action };
  }

  function gamepad() {
    const pads = navigator.getGamepads ? navigator.getGamepads() : [];
    const pad = Array.from(pads || []).find((p) => p);
    if (!pad) return null;
    const grip = pad.buttons[1] && pad.buttons[1].pressed;
    if (grip && !state.gamepadGrip) state.gripper = -state.gripper;
    state.gamepadGrip = grip;
    const clip = (v) => Math.max(-1, Math.min(1, Math.abs(v) < 0.15 ? 0 : v));
    return {
      takeover: !!(pad.buttons[0] && pad.buttons[0].pressed),
      action: [clip(pad.axes[0] || 0), clip(-(pad.axes[1] || 0)), clip(-(pad.axes[3] || 0)), state.gripper],
    };
  }

  function send(force) {
    const ws = teleop.ws;
    if (!ws || ws.readyState !== WebSocket.OPEN) return;
    const text = JSON.stringify(command());
    if (force || text !== state.last) { ws.send(text); state.last = text; }
  }

  const KEYS = ["Space", "KeyW", "KeyA", "KeyS", "KeyD", "KeyR", "KeyF"];
  addEventListener("keydown", (e) => {
    if (KEYS.includes(e.code)) { held.add(e.code); e.preventDefault(); }
    if (e.code === "KeyG" && !e.repeat) { state.gripper = -state.gripper; }
    send(false);
  });
  addEventListener("keyup", (e) => { held.delete(e.code); send(false); });
  addEventListener("blur", () => { held.clear(); send(true); });
  setInterval(() => send(false), 20);
  setInterval(() => send(true), 250);
  document.getElementById("pause").onclick = () => teleop.ws && teleop.ws.send('{"type": "pause"}');
  document.getElementById("resume").onclick = () => teleop.ws && teleop.ws.send('{"type": "resume"}');

  function show(id, text, cls) {
    const el = document.getElementById(id);
    el.textContent = text;
    if (cls !== undefined) el.className = cls;
  }

  // Meta-World's reach/push/pick-place state: hand xyz 0:3, gripper 3, object xyz 4:7, goal -3:.
  const BOX = { x: [-0.5, 0.5], y: [0.3, 1.0], z: [0.0, 0.4] };
  function view(id, a, b, s) {
    const canvas = document.getElementById(id), g = canvas.getContext("2d");
    const W = canvas.width, H = canvas.height;
    const px = (v, r) => ((v - r[0]) / (r[1] - r[0])) * (W - 20) + 10;
    const py = (v, r) => H - 10 - ((v - r[0]) / (r[1] - r[0])) * (H - 20);
    g.clearRect(0, 0, W, H);
    g.strokeStyle = "#ddd"; g.strokeRect(10, 10, W - 20, H - 20);
    const o = s.obs, n = o.length;
    const point = (v, color, r, label) => {
      g.fillStyle = color; g.beginPath();
      g.arc(px(v[a], BOX[AX[a]]), py(v[b], BOX[AX[b]]), r, 0, 2 * Math.PI); g.fill();
      g.fillText(label, px(v[a], BOX[AX[a]]) + r + 2, py(v[b], BOX[AX[b]]) - r);
    };
    const hand = o.slice(0, 3), obj = o.slice(4, 7), goal = o.slice(n - 3);
    point(goal, "#16a34a", 7, "goal");
    point(obj, "#9333ea", 6, "object");
    point(hand, s.takeover ? "#d97706" : "#2563eb", 8, "hand");
    const arrow = (act, color) => {
      if (!act) return;
      const x0 = px(hand[a], BOX[AX[a]]), y0 = py(hand[b], BOX[AX[b]]);
      g.strokeStyle = color; g.lineWidth = 2; g.beginPath(); g.moveTo(x0, y0);
      g.lineTo(x0 + act[a] * 30, y0 - act[b] * 30); g.stroke(); g.lineWidth = 1;
    };
    arrow(s.proposal, "#2563eb");
    arrow(s.executed_action, "#d97706");
  }
  const AX = ["x", "y", "z"];

  function draw(s) {
    show("task", s.task || "-");
    let who = "agent in control", cls = "agent";
    if (s.over) { who = "run over"; cls = "waiting"; }
    else if (s.paused) { who = "paused"; cls = "waiting"; }
    else if (s.takeover) { who = "you are in control"; cls = "person"; }
    show("who", who, cls);
    show("steps_left", s.steps_left);
    show("env_steps", s.env_steps);
    show("takeovers", s.takeovers);
    show("intervention_rate", (100 * (s.intervention_rate || 0)).toFixed(1) + " %");
    show("episodes", s.episodes + " (" + s.successes + ")");
    show("eval_success", s.eval_success === null || s.eval_success === undefined ? "-" : s.eval_success.toFixed(2));
    show("agent_violation", s.agent_violation ? "off course" : "on course");
    show("gripper", state.gripper > 0 ? "closed" : "open");
    show("rejected", s.rejected);
    show("phase", s.camera_error ? s.phase + " (camera stopped: " + s.camera_error + ")" : s.phase);
    if (s.obs && s.obs.length >= 7) { view("top", 0, 1, s); view("side", 0, 2, s); }
  }
  connect();
})();
