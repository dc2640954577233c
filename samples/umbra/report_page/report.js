// umbra report: a step slider over the frames with the curves of steps.csv,
// a cursor at the slider's step on every curve. Data: the JSON in
// #umbra-data (written by html_report.cpp). Every string from the run's files
// reaches the page through textContent or DOM properties, never as HTML.
(function () {
  'use strict';
  var D = JSON.parse(document.getElementById('umbra-data').textContent);
  var SVGNS = 'http://www.w3.org/2000/svg';
  var W = 600, H = 180, M = {l: 54, r: 14, t: 10, b: 34};
  var n = D.data.length ? D.data[0].length : 0;
  var current = 0, timer = null, charts = [], valueCells = [];

  function $(id) { return document.getElementById(id); }
  function col(name) {
    var i = D.columns.indexOf(name);
    return i < 0 ? null : D.data[i];
  }
  function isNum(v) { return typeof v === 'number' && isFinite(v); }
  function svg(tag, attrs, parent) {
    var e = document.createElementNS(SVGNS, tag);
    for (var k in attrs) e.setAttribute(k, attrs[k]);
    if (parent) parent.appendChild(e);
    return e;
  }
  function el(tag, cls, text, parent) {
    var e = document.createElement(tag);
    if (cls) e.className = cls;
    if (text !== undefined) e.textContent = text;
    if (parent) parent.appendChild(e);
    return e;
  }
  function fmt(v) {
    if (!isNum(v)) return v === null || v === undefined ? '–' : String(v);
    if (v === Math.round(v) && Math.abs(v) < 1e9) return String(v);
    var a = Math.abs(v);
    if (a >= 1000) return v.toFixed(0);
    if (a >= 100) return v.toFixed(1);
    return String(Number(v.toPrecision(4)));
  }

  var steps = col('step');
  var times = col('time_s');
  var xs = times || steps;
  var xLabel = times ? 'time (s)' : 'step';
  var X0 = n ? xs[0] : 0, X1 = n && xs[n - 1] > X0 ? xs[n - 1] : X0 + 1;  // the x range of every curve

  // A round step for about `count` intervals over [lo, hi], and its multiples in [lo, hi].
  function ticks(lo, hi, count) {
    var raw = (hi - lo) / count, mag = Math.pow(10, Math.floor(Math.log10(raw))), r = raw / mag;
    return tickValues(lo, hi, (r < 1.5 ? 1 : r < 3 ? 2 : r < 7 ? 5 : 10) * mag);
  }
  function tickValues(lo, hi, step) {
    var out = [];
    for (var i = Math.ceil(lo / step - 1e-9); i * step <= hi + step * 1e-9; ++i) out.push(i * step);
    return {values: out, step: step};
  }
  function tickText(v, step) {
    var d = Math.max(0, -Math.floor(Math.log10(step) + 1e-9));
    return Math.abs(v) < step / 2 ? '0' : v.toFixed(Math.min(d, 6));
  }

  // The index of the row whose x is nearest to x (xs ascending).
  function nearestIndex(x) {
    var lo = 0, hi = n - 1;
    while (hi - lo > 1) {
      var mid = (lo + hi) >> 1;
      if (xs[mid] <= x) lo = mid; else hi = mid;
    }
    return Math.abs(xs[hi] - x) < Math.abs(x - xs[lo]) ? hi : lo;
  }

  var CHARTS = [
    {title: 'Occluded area in sensor range', unit: 'm²', series: [
      {col: 'occluded_area_m2', label: D.summary.tracking === false ? 'tracking off' : 'tracked', color: '#c0392b'},
      {col: 'memoryless_occluded_area_m2', label: 'memoryless', color: '#e67e22', dash: '6 4'}]},
    {title: 'Ego velocity', unit: 'm/s', series: [{col: 'ego_velocity', label: 'velocity', color: '#2471a3'}]},
    {title: 'Risk of the ego trajectory (probability × harm)', unit: '', threshold: 'rmax', series: [
      {col: 'max_risk', label: 'max risk', color: '#7d3c98'}]},
    {title: 'Phantom agents and obstacles tracked out of sight', unit: '', series: [
      {col: 'phantoms', label: 'phantoms', color: '#c2185b'},
      {col: 'tracked_obstacles', label: 'tracked', color: '#5e35b1', dash: '6 4'},
      {col: 'tracked', label: 'tracked', color: '#5e35b1', dash: '6 4'}]}
  ];

  function domain(series, threshold) {
    var lo = 0, hi = isNum(threshold) ? threshold : 0;
    series.forEach(function (s) {
      s.values.forEach(function (v) {
        if (!isNum(v)) return;
        if (v < lo) lo = v;
        if (v > hi) hi = v;
      });
    });
    if (!(hi > lo)) hi = lo + 1;
    var s = ticks(lo, hi, 4).step;
    lo = Math.floor(lo / s + 1e-9) * s;
    hi = Math.ceil(hi / s - 1e-9) * s;
    return {lo: lo, hi: hi, ticks: tickValues(lo, hi, s)};
  }

  function pathOf(values, sx, sy) {
    var d = '', pen = false;
    for (var i = 0; i < n; ++i) {
      if (!isNum(values[i])) { pen = false; continue; }
      d += (pen ? 'L' : 'M') + sx(xs[i]).toFixed(1) + ' ' + sy(values[i]).toFixed(1);
      pen = true;
    }
    return d;
  }

  function drawAxes(g, c) {
    var xt = ticks(X0, X1, 6);
    xt.values.forEach(function (v) {
      var x = c.sx(v);
      svg('line', {x1: x, x2: x, y1: M.t, y2: H - M.b, class: 'gridline'}, g);
      svg('text', {x: x, y: H - M.b + 14, class: 'tick', 'text-anchor': 'middle'}, g).textContent = tickText(v, xt.step);
    });
    c.dom.ticks.values.forEach(function (v) {
      var y = c.sy(v);
      svg('line', {x1: M.l, x2: W - M.r, y1: y, y2: y, class: 'gridline'}, g);
      svg('text', {x: M.l - 6, y: y + 4, class: 'tick', 'text-anchor': 'end'}, g).textContent =
          tickText(v, c.dom.ticks.step);
    });
    svg('rect', {x: M.l, y: M.t, width: W - M.l - M.r, height: H - M.t - M.b, class: 'frame'}, g);
    svg('text', {x: (M.l + W - M.r) / 2, y: H - 4, class: 'axis-label', 'text-anchor': 'middle'}, g).textContent =
        xLabel;
    if (c.spec.unit)
      svg('text', {x: 12, y: (M.t + H - M.b) / 2, class: 'axis-label', 'text-anchor': 'middle',
                   transform: 'rotate(-90 12 ' + (M.t + H - M.b) / 2 + ')'}, g).textContent = c.spec.unit;
  }

  function makeChart(spec, parent) {
    var seen = {}, series = [];
    spec.series.forEach(function (s) {
      var v = col(s.col);
      if (v && !seen[s.label]) { seen[s.label] = true; series.push({spec: s, values: v}); }
    });
    if (!series.length) return null;
    var threshold = spec.threshold ? D.summary[spec.threshold] : undefined;
    var c = {spec: spec, series: series, dom: domain(series, threshold)};
    c.sx = function (x) { return M.l + (x - X0) / (X1 - X0) * (W - M.l - M.r); };
    c.sy = function (y) { return H - M.b - (y - c.dom.lo) / (c.dom.hi - c.dom.lo) * (H - M.t - M.b); };
    var box = el('div', 'chart card', undefined, parent);
    var head = el('div', 'chart-head', undefined, box);
    el('h3', '', spec.title, head);
    c.readout = el('div', 'readout', undefined, head);
    c.svg = svg('svg', {viewBox: '0 0 ' + W + ' ' + H, class: 'plot', role: 'img', 'aria-label': spec.title}, box);
    drawAxes(svg('g', {}, c.svg), c);
    if (isNum(threshold)) {
      var ty = c.sy(threshold);
      svg('line', {x1: M.l, x2: W - M.r, y1: ty, y2: ty, class: 'threshold'}, c.svg);
      svg('text', {x: M.l + 4, y: ty - 4, class: 'threshold-label', 'text-anchor': 'start'}, c.svg).textContent =
          'R_max ' + fmt(threshold);
    }
    series.forEach(function (s) {
      var attrs = {d: pathOf(s.values, c.sx, c.sy), class: 'series', stroke: s.spec.color};
      if (s.spec.dash) attrs['stroke-dasharray'] = s.spec.dash;
      svg('path', attrs, c.svg);
    });
    c.cursor = svg('line', {y1: M.t, y2: H - M.b, class: 'cursor'}, c.svg);
    series.forEach(function (s) {
      s.dot = svg('circle', {r: 3.5, class: 'dot', fill: s.spec.color}, c.svg);
      var item = el('span', 'item', undefined, c.readout);
      el('span', 'swatch', undefined, item).style.background = s.spec.color;
      el('span', '', s.spec.label + ' ', item);
      s.text = el('b', '', '', item);
    });
    var hit = svg('rect', {x: M.l, y: 0, width: W - M.l - M.r, height: H, class: 'hit'}, c.svg);
    function pick(e) {
      var r = c.svg.getBoundingClientRect();
      var x = (e.clientX - r.left) * W / r.width;
      select(nearestIndex(X0 + (x - M.l) / (W - M.l - M.r) * (X1 - X0)));
    }
    hit.addEventListener('pointerdown', function (e) { stop(); pick(e); });
    hit.addEventListener('pointermove', function (e) { if (e.buttons & 1) pick(e); });
    return c;
  }

  function updateChart(c, k) {
    var x = c.sx(xs[k]).toFixed(1);
    c.cursor.setAttribute('x1', x);
    c.cursor.setAttribute('x2', x);
    c.cursor.setAttribute('data-step', String(steps[k]));
    c.series.forEach(function (s) {
      var v = s.values[k];
      s.dot.setAttribute('visibility', isNum(v) ? 'visible' : 'hidden');
      if (isNum(v)) { s.dot.setAttribute('cx', x); s.dot.setAttribute('cy', c.sy(v).toFixed(1)); }
      s.text.textContent = fmt(v) + (c.spec.unit && isNum(v) ? ' ' + c.spec.unit : '');
    });
  }

  function buildStepTable() {
    var table = $('step-table');
    D.columns.forEach(function (name, i) {
      var tr = el('tr', '', undefined, table);
      el('th', '', name, tr);
      valueCells.push({cell: el('td', 'num', '', tr), values: D.data[i]});
    });
  }

  function showFrame(k) {
    var img = $('frame'), note = $('frame-note'), name = D.frames[k];
    if (name) {
      if (img.getAttribute('src') !== name) img.src = name;
      img.alt = 'frame of step ' + steps[k];
      img.hidden = false;
      note.textContent = name;
    } else {
      img.hidden = true;
      note.textContent = D.frames.some(Boolean) ? 'no frame for step ' + steps[k]
                                                : 'no frames in this directory (run with --frames)';
    }
    [k - 1, k + 1].forEach(function (j) {  // the neighbours, for smooth scrubbing
      if (j >= 0 && j < n && D.frames[j]) new Image().src = D.frames[j];
    });
  }

  function select(k) {
    if (!n) return;
    k = Math.max(0, Math.min(n - 1, k | 0));
    current = k;
    $('slider').value = String(k);
    $('step-label').textContent = 'step ' + steps[k] + (times ? '  ·  t = ' + times[k].toFixed(2) + ' s' : '') +
                                  '  ·  ' + (k + 1) + ' of ' + n;
    document.body.setAttribute('data-step', String(steps[k]));
    showFrame(k);
    charts.forEach(function (c) { updateChart(c, k); });
    valueCells.forEach(function (v) { v.cell.textContent = fmt(v.values[k]); });
    var hash = '#step=' + steps[k];
    if (location.hash !== hash) {
      try { history.replaceState(null, '', hash); } catch (e) { /* file: URLs in some browsers */ }
    }
  }

  // #step=N or ?step=N: the row of time step N (the nearest one if absent).
  function requestedIndex() {
    var m = /(?:^|[#?&])step=(-?\d+)/.exec(location.hash) || /(?:^|[?&])step=(-?\d+)/.exec(location.search);
    if (!m || !n) return 0;
    var want = Number(m[1]), best = 0;
    for (var i = 0; i < n; ++i)
      if (Math.abs(steps[i] - want) < Math.abs(steps[best] - want)) best = i;
    return best;
  }

  function stop() {
    if (timer !== null) clearInterval(timer);
    timer = null;
    $('play').textContent = '▶ play';
  }
  function togglePlay() {
    if (timer !== null) return stop();
    if (current >= n - 1) select(0);
    var dt = times && n > 1 ? (times[n - 1] - times[0]) / (n - 1) : 0.1;
    timer = setInterval(function () {
      if (current >= n - 1) return stop();
      select(current + 1);
    }, Math.max(40, Math.min(1000, dt * 1000)));
    $('play').textContent = '❚❚ pause';
  }

  function onKey(e) {
    if (e.altKey || e.ctrlKey || e.metaKey) return;
    var t = e.target, onSlider = t === $('slider'), onButton = t && t.tagName === 'BUTTON';
    var moves = {ArrowLeft: -1, ArrowDown: -1, ArrowRight: 1, ArrowUp: 1, PageDown: -10, PageUp: 10};
    if (e.key === ' ' && !onButton) { e.preventDefault(); togglePlay(); return; }
    if (onSlider) return;  // the range input moves itself (its input event selects)
    if (e.key in moves) select(current + moves[e.key]);
    else if (e.key === 'Home') select(0);
    else if (e.key === 'End') select(n - 1);
    else return;
    stop();
    e.preventDefault();
  }

  function init() {
    var slider = $('slider');
    slider.max = String(Math.max(0, n - 1));
    slider.addEventListener('input', function () { stop(); select(Number(slider.value)); });
    $('prev').addEventListener('click', function () { stop(); select(current - 1); });
    $('next').addEventListener('click', function () { stop(); select(current + 1); });
    $('play').addEventListener('click', togglePlay);
    document.addEventListener('keydown', onKey);
    window.addEventListener('hashchange', function () { select(requestedIndex()); });
    CHARTS.forEach(function (spec) {
      var c = makeChart(spec, $('charts'));
      if (c) charts.push(c);
    });
    buildStepTable();
    select(requestedIndex());
    document.body.setAttribute('data-ready', '1');
  }
  init();
})();
