// vguide trainer page. No build step, no dependencies: the server embeds this file.
// Protocol: docs/serve.md. Units on the wire are SI (m, m/s, N); the page shows mm.
'use strict';

const $ = (id) => document.getElementById(id);
const COLOURS = ['#0b6bcb', '#e0457b', '#2f9e44', '#f08c00', '#7048e8', '#1098ad', '#5c940d', '#c2255c'];

const state = {
  scene: null, you: null, controller: null, last: null,
  trialSamples: [], prevSamples: [], results: [], preview: null,
  pending: new Map(), nextId: 1, lastPointerSent: 0, inTrial: false,
};
let ws = null;

// ---- socket --------------------------------------------------------------------------

function connect() {
  ws = new WebSocket(`ws://${location.host}/ws${location.search}`);
  ws.onopen = () => { $('conn').textContent = 'connected'; };
  ws.onclose = (ev) => {
    $('conn').textContent = `disconnected${ev.reason ? ': ' + ev.reason : ''} (force is off). Reload to reconnect.`;
  };
  ws.onmessage = (ev) => handle(JSON.parse(ev.data));
}

function send(cmd, fields = {}) {
  if (!ws || ws.readyState !== WebSocket.OPEN) return Promise.resolve({ error: 'not connected' });
  const id = state.nextId++;
  ws.send(JSON.stringify({ cmd, id, ...fields }));
  return new Promise((resolve) => state.pending.set(id, resolve));
}

function settle(m, error) {
  const resolve = state.pending.get(m.id);
  if (resolve) { state.pending.delete(m.id); resolve(error ? { error } : m); }
}

function handle(m) {
  switch (m.type) {
    case 'welcome': state.you = m.you; state.controller = m.controller; setScene(m.scene); break;
    case 'scene': setScene(m); break;
    case 'state': onState(m); break;
    case 'reply': settle(m, null); break;
    case 'error': settle(m, m.message); say(m.message, true); break;
    case 'trial_result': onResult(m); break;
    case 'trial_aborted': endTrialTrace(); $('trial-state').textContent = 'aborted'; break;
    default: break;
  }
}

function say(text, isError = false) {
  const el = $('message');
  el.textContent = text;
  el.className = isError ? 'error' : '';
}

async function command(cmd, fields = {}) {
  const r = await send(cmd, fields);
  if (r.error) say(r.error, true);
  return r;
}

// ---- scene and views -----------------------------------------------------------------

function setScene(scene) {
  if (!scene || !scene.points) return;
  state.scene = scene;
  $('device').textContent = `${scene.device}: ${scene.model}`;
  $('rate').textContent = `${scene.rate_hz} Hz`;
  $('mouse-notice').hidden = !scene.pointer;
  $('profile').textContent = `target profile: ${scene.profile}; path ${(scene.length * 1e3).toFixed(0)} mm, ${scene.closed ? 'closed' : 'open'}; log ${scene.log}`;
  const f = scene.fixture;
  $('fixture').value = f.kind;
  $('speed-guidance').checked = f.speed_guidance;
  for (const k of ['k_tau', 'k_sv', 'k_pf', 'k_c', 'stiffness']) $(k).value = f[k];
  const [lo, hi] = speedRange(scene);
  $('speed-lo').textContent = (lo * 1e3).toFixed(0);
  $('speed-hi').textContent = (hi * 1e3).toFixed(0);
  buildConditions(scene.conditions || []);
  views.top.fit(); views.side.fit();
}

// The colour scale's ends: the 2nd and 98th percentiles of the target speed, so the ramp
// to zero at an open path's end does not wash out the rest.
function speedRange(scene) {
  const v = [...scene.v_d].sort((a, b) => a - b);
  return [v[Math.floor(v.length * 0.02)], v[Math.floor(v.length * 0.98)]];
}

function speedColour(v, lo, hi) {
  const u = hi > lo ? Math.min(1, Math.max(0, (v - lo) / (hi - lo))) : 0.5;
  return `hsl(${240 - 240 * u}, 80%, 42%)`;
}

function niceLength(mm) {
  for (const n of [1, 2, 5, 10, 20, 50, 100, 200, 500]) if (n >= mm) return n;
  return 1000;
}

