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
  var P = data.palette || {};  // every colour is the palette's (asi_design/drawing/palette.py): none here
  var STATE_COLOURS = {
    frozen: P.waiting, waiting: P.waiting, walking: P.walking, moving: P.walking, evacuating: P.walking,
    hiding: P.sheltered, sheltered: P.sheltered, evacuated: P.evacuated, harmed: P.harmed, in_building: P.in_building
  };
  var PALETTE = P.series || [P.neutral];
  var el = function (id) { return root.querySelector("#" + id); };
  var svg = el("replay-svg"), slider = el("replay-slider"), play = el("replay-play");
  var runSelect = el("replay-run"), speedSelect = el("replay-speed"), clock = el("replay-time");
  var status = el("replay-status"), legend = el("replay-legend"), variantSelect = el("replay-variant");
  var marksBar = el("replay-marks");
  var b = data.bounds, margin = 3.5;  // room for the exits' labels and counts beyond the walls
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
  ["plan", "trail", "harms", "occupants", "shooter", "labels"].forEach(function (n) {
    layers[n] = make("g", {id: "replay-" + n}, svg);
  });
  var trail = make("polyline", {fill: "none", stroke: P.shooter, "stroke-width": 0.18, "stroke-opacity": 0.75,
                                "stroke-linejoin": "round", points: ""}, layers.trail);
  var shooter = make("circle", {id: "replay-shooter-dot", r: 0.55, fill: P.shooter, stroke: "white",
                                "stroke-width": 0.12}, layers.shooter);
  var exitCounts = {};  // exit id -> its label's count element

  function text(parent, x, y, size, colour, content, anchor) {  // a label with a white halo, readable on anything
    var t = make("text", {x: x, y: y, "font-size": size, "text-anchor": anchor || "middle", fill: colour,
                          stroke: "white", "stroke-width": size * 0.18, "paint-order": "stroke",
                          "font-family": "system-ui, sans-serif"}, parent);
    t.textContent = content;
    return t;
  }
  function scaleBar(g, bb) {  // a bar of 5, 10 or 20 m at the frame's lower left
    var span = bb[2] - bb[0], len = span > 120 ? 20 : (span > 30 ? 10 : 5);
    var x = bb[0], y = -(bb[1]) + 0.9;
    make("rect", {x: x, y: y, width: len / 2, height: 0.35, fill: P.wall}, g);
    make("rect", {x: x + len / 2, y: y, width: len / 2, height: 0.35, fill: "white", stroke: P.wall,
                  "stroke-width": 0.06}, g);
    text(g, x + len + 0.4, y + 0.4, 0.9, P.wall, len + " m", "start").setAttribute("class", "scale-bar");
  }

  function drawPlan(plan) {
    var g = layers.plan, top = layers.labels;
    [g, top].forEach(function (n) { while (n.firstChild) { n.removeChild(n.firstChild); } });
    exitCounts = {};
    make("path", {d: pathOf(plan.floor), fill: P.floor, "fill-rule": "evenodd"}, g);
    plan.hiding.forEach(function (h) {
      var p = make("path", {d: pathOf(h.polygons), fill: P.hiding_fill, stroke: P.hiding,
                            "stroke-width": 0.08, "fill-rule": "evenodd"}, g);
      make("title", {}, p).textContent = "hiding place " + h.id;
    });
    plan.obstacles.forEach(function (o) {
      make("path", {d: pathOf(o.polygons), fill: P.obstacle, "fill-rule": "evenodd"}, g);
    });
    if (plan.spawn) {
      make("path", {d: pathOf(plan.spawn), fill: "none", stroke: P.spawn, "stroke-width": 0.08,
                    "stroke-dasharray": "0.3 0.2"}, g);
    }
    make("path", {d: pathOf(plan.walls), fill: P.wall, "fill-rule": "evenodd"}, g);
    (plan.changes || []).forEach(function (c) {
      var p = make("path", {d: pathOf(c.polygons), fill: P.accent, "fill-opacity": 0.6, stroke: P.accent,
                            "stroke-width": 0.08, "fill-rule": "evenodd", "class": "change"}, g);
      make("title", {}, p).textContent = P.accent_label + ": " + c.label;
    });
    (plan.rooms || []).forEach(function (r) {
      text(top, r.at[0], -r.at[1], 0.75, P.room_label, r.name).setAttribute("class", "room-name");
    });
    plan.hiding.forEach(function (h) {
      var ring = h.polygons[0][0], cx = 0, cy = 0;
      ring.forEach(function (q) { cx += q[0] / ring.length; cy += q[1] / ring.length; });
      text(top, cx, -cy, 0.75, P.hiding, h.id + " (" + h.capacity + ")");
    });
    plan.exits.forEach(function (e) {
      var colour = e.blocked ? P.blocked_exit : (e.role === "main_entrance" ? P.entrance : P.exit);
      var p = make("path", {d: pathOf(e.polygons), fill: colour, "class": e.blocked ? "exit blocked" : "exit"}, g);
      make("title", {}, p).textContent = e.id + (e.blocked ? " (blocked)" : "");
      var label = text(top, e.at[0], -e.at[1] - 0.9, 1.0, colour, e.id + (e.blocked ? " \u2715" : ""));
      if (!e.blocked) {
        var count = make("tspan", {"class": "exit-count", "data-exit": e.id}, label);
        exitCounts[e.id] = count;
      }
    });
    scaleBar(top, b);
  }

  var run = null, marks = [], dots = [], playing = false, last = null;

  function buildRun(index, t) {  // t: the time to show (kept within the run's length)
    run = data.runs[index];
    drawPlan(data.plans[run.variant]);
    [layers.harms, layers.occupants].forEach(function (g) { while (g.firstChild) { g.removeChild(g.firstChild); } });
    marks = run.harms.t.map(function (t, i) {
      var m = make("circle", {cx: run.harms.x[i], cy: -run.harms.y[i], r: 0.35, fill: P.harmed,
                              stroke: "white", "stroke-width": 0.08, "data-t": t}, layers.harms);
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
    outAt = leavers(data.plans[run.variant], occ);
    drawLegend(occ, data.plans[run.variant]);
    drawMarks();
    slider.max = run.duration.toFixed(1);
    slider.value = Math.min(t || 0, run.duration);
    update();
  }

  // Each evacuated occupant at the exit its track ends by, with the time it left: [{exit, t}].
  function leavers(plan, occ) {
    var open = plan.exits.filter(function (e) { return !e.blocked; }), out = [];
    if (!occ || !occ.tracks || !open.length) { return out; }
    var evac = occ.states.indexOf("evacuated");
    occ.tracks.forEach(function (track) {
      var k = track.state.length - 1;
      if (k < 0 || track.state[k] !== evac) { return; }
      var x = track.x[k], y = track.y[k], best = open[0], d = Infinity;
      open.forEach(function (e) {
        var dd = (e.at[0] - x) * (e.at[0] - x) + (e.at[1] - y) * (e.at[1] - y);
        if (dd < d) { d = dd; best = e; }
      });
      out.push({exit: best.id, t: track.t[k]});
    });
    return out;
  }
  var outAt = [];

  function drawMarks() {  // the incident's marks under the time line: first harm, alarm, responders
    if (!marksBar) { return; }
    marksBar.innerHTML = "";
    (data.marks || []).forEach(function (m) {
      if (m.t > run.duration) { return; }
      var s = document.createElement("span");
      var at = m.t / Math.max(run.duration, 1e-9);
      s.style.left = (100 * at) + "%";
      if (at > 0.7) { s.className = "end"; }  // written leftwards of its mark, within the bar
      s.textContent = m.label + " " + m.t.toFixed(0) + " s";
      s.title = m.label + " at " + m.t.toFixed(1) + " s";
      marksBar.appendChild(s);
    });
  }

  function drawLegend(occ, plan) {
    var items = [[P.shooter, "shooter (line: path so far)"], [P.harmed, "harmed, where and when"],
                 [P.exit, "exit (count: evacuated through it so far)"], [P.entrance, "main entrance"],
                 [P.blocked_exit, "blocked exit \u2715"], [P.hiding, "hiding place (capacity)"],
                 [P.spawn, "shooter spawn area (dashed)", "ring"]];
    if (plan && plan.changes && plan.changes.length) { items.push([P.accent, P.accent_label, "square"]); }
    if (occ && occ.states) {
      occ.states.forEach(function (s, i) {
        if (s !== "evacuated") { items.push([stateColour(s, i), "occupant: " + s.replace("_", " ")]); }
      });
      items.push([P.evacuated, "evacuated: gone, counted at its exit"]);
    }
    legend.innerHTML = "";
    items.forEach(function (it) {
      var span = document.createElement("span");
      var sw = document.createElement("i");
      sw.style.background = it[2] === "ring" ? "transparent" : it[0];
      if (it[2] === "ring") { sw.style.border = "2px dashed " + it[0]; }
      if (it[2] === "square") { sw.style.borderRadius = "2px"; }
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
    var through = {};
    outAt.forEach(function (o) { if (o.t <= t) { through[o.exit] = (through[o.exit] || 0) + 1; } });
    Object.keys(exitCounts).forEach(function (id) {
      var n = outAt.length ? (through[id] || 0) : (t >= run.duration ? (run.exits_used[id] || 0) : null);
      exitCounts[id].textContent = n === null ? "" : " \u00b7 " + n + " out";
    });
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
  var variants = data.variants || [];
  function fillRuns(variant) {  // the run menu holds the chosen variant's runs (every run with one variant)
    runSelect.innerHTML = "";
    data.runs.forEach(function (r, i) {
      if (variants.length > 1 && r.variant !== variant) { return; }
      var o = document.createElement("option");
      o.value = String(i);
      o.textContent = r.label;
      runSelect.appendChild(o);
    });
  }
  if (variantSelect) {
    if (variants.length < 2) {
      variantSelect.parentNode.style.display = "none";
    } else {
      variants.forEach(function (v) {
        var o = document.createElement("option");
        o.value = v;
        o.textContent = v;
        variantSelect.appendChild(o);
      });
      variantSelect.addEventListener("change", function () {  // the same place in the menu: the same incident when paired
        var at = runSelect.selectedIndex;
        fillRuns(variantSelect.value);
        runSelect.selectedIndex = Math.min(Math.max(at, 0), runSelect.options.length - 1);
        buildRun(parseInt(runSelect.value, 10), parseFloat(slider.value));
      });
    }
  }
  fillRuns(variants[0]);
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
  if (variantSelect && variants.length > 1) {
    variantSelect.value = data.runs[start].variant;
    fillRuns(variantSelect.value);
  }
  runSelect.value = String(start);
  buildRun(start, t0);
  root.setAttribute("data-ready", "1");
}());
