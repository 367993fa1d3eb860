// asi-design replay: animates the runs embedded in <script id="asi-replay-data"> as SVG.
// Plain JavaScript, no library and no network: the page stays self-contained. The data format
// is documented in docs/usage.md ("The replay and its data"); this file only reads it.
(function () {
  "use strict";
  var node = document.getElementById("asi-replay-data");
  var root = document.getElementById("asi-replay");
  if (!node || !root) { return; }
  var data = JSON.parse(node.textContent);
  var NS = "http://www.w3.org/2000/svg";
  var STATE_COLOURS = {
    frozen: "#8e44ad", waiting: "#8e44ad", walking: "#2e86de", moving: "#2e86de", evacuating: "#2e86de", hiding: "#d4ac0d",
    sheltered: "#d4ac0d", evacuated: "#27ae60", harmed: "#c0392b", in_building: "#7f8c8d"
  };
  var PALETTE = ["#16a085", "#e67e22", "#34495e", "#9b59b6", "#1abc9c", "#f39c12"];
  var el = function (id) { return root.querySelector("#" + id); };
  var svg = el("replay-svg"), slider = el("replay-slider"), play = el("replay-play");
  var runSelect = el("replay-run"), speedSelect = el("replay-speed"), clock = el("replay-time");
  var status = el("replay-status"), legend = el("replay-legend");
  var b = data.bounds, margin = 1.5;
  function frame(bb) {
    svg.setAttribute("viewBox", [bb[0] - margin, -(bb[3] + margin), bb[2] - bb[0] + 2 * margin,
                                 bb[3] - bb[1] + 2 * margin].join(" "));
  }
  frame(b);
  var storeys = data.storeys || [], storeySelect = el("replay-storey");
  function storeyOf(x, y) {  // index into data.storeys of the storey holding the sheet point, -1 on a stair
    for (var i = 0; i < storeys.length; i++) {
      var s = storeys[i].bounds;
      if (x >= s[0] && x <= s[2] && y >= s[1] && y <= s[3]) { return i; }
    }
    return -1;
  }

  function make(tag, attrs, parent) {
    var e = document.createElementNS(NS, tag);
    for (var k in attrs) { if (Object.prototype.hasOwnProperty.call(attrs, k)) { e.setAttribute(k, attrs[k]); } }
    if (parent) { parent.appendChild(e); }
    return e;
  }
  function pathOf(polygons) {  // [[ring, ring...], ...] with rings of [x, y]; y flipped for the screen
    var d = [];
    polygons.forEach(function (poly) {
      poly.forEach(function (ring) {
        ring.forEach(function (p, i) { d.push((i ? "L" : "M") + p[0] + " " + (-p[1])); });
        d.push("Z");
      });
    });
    return d.join("");
  }
  function stateColour(name, i) { return STATE_COLOURS[name] || PALETTE[i % PALETTE.length]; }

  var layers = {};
  ["plan", "trail", "harms", "occupants", "shooter"].forEach(function (n) {
    layers[n] = make("g", {id: "replay-" + n}, svg);
  });
  var trail = make("polyline", {fill: "none", stroke: "#c2185b", "stroke-width": 0.18, "stroke-opacity": 0.75,
                                "stroke-linejoin": "round", points: ""}, layers.trail);
  var shooter = make("circle", {id: "replay-shooter-dot", r: 0.55, fill: "#c2185b", stroke: "#fff",
                                "stroke-width": 0.12}, layers.shooter);

  function drawPlan(plan) {
    var g = layers.plan;
    while (g.firstChild) { g.removeChild(g.firstChild); }
    make("path", {d: pathOf(plan.floor), fill: "#f4f1ea", "fill-rule": "evenodd"}, g);
    plan.hiding.forEach(function (h) {
      var p = make("path", {d: pathOf(h.polygons), fill: "#f7dc6f", "fill-opacity": 0.55, stroke: "#b7950b",
                            "stroke-width": 0.05, "fill-rule": "evenodd"}, g);
      make("title", {}, p).textContent = "hiding place " + h.id;
    });
    plan.obstacles.forEach(function (o) {
      make("path", {d: pathOf(o.polygons), fill: "#c0a080", "fill-opacity": 0.6, "fill-rule": "evenodd"}, g);
    });
    if (plan.spawn) {
      make("path", {d: pathOf(plan.spawn), fill: "none", stroke: "#c2185b", "stroke-width": 0.08,
                    "stroke-dasharray": "0.3 0.2"}, g);
    }
    make("path", {d: pathOf(plan.walls), fill: "#3c3c3c", "fill-rule": "evenodd"}, g);
    plan.exits.forEach(function (e) {
      var colour = e.blocked ? "#c0392b" : (e.role === "main_entrance" ? "#2874a6" : "#229954");
      var p = make("path", {d: pathOf(e.polygons), fill: colour, "class": e.blocked ? "exit blocked" : "exit"}, g);
      make("title", {}, p).textContent = e.id + (e.blocked ? " (blocked)" : "");
      var label = make("text", {x: e.at[0], y: -e.at[1] - 0.9, "font-size": 1.0, "text-anchor": "middle",
                                fill: colour}, g);
      label.textContent = e.id + (e.blocked ? " \u2715" : "");
    });
  }

  var run = null, marks = [], dots = [], playing = false, last = null;

  function buildRun(index, t) {  // t: the time to show (kept within the run's length)
    run = data.runs[index];
    drawPlan(data.plans[run.variant]);
    [layers.harms, layers.occupants].forEach(function (g) { while (g.firstChild) { g.removeChild(g.firstChild); } });
    marks = run.harms.t.map(function (t, i) {
      var m = make("circle", {cx: run.harms.x[i], cy: -run.harms.y[i], r: 0.35, fill: "#e74c3c",
                              stroke: "#7b241c", "stroke-width": 0.08, "data-t": t}, layers.harms);
      m.style.display = "none";
      return m;
    });
    dots = [];
    var occ = run.occupants;
    if (occ && occ.tracks) {
      dots = occ.tracks.map(function (track) {
        var d = make("circle", {r: 0.28, "data-id": track.id}, layers.occupants);
        d.style.display = "none";
        return d;
      });
    }
    drawLegend(occ);
    slider.max = run.duration.toFixed(1);
    slider.value = Math.min(t || 0, run.duration);
    update();
  }

  function drawLegend(occ) {
    var items = [["#c2185b", "shooter (line: path so far)"], ["#e74c3c", "harmed, where and when"],
                 ["#229954", "exit"], ["#2874a6", "main entrance"], ["#c0392b", "blocked exit"],
                 ["#f7dc6f", "hiding place"]];
    if (occ && occ.states) {
      occ.states.forEach(function (s, i) { items.push([stateColour(s, i), "occupant: " + s.replace("_", " ")]); });
    }
    legend.innerHTML = "";
    items.forEach(function (it) {
      var span = document.createElement("span");
      var sw = document.createElement("i");
      sw.style.background = it[0];
      span.appendChild(sw);
      span.appendChild(document.createTextNode(it[1]));
      legend.appendChild(span);
    });
    if (!(occ && occ.tracks)) {
      var note = document.createElement("span");
      note.textContent = "occupants' paths were not recorded for this run";
      note.className = "note";
      legend.appendChild(note);
    }
  }

  function lastAtOrBefore(ts, t) {  // index of the last time <= t (binary search), -1 if none
    var lo = 0, hi = ts.length - 1, k = -1;
    while (lo <= hi) {
      var mid = (lo + hi) >> 1;
      if (ts[mid] <= t) { k = mid; lo = mid + 1; } else { hi = mid - 1; }
    }
    return k;
  }
  function position(track, t) {  // linear between recorded vertices, held after the last
    var k = lastAtOrBefore(track.t, t);
    if (k < 0) { return null; }
    if (k >= track.t.length - 1) { return [track.x[k], track.y[k], k]; }
    var span = track.t[k + 1] - track.t[k], f = span > 0 ? (t - track.t[k]) / span : 0;
    return [track.x[k] + f * (track.x[k + 1] - track.x[k]), track.y[k] + f * (track.y[k + 1] - track.y[k]), k];
  }

  function update() {
    var t = parseFloat(slider.value) || 0;
    var s = run.shooter, k = lastAtOrBefore(s.t, t), pts = [];
    for (var i = 0; i <= k; i++) { pts.push(s.x[i] + "," + (-s.y[i])); }
    var here = position(s, t) || [s.x[0], s.y[0]];
    pts.push(here[0] + "," + (-here[1]));
    trail.setAttribute("points", pts.join(" "));
    shooter.setAttribute("cx", here[0]);
    shooter.setAttribute("cy", -here[1]);
    var harmed = 0;
    marks.forEach(function (m, i) {
      var on = run.harms.t[i] <= t;
      m.style.display = on ? "" : "none";
      harmed += on ? 1 : 0;
    });
    var evacuated = lastAtOrBefore(run.evacuations, t) + 1;
    var occ = run.occupants, onStorey = storeys.map(function () { return 0; }), onStairs = 0;
    dots.forEach(function (d, i) {
      var track = occ.tracks[i], p = position(track, t);
      if (!p) { d.style.display = "none"; return; }
      var state = occ.states[track.state[p[2]]];
      if (storeys.length && state !== "evacuated" && state !== "harmed") {
        var k = storeyOf(p[0], p[1]);
        if (k >= 0) { onStorey[k] += 1; } else { onStairs += 1; }
      }
      d.style.display = state === "evacuated" ? "none" : "";
      d.setAttribute("cx", p[0]);
      d.setAttribute("cy", -p[1]);
      d.setAttribute("fill", stateColour(state, track.state[p[2]]));
      d.setAttribute("data-state", state);
    });
    clock.textContent = t.toFixed(1) + " s of " + run.duration.toFixed(1) + " s";
    status.textContent = "harmed so far: " + harmed + " of " + run.counts.harmed + " \u00b7 evacuated so far: " +
      evacuated + " of " + run.counts.evacuated + " \u00b7 " + run.occupants_total + " occupants \u00b7 run ended by " +
      run.end_reason.replace(/_/g, " ") + " (finally " + run.counts.sheltered + " sheltered, " +
      run.counts.in_building + " in the building)";
    if (storeys.length) {
      var sh = storeyOf(here[0], here[1]);
      status.textContent += " \u00b7 shooter on " + (sh >= 0 ? storeys[sh].name : "a stair") + " \u00b7 " +
        storeys.map(function (s, i) { return s.name + ": " + onStorey[i]; }).join(", ") +
        (onStairs ? ", on the stairs: " + onStairs : "");
    }
  }

  function tick(now) {
    if (!playing) { return; }
    if (last !== null) {
      var t = Math.min(run.duration, parseFloat(slider.value) + (now - last) / 1000 * parseFloat(speedSelect.value));
      slider.value = t;
      update();
      if (t >= run.duration) { setPlaying(false); return; }
    }
    last = now;
    window.requestAnimationFrame(tick);
  }
  function setPlaying(on) {
    playing = on;
    last = null;
    play.textContent = on ? "Pause" : "Play";
    play.setAttribute("aria-pressed", on ? "true" : "false");
    if (on) {
      if (parseFloat(slider.value) >= run.duration) { slider.value = 0; }
      window.requestAnimationFrame(tick);
    }
  }

  if (storeySelect) {
    if (!storeys.length) {
      storeySelect.parentNode.style.display = "none";
    } else {
      [{name: "every storey", bounds: b}].concat(storeys).forEach(function (s, i) {
        var o = document.createElement("option");
        o.value = String(i - 1);
        o.textContent = i ? s.name + " (+" + s.elevation + " m)" : s.name;
        storeySelect.appendChild(o);
      });
      storeySelect.addEventListener("change", function () {
        var k = parseInt(storeySelect.value, 10);
        frame(k < 0 ? b : storeys[k].bounds);
      });
    }
  }
  data.runs.forEach(function (r, i) {
    var o = document.createElement("option");
    o.value = String(i);
    o.textContent = r.label;
    runSelect.appendChild(o);
  });
  runSelect.addEventListener("change", function () {
    buildRun(parseInt(runSelect.value, 10), parseFloat(slider.value));
  });
  slider.addEventListener("input", update);
  // Arrow keys step one second (Shift: ten), not the slider's 0.1 s: 3,000 keys a run otherwise.
  slider.addEventListener("keydown", function (ev) {
    var d = {ArrowRight: 1, ArrowUp: 1, ArrowLeft: -1, ArrowDown: -1}[ev.key];
    if (!d) { return; }
    ev.preventDefault();
    var t = (parseFloat(slider.value) || 0) + d * (ev.shiftKey ? 10 : 1);
    slider.value = Math.max(0, Math.min(parseFloat(slider.max), Math.round(t * 10) / 10));
    update();
  });
  play.addEventListener("click", function () { setPlaying(!playing); });

  // "#replay:run=2,t=60" opens run 2 at 60 s (links and screenshots)
  var start = 0, m = /replay:([^#]*)/.exec(window.location.hash || ""), t0 = 0;
  if (m) {
    m[1].split(",").forEach(function (kv) {
      var p = kv.split("=");
      if (p[0] === "run") { start = Math.max(0, Math.min(data.runs.length - 1, parseInt(p[1], 10) || 0)); }
      if (p[0] === "t") { t0 = parseFloat(p[1]) || 0; }
    });
  }
  runSelect.value = String(start);
  buildRun(start, t0);
  root.setAttribute("data-ready", "1");
}());