// A view of two device axes with equal aspect.
class View {
  constructor(canvas, a, b) {
    this.canvas = canvas; this.a = a; this.b = b;
    this.scale = 1; this.cx = 0; this.cy = 0; this.mx = 0; this.my = 0;
  }
  fit() {
    const pts = state.scene.points;
    const xs = pts.map((p) => p[this.a]), ys = pts.map((p) => p[this.b]);
    const [x0, x1, y0, y1] = [Math.min(...xs), Math.max(...xs), Math.min(...ys), Math.max(...ys)];
    const span = Math.max(x1 - x0, y1 - y0, 0.02);
    const w = this.canvas.width, h = this.canvas.height;
    this.scale = Math.min(w / (Math.max(x1 - x0, 0.01) + span * 0.5), h / (Math.max(y1 - y0, 0.01) + span * 0.5));
    this.mx = (x0 + x1) / 2; this.my = (y0 + y1) / 2;
    this.cx = w / 2; this.cy = h / 2;
  }
  toPx(p) { return [this.cx + (p[this.a] - this.mx) * this.scale, this.cy - (p[this.b] - this.my) * this.scale]; }
  toWorld(px, py) { return [this.mx + (px - this.cx) / this.scale, this.my - (py - this.cy) / this.scale]; }
  draw(m) {
    const g = this.canvas.getContext('2d');
    const s = state.scene;
    g.clearRect(0, 0, this.canvas.width, this.canvas.height);
    if (!s) return;
    const [lo, hi] = speedRange(s);
    g.lineWidth = 4; g.lineCap = 'round';
    for (let i = 1; i < s.points.length; i++) {
      const [x0, y0] = this.toPx(s.points[i - 1]), [x1, y1] = this.toPx(s.points[i]);
      g.strokeStyle = speedColour(s.v_d[i], lo, hi);
      g.beginPath(); g.moveTo(x0, y0); g.lineTo(x1, y1); g.stroke();
    }
    const [sx, sy] = this.toPx(s.points[0]);
    g.fillStyle = '#111'; g.beginPath(); g.arc(sx, sy, 5, 0, 7); g.fill();
    if (!s.closed) { const [ex, ey] = this.toPx(s.points[s.points.length - 1]); g.fillRect(ex - 5, ey - 5, 10, 10); }
    if (state.preview) this.drawPreview(g);
    this.drawScaleBar(g);
    if (m) this.drawState(g, m);
  }
  drawPreview(g) {
    g.save(); g.setLineDash([5, 4]); g.strokeStyle = '#f08c00'; g.lineWidth = 2; g.beginPath();
    state.preview.points.forEach((p, i) => { const [x, y] = this.toPx(p); if (i) g.lineTo(x, y); else g.moveTo(x, y); });
    g.stroke(); g.restore();
  }
  drawScaleBar(g) {
    const mm = niceLength(this.canvas.width / 5 / this.scale * 1e3);
    const px = mm * 1e-3 * this.scale, y = this.canvas.height - 14;
    g.strokeStyle = '#333'; g.lineWidth = 2; g.beginPath();
    g.moveTo(12, y); g.lineTo(12 + px, y); g.moveTo(12, y - 4); g.lineTo(12, y + 4); g.moveTo(12 + px, y - 4); g.lineTo(12 + px, y + 4); g.stroke();
    g.fillStyle = '#333'; g.font = '12px system-ui'; g.fillText(`${mm} mm`, 18 + px, y + 4);
  }
  drawState(g, m) {
    const xm = [m.xm_x, m.xm_y, m.xm_z], xp = [m.xp_x, m.xp_y, m.xp_z];
    const [mx, my] = this.toPx(xm), [px, py] = this.toPx(xp);
    const near = pathPointAt(m.s);
    if (near) {
      const [nx, ny] = this.toPx(near);
      g.strokeStyle = '#2f9e44'; g.lineWidth = 2; g.beginPath(); g.moveTo(mx, my); g.lineTo(nx, ny); g.stroke();
    }
    g.strokeStyle = '#e0457b'; g.lineWidth = 2; g.fillStyle = '#fff';
    g.beginPath(); g.arc(px, py, 6, 0, 7); g.fill(); g.stroke();
    g.fillStyle = '#111'; g.beginPath(); g.arc(mx, my, 4, 0, 7); g.fill();
    this.drawSlave(g, m);
  }
  // A configured slave beside the master: a square at the slave, a ring at its set-point
  // (in the slave's own frame, so a scaled slave stays near where it started).
  drawSlave(g, m) {
    const has = Number.isFinite(m.xs_x);
    $('slave-legend').hidden = !has;
    if (!has) return;
    const [sx, sy] = this.toPx([m.xs_x, m.xs_y, m.xs_z]);
    const [dx, dy] = this.toPx([m.xsd_x, m.xsd_y, m.xsd_z]);
    g.strokeStyle = '#7048e8'; g.lineWidth = 1.5; g.beginPath(); g.arc(dx, dy, 7, 0, 7); g.stroke();
    g.fillStyle = '#7048e8'; g.fillRect(sx - 4, sy - 4, 8, 8);
  }
}

