// visiwalk walk viewer: plays the embedded walk over its map on a canvas (no network, no libraries).
"use strict";
(function () {
  const data = JSON.parse(document.getElementById("walk-data").textContent);
  const canvas = document.getElementById("scene");
  const context = canvas.getContext("2d");
  const slider = document.getElementById("time");
  const clock = document.getElementById("clock");
  const playButton = document.getElementById("play");
  const speed = document.getElementById("speed");
  const status = document.getElementById("status");
  const COLOURS = {
    left: "#d62728", right: "#1f4fd6", com: "#111111", cop: "#ff7f0e", obstacle: "#555555",
    shadow: "rgba(120, 90, 160, 0.2)", inView: "#1a9c3a", outOfView: "#d81b1b", bounds: "#000000",
    landmark: "#b8860b", plan: "#17a2b8",
  };
  const times = data.t;
  const copTimes = data.cop_t;
  const duration = times[times.length - 1];
  const steps = data.footsteps.slice().sort((a, b) => a[4] - b[4]);
  slider.max = String(duration);
  slider.min = String(times[0]);

  // ------------------------------------------------------------------ legend and metrics
  const legend = document.getElementById("legend");
  for (const [label, colour, dashed] of [
    ["left sole", COLOURS.left], ["right sole", COLOURS.right], ["CoM", COLOURS.com],
    ["CoP", COLOURS.cop, true], ["planned path", COLOURS.plan], ["obstacle", COLOURS.obstacle], ["shadow of the active landmark", "rgba(120, 90, 160, 0.4)"],
    ["landmark in view", COLOURS.inView], ["landmark out of view", COLOURS.outOfView]]) {
    const item = document.createElement("span");
    const swatch = document.createElement("i");
    swatch.style.background = dashed ? `repeating-linear-gradient(90deg, ${colour} 0 4px, transparent 4px 7px)`
      : colour;
    item.append(swatch, label);
    legend.append(item);
  }
  const table = document.getElementById("metrics");
  for (const [label, value] of data.metrics) {
    const row = table.insertRow();
    row.insertCell().textContent = label;
    let text = value;
    if (typeof value === "number" && !Number.isInteger(value)) text = value.toFixed(3);
    if (value === null) text = "n/a";
    row.insertCell().textContent = String(text);
  }

  // ------------------------------------------------------------------ world to screen
  let scale = 1, offsetX = 0, offsetY = 0, ratio = 1;
  const [xmin, ymin, xmax, ymax] = data.bounds;
  let background = null;

  function resize() {
    ratio = window.devicePixelRatio || 1;
    const width = Math.max(canvas.clientWidth, 100), height = Math.max(canvas.clientHeight, 100);
    canvas.width = Math.round(width * ratio);
    canvas.height = Math.round(height * ratio);
    const margin = 12;
    scale = Math.min((width - 2 * margin) / (xmax - xmin), (height - 2 * margin) / (ymax - ymin));
    offsetX = (width - scale * (xmax - xmin)) / 2 - scale * xmin;
    offsetY = (height + scale * (ymax - ymin)) / 2 + scale * ymin;
    background = drawBackground();
    draw();
  }

  function toScreen(context2d) {  // world metres, y up
    context2d.setTransform(ratio * scale, 0, 0, -ratio * scale, ratio * offsetX, ratio * offsetY);
  }

  function ringsPath(polygons) {
    const path = new Path2D();
    for (const rings of polygons) {
      for (const ring of rings) {
        path.moveTo(ring[0], ring[1]);
        for (let k = 2; k < ring.length; k += 2) path.lineTo(ring[k], ring[k + 1]);
        path.closePath();
      }
    }
    return path;
  }

  function drawBackground() {
    const layer = document.createElement("canvas");
    layer.width = canvas.width;
    layer.height = canvas.height;
    const g = layer.getContext("2d");
    g.fillStyle = "#ffffff";
    g.fillRect(0, 0, layer.width, layer.height);
    toScreen(g);
    const pixel = 1 / scale;
    g.fillStyle = COLOURS.obstacle;
    g.fill(obstaclePath, "evenodd");
    if (data.plan.length >= 4) {
      g.lineWidth = 1.2 * pixel;
      g.strokeStyle = COLOURS.plan;
      g.globalAlpha = 0.7;
      g.beginPath();
      g.moveTo(data.plan[0], data.plan[1]);
      for (let k = 2; k < data.plan.length; k += 2) g.lineTo(data.plan[k], data.plan[k + 1]);
      g.stroke();
      g.globalAlpha = 1;
    }
    g.lineWidth = 1.5 * pixel;
    g.strokeStyle = COLOURS.bounds;
    g.strokeRect(xmin, ymin, xmax - xmin, ymax - ymin);
    g.setTransform(ratio, 0, 0, ratio, 0, 0);
    g.font = "12px system-ui, sans-serif";
    g.fillStyle = "#333";
    for (const landmark of data.landmarks) {
      const [sx, sy] = [offsetX + scale * landmark.x, offsetY - scale * landmark.y];
      g.fillText(landmark.name, sx + 9, sy - 9);
    }
    return layer;
  }

  // ------------------------------------------------------------------ state at a time
  function sampleIndex(values, t) {  // last index with values[index] <= t (0 before the first)
    let low = 0, high = values.length - 1;
    if (t <= values[0]) return 0;
    if (t >= values[high]) return high;
    while (high - low > 1) {
      const middle = (low + high) >> 1;
      if (values[middle] <= t) low = middle; else high = middle;
    }
    return low;
  }

  function stateAt(t) {
    t = Math.min(Math.max(t, times[0]), duration);
    const k = sampleIndex(times, t);
    const next = Math.min(k + 1, times.length - 1);
    const span = times[next] - times[k];
    const w = span > 0 ? (t - times[k]) / span : 0;
    const lerp = (array, stride, offset) =>
      array[stride * k + offset] * (1 - w) + array[stride * next + offset] * w;
    let soles = 0;
    while (soles < steps.length && steps[soles][4] <= t) soles += 1;
    return {
      t, index: k, x: lerp(data.com, 2, 0), y: lerp(data.com, 2, 1), yaw: lerp(data.yaw, 1, 0),
      in_view: data.in_view[k] === 1, landmark: data.landmark[k], soles,
      cop_index: sampleIndex(copTimes, t),
    };
  }

  // ------------------------------------------------------------------ drawing
  const soleCorners = (() => {
    const [length, width] = data.foot;
    return [[length / 2, width / 2], [-length / 2, width / 2], [-length / 2, -width / 2],
      [length / 2, -width / 2]];
  })();

  function fillAndOutline(g, colour, alpha, width) {  // the current path: translucent fill, opaque edge
    g.globalAlpha = alpha;
    g.fillStyle = colour;
    g.fill();
    g.globalAlpha = 1;
    g.lineWidth = width;
    g.strokeStyle = colour;
    g.stroke();
  }

  function trace(g, array, last) {
    g.beginPath();
    g.moveTo(array[0], array[1]);
    for (let k = 1; k <= last; k += 1) g.lineTo(array[2 * k], array[2 * k + 1]);
    g.stroke();
  }

  const shadowPaths = data.shadows.map(ringsPath);
  const obstaclePath = ringsPath(data.obstacles);
  let state = stateAt(times[0]);
  let frames = 0;

  function draw() {
    const g = context;
    g.setTransform(1, 0, 0, 1, 0, 0);
    g.drawImage(background, 0, 0);
    toScreen(g);
    const pixel = 1 / scale;
    if (state.landmark >= 0 && shadowPaths[state.landmark]) {  // the shadow of the active landmark
      g.fillStyle = COLOURS.shadow;
      g.fill(shadowPaths[state.landmark], "evenodd");
      g.fillStyle = COLOURS.obstacle;
      g.fill(obstaclePath, "evenodd");
    }
    for (let n = 0; n < state.soles; n += 1) {
      const [side, x, y, yaw, tStart, tEnd] = steps[n];
      const c = Math.cos(yaw), s = Math.sin(yaw);
      g.beginPath();
      for (const [u, v] of soleCorners) g.lineTo(x + c * u - s * v, y + s * u + c * v);
      g.closePath();
      const standing = tStart <= state.t && state.t <= tEnd;
      fillAndOutline(g, side === 0 ? COLOURS.left : COLOURS.right, standing ? 0.75 : 0.22, pixel);
    }
    g.lineWidth = 1.6 * pixel;
    g.strokeStyle = COLOURS.com;
    g.setLineDash([]);
    trace(g, data.com, state.index);
    g.lineWidth = 1.2 * pixel;
    g.strokeStyle = COLOURS.cop;
    g.setLineDash([5 * pixel, 3 * pixel]);
    trace(g, data.cop, state.cop_index);
    g.setLineDash([]);
    // FOV cone and the active landmark.
    const colour = state.in_view ? COLOURS.inView : COLOURS.outOfView;
    const landmark = state.landmark >= 0 ? data.landmarks[state.landmark] : null;
    const reach = landmark ? Math.max(3, 1.1 * Math.hypot(landmark.x - state.x, landmark.y - state.y)) : 3;
    g.beginPath();
    g.moveTo(state.x, state.y);
    g.arc(state.x, state.y, reach, state.yaw - data.fov, state.yaw + data.fov);
    g.closePath();
    fillAndOutline(g, colour, 0.15, pixel);
    for (let n = 0; n < data.landmarks.length; n += 1) {
      const item = data.landmarks[n];
      g.beginPath();
      g.arc(item.x, item.y, (n === state.landmark ? 8 : 5) * pixel, 0, 2 * Math.PI);
      g.fillStyle = n === state.landmark ? colour : COLOURS.landmark;
      g.fill();
    }
    // The robot: its disk and heading.
    g.beginPath();
    g.arc(state.x, state.y, data.radius, 0, 2 * Math.PI);
    g.lineWidth = 1.5 * pixel;
    g.strokeStyle = "#222";
    g.stroke();
    g.beginPath();
    g.moveTo(state.x, state.y);
    g.lineTo(state.x + data.radius * Math.cos(state.yaw), state.y + data.radius * Math.sin(state.yaw));
    g.stroke();
    frames += 1;
  }

  function show(t, fromSlider) {
    state = stateAt(t);
    if (!fromSlider) slider.value = String(state.t);
    clock.textContent = `${state.t.toFixed(2)} s`;
    status.textContent = landmarkText();
    draw();
  }

  function landmarkText() {
    if (state.landmark < 0) return "";
    const name = data.landmarks[state.landmark].name;
    return `landmark ${name}: ${state.in_view ? "in view" : "out of view"}`;
  }

  // ------------------------------------------------------------------ playback
  let playing = false, lastFrame = null;

  function tick(now) {
    if (!playing) return;
    if (lastFrame !== null) {
      let t = state.t + ((now - lastFrame) / 1000) * Number(speed.value);
      if (t >= duration) { t = duration; pause(); }
      show(t, false);
    }
    lastFrame = now;
    if (playing) requestAnimationFrame(tick);
  }

  function play() {
    if (playing) return;
    if (state.t >= duration) show(times[0], false);
    playing = true;
    lastFrame = null;
    playButton.textContent = "pause";
    requestAnimationFrame(tick);
  }

  function pause() {
    playing = false;
    playButton.textContent = "play";
  }

  playButton.addEventListener("click", () => (playing ? pause() : play()));
  slider.addEventListener("input", () => { pause(); show(Number(slider.value), true); });
  window.addEventListener("resize", resize);
  window.visiwalkViewer = {
    get state() { return Object.assign({}, state); },
    get frames() { return frames; },
    get playing() { return playing; },
    duration, setTime: (t) => show(t, false), play, pause,
  };
  resize();
  show(times[0], false);
})();
