// The live page of a flexarm-ilc experiment. It connects to the bridge that served it (same
// host and port, WebSocket subprotocol foxglove.websocket.v1), subscribes to the channels of
// the topics below, decodes their CDR payloads (cdr.js) and shows the trial k of K and its
// phase, max|e_k| per learning trial, and the current trial's r, θa, θ̂a and u (uPlot).
//
// URL parameters: plant=P (default 0), iterations=K, and the reference's S-curve
// (final_angle, rest_before, accel_time, duration) when the bridge's serverInfo metadata does
// not give them ("iterations", "reference.final_angle", ...; the defaults are
// deploy/config/paper.yaml's).
//
// What it shows is also in <body data-...> for tests: connected, connections (WebSockets
// opened so far), trial, attempt, phase,
// trialsDrawn (points in the max|e_k| plot), errors (JSON [{trial, encoder, estimate}]),
// samplesDrawn (samples of the current trial drawn), messages.
(function () {
  "use strict";

  const TOPICS = {
    control: "flexarm/trial_control",
    state: "flexarm/trial_state",
    plantTrial: "flexarm/plant_trial",
    estimateTrial: "flexarm/estimate_trial",
    ilcInput: "flexarm/ilc_input",
    sensor: "flexarm/sensor",
    command: "flexarm/command",
    estimate: "flexarm/arm_estimate",
  };
  const PAPER_REFERENCE = { final_angle: 1.5, rest_before: 0.5, accel_time: 2.0, duration: 6.0 };

  const params = new URLSearchParams(location.search);
  const plant = Number(params.get("plant") || 0);

  // ---- the reference r(t): the S-curve of common/reference/s_curve.cpp -------------------
  function sCurveAngle(s, t) {
    const a = s.final_angle / (s.accel_time * s.accel_time);
    const t1 = s.rest_before, t2 = t1 + s.accel_time, t3 = t2 + s.accel_time;
    if (t <= t1) return 0;
    if (t <= t2) return 0.5 * a * (t - t1) * (t - t1);
    if (t <= t3) { const tau = t3 - t; return s.final_angle - 0.5 * a * tau * tau; }
    return s.final_angle;
  }

  // ---- state ---------------------------------------------------------------------------
  const st = {
    connected: false,
    connections: 0,          // WebSockets opened so far
    serverName: "",
    iterations: params.has("iterations") ? Number(params.get("iterations")) : null,
    reference: Object.assign({}, PAPER_REFERENCE),
    referenceFrom: "paper.yaml defaults",
    sampleTime: null,        // from IlcInput.sample_time, else duration / N
    samples: null,           // N, from TrialControl
    control: null,           // the last TrialControl of the plant
    phase: null,             // the last TrialState phase of (trial, attempt)
    purposes: new Map(),     // "trial/attempt" -> TrialControl (purpose, iteration)
    done: false,
    errors: new Map(),       // learning trial -> {attempt, encoder, estimate}
    current: null,           // {trial, attempt, r, theta, thetaHat, u, drawn}
    messages: 0,
    perTopic: {},
  };
  for (const k of ["final_angle", "rest_before", "accel_time", "duration"]) {
    if (params.has(k)) { st.reference[k] = Number(params.get(k)); st.referenceFrom = "URL"; }
  }

  const key = (trial, attempt) => trial + "/" + attempt;
  const T = () => st.sampleTime || (st.samples ? st.reference.duration / st.samples : null);

  function maxAbsError(y, T) {
    // max over t = 1 .. N of |r(t) - y(t)| (common/ilc/trial_metrics.cpp)
    let m = 0;
    for (let t = 1; t < y.length; ++t) {
      const e = Math.abs(sCurveAngle(st.reference, t * T) - y[t]);
      if (!(e <= m)) m = e;  // NaN propagates
    }
    return m;
  }

  function currentFor(trial, attempt, n) {
    const c = st.current;
    if (c && c.trial === trial && c.attempt === attempt) {
      if (n > c.r.length) grow(c, n);
      return c;
    }
    if (c && (trial < c.trial || (trial === c.trial && attempt < c.attempt))) return null;  // old
    const size = n || (st.samples ? st.samples + 1 : 1);
    const fresh = { trial, attempt, r: [], theta: [], thetaHat: [], u: [], x: [] };
    grow(fresh, size);
    st.current = fresh;
    return fresh;
  }
  function grow(c, n) {
    const dt = T() || 1;
    for (let t = c.r.length; t < n; ++t) {
      c.x.push(t * dt);
      c.r.push(sCurveAngle(st.reference, t * dt));
      c.theta.push(null);
      c.thetaHat.push(null);
      c.u.push(null);
    }
  }

  // A learning trial's point, once its PlantTrial (and EstimateTrial) of one attempt are in;
  // a later attempt of the same trial replaces an earlier one.
  const records = new Map();  // "trial/attempt" -> {plant, estimate}
  function onRecord(kind, m) {
    const k = key(m.trial, m.attempt);
    const rec = records.get(k) || {};
    rec[kind] = m;
    records.set(k, rec);
    const ctl = st.purposes.get(k);
    if (m.trial < 0 || (ctl && ctl.purpose !== "TRIAL_LEARNING")) return;
    const dt = T();
    if (!dt) return;  // recomputeErrors() once N or T is known
    const have = st.errors.get(m.trial);
    if (have && have.attempt > m.attempt) return;
    const point = have && have.attempt === m.attempt ? have : { trial: m.trial, attempt: m.attempt };
    if (rec.plant && rec.plant.outcome === "TRIAL_COMPLETED")
      point.encoder = maxAbsError(rec.plant.theta_a_encoder, dt);
    if (rec.estimate) point.estimate = maxAbsError(rec.estimate.theta_a_hat, dt);
    if (point.encoder !== undefined || point.estimate !== undefined) st.errors.set(m.trial, point);
  }
  function recomputeErrors() {
    for (const rec of records.values()) {
      if (rec.plant) onRecord("plant", rec.plant);
      if (rec.estimate) onRecord("estimate", rec.estimate);
    }
  }

  // ---- messages by topic -----------------------------------------------------------------
  const handlers = {
    [TOPICS.control](m) {
      if (m.plant_id !== plant) return;
      st.purposes.set(key(m.trial, m.attempt), m);
      if (m.command === "EXPERIMENT_DONE") { st.done = true; return; }
      if (m.trial < 0) return;  // the identification trial
      if (st.control && (m.trial < st.control.trial ||
          (m.trial === st.control.trial && m.attempt < st.control.attempt))) return;
      if (!st.control || st.control.trial !== m.trial || st.control.attempt !== m.attempt)
        st.phase = null;
      st.control = m;
      if (m.samples > 0 && st.samples !== m.samples) {
        st.samples = m.samples;
        recomputeErrors();
      }
    },
    [TOPICS.state](m) {
      if (m.plant_id !== plant || !st.control) return;
      if (m.trial === st.control.trial && m.attempt === st.control.attempt) st.phase = m.phase;
    },
    [TOPICS.ilcInput](m) {
      if (m.plant_id === plant && m.sample_time > 0 && st.sampleTime !== m.sample_time) {
        st.sampleTime = m.sample_time;
        recomputeErrors();
      }
    },
    [TOPICS.plantTrial](m) {
      if (m.plant_id !== plant) return;
      onRecord("plant", m);
      const c = currentFor(m.trial, m.attempt, m.theta_a_encoder.length);
      if (!c) return;
      m.theta_a_encoder.forEach((v, t) => { c.theta[t] = v; });
      m.u.forEach((v, t) => { c.u[t] = v; });
    },
    [TOPICS.estimateTrial](m) {
      if (m.plant_id !== plant) return;
      onRecord("estimate", m);
      const c = currentFor(m.trial, m.attempt, m.theta_a_hat.length);
      if (!c) return;
      m.theta_a_hat.forEach((v, t) => { c.thetaHat[t] = v; });
    },
    [TOPICS.sensor](m) {
      if (m.plant_id !== plant || m.trial < 0) return;
      const c = currentFor(m.trial, m.attempt, m.index + 1);
      if (c) c.theta[m.index] = m.theta_a_encoder;
    },
    [TOPICS.estimate](m) {
      if (m.plant_id !== plant || m.trial < 0) return;
      const c = currentFor(m.trial, m.attempt, m.index + 1);
      if (c) c.thetaHat[m.index] = m.theta_a_hat;
    },
    [TOPICS.command](m) {
      if (m.plant_id !== plant || m.trial < 0) return;
      const c = currentFor(m.trial, m.attempt, m.index + 1);
      if (c) c.u[m.index] = m.u;
    },
  };

  // ---- the Foxglove WebSocket client -----------------------------------------------------
  let ws = null;
  let channels = new Map();       // channel id -> {topic, schemaName}
  let subscriptions = new Map();  // subscription id -> channel
  let nextSubscription = 1;

  function connect() {
    const url = (location.protocol === "https:" ? "wss://" : "ws://") + location.host + "/";
    ws = new WebSocket(url, ["foxglove.websocket.v1"]);
    ws.binaryType = "arraybuffer";
    channels = new Map();
    subscriptions = new Map();
    ws.onopen = () => { st.connected = true; st.connections++; schedule(); };
    ws.onclose = () => {
      st.connected = false;
      schedule();
      setTimeout(connect, 2000);
    };
    ws.onmessage = (ev) => {
      if (typeof ev.data === "string") onJson(JSON.parse(ev.data));
      else onBinary(new DataView(ev.data));
    };
  }

  function onJson(msg) {
    if (msg.op === "serverInfo") {
      st.serverName = msg.name || "";
      const md = msg.metadata || {};
      if (md.iterations !== undefined && !params.has("iterations")) st.iterations = Number(md.iterations);
      let fromServer = false;
      for (const k of Object.keys(PAPER_REFERENCE)) {
        const v = md["reference." + k];
        if (v !== undefined && !params.has(k)) { st.reference[k] = Number(v); fromServer = true; }
      }
      if (fromServer) st.referenceFrom = "the bridge";
      if (md.sample_time !== undefined && !st.sampleTime) st.sampleTime = Number(md.sample_time);
    } else if (msg.op === "advertise") {
      const wanted = new Set(Object.values(TOPICS));
      const subs = [];
      for (const ch of msg.channels) {
        channels.set(ch.id, { topic: ch.topic, schemaName: ch.schemaName });
        if (!wanted.has(ch.topic) || ch.encoding !== "cdr") continue;
        const id = nextSubscription++;
        subscriptions.set(id, channels.get(ch.id));
        subs.push({ id, channelId: ch.id });
      }
      if (subs.length) ws.send(JSON.stringify({ op: "subscribe", subscriptions: subs }));
    } else if (msg.op === "unadvertise") {
      for (const id of msg.channelIds) channels.delete(id);
      const gone = [];
      for (const [sid, ch] of subscriptions)
        if (!Array.from(channels.values()).includes(ch)) gone.push(sid);
      for (const sid of gone) subscriptions.delete(sid);
    } else if (msg.op === "status" && msg.level >= 1) {
      console.warn("bridge:", msg.message);
    }
  }

  function onBinary(view) {
    if (view.byteLength < 13 || view.getUint8(0) !== 0x01) return;  // Message Data only
    const ch = subscriptions.get(view.getUint32(1, true));
    if (!ch) return;
    const payload = new Uint8Array(view.buffer, view.byteOffset + 13, view.byteLength - 13);
    let m;
    try {
      m = FlexarmCdr.decode(ch.schemaName, payload);
    } catch (e) {
      console.warn(ch.topic, e.message);
      return;
    }
    st.messages++;
    st.perTopic[ch.topic] = (st.perTopic[ch.topic] || 0) + 1;
    handlers[ch.topic](m);
    schedule();
  }

  // ---- drawing ---------------------------------------------------------------------------
  const $ = (id) => document.getElementById(id);
  const COLORS = { r: "#6b7280", theta: "#2563eb", thetaHat: "#ea580c", u: "#16a34a" };

  function plotWidth(el) { return Math.max(320, el.clientWidth); }

  const errorsEl = $("errors-plot");
  const errorsPlot = new uPlot({
    width: plotWidth(errorsEl), height: 260,
    legend: { live: false },
    scales: {
      x: { time: false, range: (u, lo, hi) => [Math.min(0, lo), Math.max(hi, st.iterations || 1, 1)] },
      y: { distr: 3 },
    },
    axes: [
      { label: "trial k", stroke: "#374151", grid: { stroke: "#e5e7eb" }, incrs: [1, 2, 5, 10, 20, 50, 100] },
      { label: "max|e_k| [rad]", stroke: "#374151", grid: { stroke: "#e5e7eb" }, size: 70,
        values: (u, vals) => vals.map((v) => (v == null ? "" : v.toExponential(0))) },
    ],
    series: [
      { label: "trial k" },
      { label: "encoder θa", stroke: COLORS.theta, width: 2, points: { size: 7, fill: COLORS.theta },
        value: (u, v) => (v == null ? "–" : v.toExponential(3)) },
      { label: "estimate θ̂a", stroke: COLORS.thetaHat, width: 2, dash: [6, 4],
        points: { size: 7, fill: COLORS.thetaHat },
        value: (u, v) => (v == null ? "–" : v.toExponential(3)) },
    ],
  }, [[], [], []], errorsEl);

  const trialEl = $("trial-plot");
  const trialPlot = new uPlot({
    width: plotWidth(trialEl), height: 320,
    legend: { live: false },
    scales: { x: { time: false }, rad: {}, V: {} },
    axes: [
      { label: "t [s]", stroke: "#374151", grid: { stroke: "#e5e7eb" } },
      { scale: "rad", label: "angle [rad]", stroke: "#374151", grid: { stroke: "#e5e7eb" } },
      { scale: "V", label: "u [V]", side: 1, stroke: COLORS.u, grid: { show: false } },
    ],
    series: [
      { label: "t [s]" },
      { label: "r", scale: "rad", stroke: COLORS.r, width: 2, dash: [8, 5] },
      { label: "θa (encoder)", scale: "rad", stroke: COLORS.theta, width: 2 },
      { label: "θ̂a (estimate)", scale: "rad", stroke: COLORS.thetaHat, width: 1.5 },
      { label: "u", scale: "V", stroke: COLORS.u, width: 1 },
    ],
  }, [[], [], [], [], []], trialEl);

  window.addEventListener("resize", () => {
    errorsPlot.setSize({ width: plotWidth(errorsEl), height: 260 });
    trialPlot.setSize({ width: plotWidth(trialEl), height: 320 });
  });

  let pending = false;
  function schedule() {
    if (pending) return;
    pending = true;
    requestAnimationFrame(() => { pending = false; draw(); });
  }

  const PHASES = {
    TRIAL_RESET: ["resetting", "idle"], TRIAL_START: ["running", "running"],
    TRIAL_ABORT: ["aborted", "bad"], TRIAL_STOP: ["stopped", "bad"],
    PHASE_IDLE: ["idle", "idle"], PHASE_RESETTING: ["resetting", "idle"],
    PHASE_READY: ["ready", "idle"], PHASE_RUNNING: ["running", "running"],
    PHASE_COMPLETED: ["completed", "good"], PHASE_ABORTED: ["aborted", "bad"],
  };

  function draw() {
    const body = document.body;
    const conn = $("connection");
    if (st.connected) {
      conn.textContent = "live · " + (st.serverName || "bridge") + " · " + location.host;
      conn.className = "connection on";
    } else if (st.done) {  // the run ended, and its bridge with it
      conn.textContent = "run ended · " + location.host + " closed";
      conn.className = "connection ended";
    } else {
      conn.textContent = "not connected to " + location.host + " (retrying)";
      conn.className = "connection off";
    }
    body.dataset.connected = String(st.connected);
    body.dataset.connections = String(st.connections);

    const c = st.control;
    if (c) {
      const K = st.iterations;
      $("trial").textContent = K != null && K >= 0 ? c.trial + " of " + K : String(c.trial);
      const purpose = c.purpose === "TRIAL_ADJOINT" ? "adjoint trial of iteration " + c.iteration
                                                    : "learning trial";
      $("trial-detail").textContent = purpose + ", attempt " + c.attempt + ", plant " + plant;
      let [text, cls] = PHASES[st.phase || c.command] || [c.command, "idle"];
      if (st.done) [text, cls] = ["experiment done", "good"];
      const ph = $("phase");
      ph.textContent = text;
      ph.className = "phase " + cls;
      $("phase-detail").textContent = "last command " + c.command.replace("TRIAL_", "").toLowerCase() +
        (st.phase ? ", plant " + st.phase.replace("PHASE_", "").toLowerCase() : "");
      body.dataset.trial = String(c.trial);
      body.dataset.attempt = String(c.attempt);
      body.dataset.phase = st.done ? "done" : text;
    }

    // max|e_k| per learning trial
    const pts = Array.from(st.errors.values()).sort((a, b) => a.trial - b.trial);
    errorsPlot.setData([
      pts.map((p) => p.trial),
      pts.map((p) => (p.encoder > 0 ? p.encoder : null)),
      pts.map((p) => (p.estimate > 0 ? p.estimate : null)),
    ]);
    body.dataset.trialsDrawn = String(pts.length);
    body.dataset.errors = JSON.stringify(pts.map((p) => ({
      trial: p.trial, attempt: p.attempt, encoder: p.encoder ?? null, estimate: p.estimate ?? null,
    })));
    if (pts.length) {
      const last = pts[pts.length - 1];
      const first = pts[0];
      const v = last.encoder ?? last.estimate;
      $("last-error").textContent = v.toExponential(2) + " rad";
      const ratio = first.trial === 0 && first.encoder && last.encoder
        ? ", " + (100 * last.encoder / first.encoder).toFixed(1) + " % of trial 0" : "";
      $("error-detail").textContent = "trial " + last.trial + " on the encoder" + ratio;
    }

    // the current trial
    const cur = st.current;
    if (cur) {
      const dt = T() || 1;
      if (cur.x.length > 1 && Math.abs(cur.x[1] - dt) > 1e-12) {  // T learnt after the first samples
        cur.x = cur.x.map((_, t) => t * dt);
        cur.r = cur.x.map((t) => sCurveAngle(st.reference, t));
      }
      trialPlot.setData([cur.x, cur.r, cur.theta, cur.thetaHat, cur.u]);
      const drawn = cur.theta.filter((v) => v !== null).length;
      $("current-title").textContent = "Trial " + cur.trial +
        (cur.attempt > 1 ? " (attempt " + cur.attempt + ")" : "") + ": r, θa, θ̂a and u";
      body.dataset.samplesDrawn = String(drawn);
      body.dataset.currentTrial = String(cur.trial);
    }

    $("reference-note").textContent = "reference: S-curve to " + st.reference.final_angle +
      " rad over " + st.reference.duration + " s (" + st.referenceFrom + ")" +
      (T() ? ", T = " + (1000 * T()).toFixed(1) + " ms" : "");
    $("counters").textContent = st.messages + " messages";
    body.dataset.messages = String(st.messages);
  }

  draw();
  connect();
})();