function pathPointAt(s) {
  const sc = state.scene;
  if (!sc || !Number.isFinite(s)) return null;
  const i = Math.min(sc.s.length - 1, Math.max(0, Math.round(s / sc.length * (sc.s.length - 1))));
  return sc.points[i];
}

const views = { top: new View($('top'), 0, 1), side: new View($('side'), 0, 2) };

// ---- Fig. 4 and the learning curve ----------------------------------------------------

function axes(g, w, h, x1, y1, xl, yl) {
  g.strokeStyle = '#999'; g.lineWidth = 1; g.beginPath();
  g.moveTo(40, 8); g.lineTo(40, h - 24); g.lineTo(w - 8, h - 24); g.stroke();
  g.fillStyle = '#555'; g.font = '11px system-ui';
  g.fillText(xl, w - 90, h - 6); g.fillText(yl, 44, 16);
  g.fillText('0', 30, h - 24); g.fillText(y1.toFixed(0), 4, 14); g.fillText(x1.toFixed(0), w - 30, h - 28);
}

function drawFig4() {
  const c = $('fig4'), g = c.getContext('2d'), s = state.scene;
  g.clearRect(0, 0, c.width, c.height);
  if (!s) return;
  const w = c.width, h = c.height;
  const x1 = s.length * 1e3, y1 = Math.max(...s.v_d) * 1e3 * 1.8;
  axes(g, w, h, x1, y1, 's (mm)', 'speed (mm/s)');
  const X = (sm) => 40 + (sm * 1e3) / x1 * (w - 48), Y = (v) => h - 24 - (v * 1e3) / y1 * (h - 32);
  const line = (pts, colour, width) => {
    g.strokeStyle = colour; g.lineWidth = width; g.beginPath();
    pts.forEach(([a, b], i) => { if (i) g.lineTo(X(a), Y(Math.min(b, y1 / 1e3))); else g.moveTo(X(a), Y(b)); });
    g.stroke();
  };
  line(state.prevSamples, '#bbb', 1.5);
  line(s.s.map((x, i) => [x, s.v_d[i]]), '#0b6bcb', 2);
  line(state.trialSamples, '#e0457b', 1.5);
}

function curvePoints() {
  const byCondition = new Map();
  state.results.forEach((r, i) => {
    if (!byCondition.has(r.condition)) byCondition.set(r.condition, []);
    byCondition.get(r.condition).push({ index: i + 1, trial: r.trial, err: r.err });
  });
  return byCondition;
}

function drawCurve() {
  const c = $('curve'), g = c.getContext('2d');
  g.clearRect(0, 0, c.width, c.height);
  const w = c.width, h = c.height, n = Math.max(state.results.length, 1);
  const y1 = Math.max(1, ...state.results.map((r) => r.err * 1e6)) * 1.2;
  axes(g, w, h, n, y1, 'trial', 'Err (mm²/s)');
  const X = (i) => 40 + (i - 0.5) / n * (w - 48), Y = (e) => h - 24 - (e * 1e6) / y1 * (h - 32);
  let k = 0;
  for (const [condition, pts] of curvePoints()) {
    const colour = COLOURS[k % COLOURS.length];
    g.strokeStyle = colour; g.fillStyle = colour; g.lineWidth = 1.5; g.beginPath();
    pts.forEach((p, i) => { if (i) g.lineTo(X(p.index), Y(p.err)); else g.moveTo(X(p.index), Y(p.err)); });
    g.stroke();
    for (const p of pts) { g.beginPath(); g.arc(X(p.index), Y(p.err), 3.5, 0, 7); g.fill(); }
    g.fillText(condition, w - 100, 16 + 13 * k);
    k++;
  }
}

// ---- state, trials, results -----------------------------------------------------------

function onState(m) {
  state.last = m;
  state.controller = m.controller;
  const you = state.controller === state.you;
  $('control').textContent = state.controller == null ? 'nobody in control (any command takes it)'
    : you ? 'you are in control' : 'another tab is in control: watching';
  $('take-control').hidden = state.controller != null;
  const faulted = m.fault === 1;
  $('fault').hidden = !faulted; $('reset-fault').hidden = !faulted;
  if (faulted) $('fault').textContent = `fault: ${m.fault_reason || 'latched'} (force is zero)`;
  if (m.trial) {
    if (!state.inTrial) { state.inTrial = true; state.trialSamples = []; }
    state.trialSamples.push([m.s, m.speed]);
    $('trial-state').textContent = `${m.trial.condition}, trial ${m.trial.trial}: ${(m.trial.progress * 1e3).toFixed(0)} of ${(state.scene.length * 1e3).toFixed(0)} mm`;
  } else if (state.inTrial) {
    endTrialTrace();
  }
  $('record-state').textContent = m.recording ? 'recording…' : $('record-state').textContent.replace('recording…', '');
}

function endTrialTrace() {
  state.inTrial = false;
  if (state.trialSamples.length) state.prevSamples = state.trialSamples;
  state.trialSamples = [];
}

function onResult(m) {
  const r = m.row;
  endTrialTrace();
  state.results.push(r);
  $('err-value').textContent = (r.err * 1e6).toFixed(1);
  $('rms-value').textContent = (r.rms_speed_err * 1e3).toFixed(1);
  $('dev-value').textContent = `${(r.mean_path_dev * 1e3).toFixed(1)} / ${(r.max_path_dev * 1e3).toFixed(1)}`;
  $('trial-state').textContent = `${r.condition}, trial ${r.trial}: done${r.completed ? '' : ' (not completed)'}`;
  if (m.study_done) $('study-state').textContent = `Study complete. Results: ${m.results}`;
  else if (m.results) $('study-state').textContent = `Trial saved to ${m.results}. Press Start trial for the next one.`;
}

function buildConditions(names) {
  const box = $('conditions');
  if (box.childElementCount) return;
  const on = new Set(['freehand', 'passive', 'passive+sg']);
  for (const name of names) {
    const label = document.createElement('label');
    const input = document.createElement('input');
    input.type = 'checkbox'; input.value = name; input.checked = on.has(name);
    label.append(input, ` ${name}`);
    box.append(label);
  }
}

// ---- the mouse as the hand ------------------------------------------------------------

function pointerTarget(view, ev) {
  const rect = view.canvas.getBoundingClientRect();
  const px = (ev.clientX - rect.left) * (view.canvas.width / rect.width);
  const py = (ev.clientY - rect.top) * (view.canvas.height / rect.height);
  const [u, v] = view.toWorld(px, py);
  const m = state.last;
  const p = m ? [m.xm_x, m.xm_y, m.xm_z] : [0, 0, 0];
  p[view.a] = u; p[view.b] = v;
  return p;
}

function attachPointer(view) {
  const c = view.canvas;
  let down = false;
  const push = (ev, force) => {
    if (!state.scene || !state.scene.pointer) return;
    const now = performance.now();
    if (!force && now - state.lastPointerSent < 15) return;
    state.lastPointerSent = now;
    const [x, y, z] = pointerTarget(view, ev);
    send('pointer', { x, y, z });
  };
  c.addEventListener('pointerdown', (ev) => { down = true; c.setPointerCapture(ev.pointerId); push(ev, true); });
  c.addEventListener('pointermove', (ev) => { if (down) push(ev, false); });
  const up = (ev) => { if (down) { down = false; push(ev, true); send('pointer_release'); } };
  c.addEventListener('pointerup', up);
  c.addEventListener('pointercancel', up);
}

// ---- controls ---------------------------------------------------------------------------

function wire() {
  $('take-control').onclick = () => command('take_control');
  $('reset-fault').onclick = () => command('reset_fault');
  $('fixture').onchange = (e) => command('set_fixture', { kind: e.target.value });
  $('speed-guidance').onchange = (e) => command('set_speed_guidance', { on: e.target.checked });
  $('apply-gains').onclick = () => {
    const g = {};
    for (const k of ['k_tau', 'k_sv', 'k_pf', 'k_c', 'stiffness']) { const v = parseFloat($(k).value); if (Number.isFinite(v)) g[k] = v; }
    command('set_gains', g).then((r) => { if (!r.error) say('gains applied (blended)'); });
  };
  $('pause').onclick = () => command('pause');
  $('resume').onclick = () => command('resume');
  $('set-speed').onclick = () => command('set_speed', { value: parseFloat($('speed').value) / 1e3 });
  $('place-here').onclick = () => command('place_here').then((r) => { if (!r.error) say('path placed at the stylus'); });
  $('guide-file').onchange = (e) => {
    const file = e.target.files[0];
    if (!file) return;
    const reader = new FileReader();
    reader.onload = () => {
      const name = file.name.replace(/\.json$/i, '').replace(/[^A-Za-z0-9_-]/g, '_').slice(0, 60) || 'guide';
      command('load_guide', { name, json: reader.result }).then((r) => { if (!r.error) say(`guide saved to ${r.saved}; training on it`); });
    };
    reader.readAsText(file);
  };
  $('start-trial').onclick = () => command('trial_start').then((r) => { if (!r.error) { $('trial-state').textContent = `${r.condition}, trial ${r.trial}: go`; } });
  $('abort-trial').onclick = () => command('trial_abort');
  $('start-study').onclick = () => {
    const conditions = [...$('conditions').querySelectorAll('input:checked')].map((i) => i.value);
    command('study_start', {
      subject: $('subject').value.trim(), conditions,
      trials_per_condition: parseInt($('trials').value, 10), order: $('order').value,
    }).then((r) => {
      if (r.error) return;
      state.results = [];
      $('study-state').textContent = `Study of ${r.plan.length} trials: ${r.plan.map((p) => p.condition).filter((c, i, a) => a.indexOf(c) === i).join(' → ')}. Logs in ${r.dir}.`;
    });
  };
  $('record-start').onclick = () => command('record_start').then((r) => { if (!r.error) $('record-state').textContent = 'recording…'; });
  $('record-stop').onclick = () => command('record_stop').then((r) => {
    if (r.error) return;
    state.preview = r.preview;
    $('record-save').disabled = false; $('record-discard').disabled = false;
    $('record-state').textContent = `guide made: ${(r.preview.length * 1e3).toFixed(0)} mm over ${r.preview.duration.toFixed(1)} s, ${r.preview.pauses} pauses (dashed); CSV ${r.csv}`;
  });
  $('record-save').onclick = () => command('record_save', { name: $('record-name').value.trim() }).then((r) => {
    if (r.error) return;
    state.preview = null;
    $('record-save').disabled = true; $('record-discard').disabled = true;
    $('record-state').textContent = `saved to ${r.saved}; training on it`;
  });
  $('record-discard').onclick = () => command('record_discard').then(() => {
    state.preview = null; $('record-save').disabled = true; $('record-discard').disabled = true;
    $('record-state').textContent = 'discarded';
  });
  attachPointer(views.top);
  attachPointer(views.side);
}

function frame() {
  views.top.draw(state.last);
  views.side.draw(state.last);
  drawFig4();
  drawCurve();
  requestAnimationFrame(frame);
}

// For tests and scripts: what the page shows, as data.
window.vguide = {
  pathScreenPoints(view = 'top', count = 60) {
    const v = views[view], s = state.scene, rect = v.canvas.getBoundingClientRect();
    const k = rect.width / v.canvas.width;
    const out = [];
    for (let i = 0; i < count; i++) {
      const p = s.points[Math.round(i / (count - 1) * (s.points.length - 1))];
      const [x, y] = v.toPx(p);
      out.push([rect.left + x * k, rect.top + y * k]);
    }
    return out;
  },
  curve() { return [...curvePoints()].map(([condition, pts]) => ({ condition, pts })); },
  results() { return state.results; },
  last() { return state.last; },
  scene() { return state.scene; },
};

wire();
connect();
requestAnimationFrame(frame);
