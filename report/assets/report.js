// The pickplace report's figures (embedded in every page after Chart.js). Each element with
// data-plot is drawn by PLOTS[data-plot] from its section's embedded data (data-key names the
// member). Charts use Chart.js; pictures in image coordinates (residual vectors, maps, the board
// seen from the camera) and the rotatable 3D views are drawn on a canvas here.
// window.ppReport tells a test what happened: done, plots drawn, errors.
(function () {
  'use strict';

  const state = { done: false, plots: 0, errors: [], pending: 0 };
  window.ppReport = state;

  function reportError(message) {
    state.errors.push(String(message));
    const box = document.getElementById('pp-errors');
    if (box) {
      box.hidden = false;
      const li = document.createElement('li');
      li.textContent = String(message);
      box.querySelector('ul').appendChild(li);
    }
  }
  window.addEventListener('error', function (e) {
    reportError(e.message + ' (' + (e.filename || 'page') + ':' + (e.lineno || 0) + ')');
  });

  function finishIfIdle() {
    if (state.pending === 0 && state.started) {
      state.done = true;
      document.documentElement.dataset.rendered = state.errors.length ? 'errors' : 'ok';
    }
  }

  // ---------------------------------------------------------------- helpers
  const fmt = (v, d) => (v === null || v === undefined || !isFinite(v) ? '\u2013' : Number(v).toFixed(d));
  const finite = (v) => typeof v === 'number' && isFinite(v);
  // A colour per image index that stays apart from its neighbours (golden-angle hues).
  const indexColor = (i, alpha) => 'hsla(' + ((i * 137.508) % 360).toFixed(1) + ',70%,42%,' + (alpha === undefined ? 1 : alpha) + ')';
  const BALL_RGB = {
    red: [220, 30, 30], orange: [245, 140, 0], yellow: [225, 200, 0], green: [0, 170, 60],
    blue: [40, 110, 240], purple: [170, 50, 230],
  };
  const ballColor = (name, alpha) => {
    const c = BALL_RGB[name] || [110, 110, 110];
    return 'rgba(' + c[0] + ',' + c[1] + ',' + c[2] + ',' + (alpha === undefined ? 1 : alpha) + ')';
  };
  const JOINT_COLORS = ['#2456a6', '#d1495b', '#2a9d8f', '#e9a03b', '#7b4fa0', '#555'];
  const jointColor = (j, alpha) => {
    const hex = JOINT_COLORS[j % JOINT_COLORS.length];
    const n = parseInt(hex.slice(1), 16);
    const rgb = hex.length === 4
      ? [((n >> 8) & 15) * 17, ((n >> 4) & 15) * 17, (n & 15) * 17]
      : [(n >> 16) & 255, (n >> 8) & 255, n & 255];
    return 'rgba(' + rgb.join(',') + ',' + (alpha === undefined ? 1 : alpha) + ')';
  };
  // 1, 2 or 5 times a power of ten near x.
  function niceNumber(x) {
    if (!(x > 0)) return 1;
    const p = Math.pow(10, Math.floor(Math.log10(x)));
    const m = x / p;
    return (m < 1.5 ? 1 : m < 3.5 ? 2 : m < 7.5 ? 5 : 10) * p;
  }

  const tooltip = document.createElement('div');
  tooltip.id = 'pp-tooltip';
  document.body.appendChild(tooltip);
  function showTooltip(event, text) {
    if (!text) { tooltip.style.display = 'none'; return; }
    tooltip.textContent = text;
    tooltip.style.display = 'block';
    tooltip.style.left = Math.min(event.clientX + 14, window.innerWidth - 370) + 'px';
    tooltip.style.top = (event.clientY + 14) + 'px';
  }

  function hint(el, text) {
    const h = document.createElement('div');
    h.className = 'pp-hint';
    h.textContent = text;
    el.appendChild(h);
  }

  // A canvas as wide as its container, sharp on high-DPI screens: a plot area of height = its
  // width * aspect (at most maxHeight) and `reserve` px beside it (for a colour bar).
  function sizedCanvas(el, aspect, maxHeight, reserve) {
    reserve = reserve || 0;
    const canvas = document.createElement('canvas');
    el.appendChild(canvas);
    let plotWidth = Math.max(100, (el.clientWidth || 800) - reserve);
    let height = Math.round(plotWidth * aspect);
    if (maxHeight && height > maxHeight) { height = maxHeight; plotWidth = Math.round(height / aspect); }
    const width = plotWidth + reserve;
    const ratio = window.devicePixelRatio || 1;
    canvas.width = Math.round(width * ratio);
    canvas.height = Math.round(height * ratio);
    canvas.style.width = width + 'px';
    canvas.style.height = height + 'px';
    const ctx = canvas.getContext('2d');
    ctx.setTransform(ratio, 0, 0, ratio, 0, 0);
    return { canvas, ctx, width, height, plotWidth };
  }

  // A picture in image pixel coordinates: backdrop (optional, loaded asynchronously), then draw().
  function imagePlane(el, imageSize, backdrop, draw) {
    const W = imageSize[0], H = imageSize[1];
    const c = sizedCanvas(el, H / W, 640);
    const s = c.width / W;
    const view = { ctx: c.ctx, s, W, H, canvas: c.canvas, x: (x) => x * s, y: (y) => y * s };
    const paint = (image) => {
      c.ctx.clearRect(0, 0, c.width, c.height);
      c.ctx.fillStyle = '#f0f1f4';
      c.ctx.fillRect(0, 0, c.width, c.height);
      if (image) {
        c.ctx.globalAlpha = 0.55;
        c.ctx.drawImage(image, 0, 0, c.width, c.height);
        c.ctx.globalAlpha = 1;
      }
      c.ctx.strokeStyle = '#9aa1ad';
      c.ctx.strokeRect(0.5, 0.5, c.width - 1, c.height - 1);
      draw(view);
    };
    paint(null);
    if (backdrop && backdrop.url) {
      const image = new Image();
      state.pending++;
      image.onload = () => { paint(image); state.pending--; finishIfIdle(); };
      image.onerror = () => { reportError('a backdrop image did not load'); state.pending--; finishIfIdle(); };
      image.src = backdrop.url;
    }
    return view;
  }

  function arrow(ctx, x0, y0, x1, y1, head) {
    ctx.beginPath();
    ctx.moveTo(x0, y0);
    ctx.lineTo(x1, y1);
    const a = Math.atan2(y1 - y0, x1 - x0);
    const len = Math.hypot(x1 - x0, y1 - y0);
    const h = Math.min(head, 0.5 * len);
    if (h > 1) {
      ctx.moveTo(x1, y1);
      ctx.lineTo(x1 - h * Math.cos(a - 0.45), y1 - h * Math.sin(a - 0.45));
      ctx.moveTo(x1, y1);
      ctx.lineTo(x1 - h * Math.cos(a + 0.45), y1 - h * Math.sin(a + 0.45));
    }
    ctx.stroke();
  }

  // Nearest of `points` ([x, y] in canvas coordinates) to a mouse event, within `radius` px.
  function hoverNearest(canvas, points, radius, text) {
    canvas.addEventListener('mousemove', (event) => {
      const r = canvas.getBoundingClientRect();
      const mx = event.clientX - r.left, my = event.clientY - r.top;
      let best = -1, bestD = radius * radius;
      for (let i = 0; i < points.length; i++) {
        const p = points[i];
        if (!p) continue;
        const d = (p[0] - mx) * (p[0] - mx) + (p[1] - my) * (p[1] - my);
        if (d < bestD) { bestD = d; best = i; }
      }
      showTooltip(event, best >= 0 ? text(best) : '');
    });
    canvas.addEventListener('mouseleave', (event) => showTooltip(event, ''));
  }

  function chart(el, config) {
    el.classList.add('pp-chart');
    const canvas = document.createElement('canvas');
    el.appendChild(canvas);
    config.options = Object.assign({ responsive: true, maintainAspectRatio: false, animation: false },
      config.options || {});
    return new Chart(canvas, config);
  }
  const axis = (title, extra) => Object.assign({ title: { display: true, text: title } }, extra || {});
  const lineAt = (label, xs, y, color) => ({
    type: 'line', label, data: xs.map((x) => ({ x, y })), borderColor: color, borderDash: [6, 4],
    borderWidth: 1.5, pointRadius: 0, fill: false,
  });

  // Colour ramp for maps (viridis' stops).
  const RAMP = [[68, 1, 84], [59, 82, 139], [33, 145, 140], [94, 201, 98], [253, 231, 37]];
  function rampColor(t) {
    t = Math.min(1, Math.max(0, t)) * (RAMP.length - 1);
    const i = Math.min(RAMP.length - 2, Math.floor(t)), f = t - i;
    const c = RAMP[i].map((v, k) => Math.round(v + f * (RAMP[i + 1][k] - v)));
    return 'rgb(' + c.join(',') + ')';
  }

  // ---------------------------------------------------------------- calibration
  function imageErrors(el, d) {
    const images = d.images;
    const labels = images.map((im, i) => i + ' ' + im.file);
    const xs = labels;
    const datasets = [{
      type: 'bar', label: 'mean error per image [px]',
      data: images.map((im) => im.mean_error_px),
      backgroundColor: images.map((im) => (im.used ? 'rgba(36,86,166,0.75)' : 'rgba(150,150,150,0.6)')),
    }];
    const mean = d.summary.mean_error_px;
    datasets.push({ type: 'line', label: 'overall mean ' + fmt(mean, 4) + ' px', data: xs.map(() => mean),
      borderColor: '#2a9d8f', borderWidth: 1.5, pointRadius: 0 });
    // A threshold far above every bar would flatten them: it then stays in the legend only.
    const highest = Math.max.apply(null, images.map((im) => (finite(im.mean_error_px) ? im.mean_error_px : 0)).concat([1e-9]));
    let yMax;
    if (finite(d.summary.threshold_px)) {
      const t = d.summary.threshold_px;
      const above = t > 4 * highest;
      if (above) yMax = niceNumber(1.3 * highest);
      datasets.push({ type: 'line', label: 'rejection threshold ' + fmt(t, 2) + ' px' + (above ? ' (above the plot)' : ''),
        data: xs.map(() => t), borderColor: '#b42318', borderDash: [6, 4], borderWidth: 1.5, pointRadius: 0 });
    }
    chart(el, {
      data: { labels, datasets },
      options: {
        scales: { x: axis('image', { ticks: { autoSkip: true, maxRotation: 60 } }), y: axis('mean reprojection error [px]', { beginAtZero: true, max: yMax }) },
        plugins: { tooltip: { callbacks: { afterBody: (items) => {
          const im = images[items[0].dataIndex];
          return (im.used ? 'used, ' : 'rejected: ' + im.reason + ', ') + im.corners_used + ' of ' + im.corners + ' corners, max ' + fmt(im.max_error_px, 4) + ' px';
        } } } },
      },
    });
  }

  function residualField(el, d) {
    const r = d.residuals;
    const lengths = [];
    for (let i = 0; i < r.dx.length; i++) if (r.used[i]) lengths.push(Math.hypot(r.dx[i], r.dy[i]));
    lengths.sort((a, b) => a - b);
    const p95 = lengths.length ? lengths[Math.min(lengths.length - 1, Math.ceil(0.95 * lengths.length) - 1)] : 1;
    const k = niceNumber(0.025 * d.image_size[0] / Math.max(p95, 1e-9));
    const view = imagePlane(el, d.image_size, d.backdrop, (v) => {
      const ctx = v.ctx;
      ctx.lineWidth = 1;
      for (let i = 0; i < r.x.length; i++) {
        const x = v.x(r.x[i]), y = v.y(r.y[i]);
        if (!r.used[i]) continue;
        ctx.strokeStyle = indexColor(r.image[i], 0.9);
        arrow(ctx, x, y, x + v.s * k * r.dx[i], y + v.s * k * r.dy[i], 4);
      }
      ctx.strokeStyle = '#d00';
      ctx.lineWidth = 1.5;
      for (let i = 0; i < r.x.length; i++) {
        if (r.used[i]) continue;
        const x = v.x(r.x[i]), y = v.y(r.y[i]);
        ctx.beginPath();
        ctx.moveTo(x - 4, y - 4); ctx.lineTo(x + 4, y + 4); ctx.moveTo(x - 4, y + 4); ctx.lineTo(x + 4, y - 4);
        ctx.stroke();
      }
    });
    hint(el, 'arrows \u00d7' + k + ' (p95 |r| = ' + fmt(p95, 3) + ' px)');
    const points = r.x.map((x, i) => [view.x(x), view.y(r.y[i])]);
    hoverNearest(view.canvas, points, 8, (i) => {
      const im = d.images[r.image[i]];
      return im.file + ', corner ' + r.corner[i] + (r.used[i] ? '' : ' (rejected)') +
        '\npixel (' + fmt(r.x[i], 2) + ', ' + fmt(r.y[i], 2) + ')' +
        '\nresidual (' + fmt(r.dx[i], 4) + ', ' + fmt(r.dy[i], 4) + ') px, |r| ' + fmt(Math.hypot(r.dx[i], r.dy[i]), 4) + ' px';
    });
  }

  function histogram(el, d) {
    const h = d.histogram;
    const labels = h.counts.map((_, i) => fmt(h.edges[i], 3) + (i + 1 === h.counts.length ? '+' : '\u2013' + fmt(h.edges[i + 1], 3)));
    chart(el, {
      type: 'bar',
      data: { labels, datasets: [{ label: 'corners', data: h.counts, backgroundColor: 'rgba(36,86,166,0.75)', barPercentage: 1, categoryPercentage: 1 }] },
      options: { scales: { x: axis('|r| [px]'), y: axis('corners', { beginAtZero: true }) }, plugins: { legend: { display: false } } },
    });
  }

  function binnedMedianLine(bins, label, color) {
    return { type: 'line', label, data: bins.filter((b) => b.count > 0).map((b) => ({ x: 0.5 * (b.from + b.to), y: b.median })),
      borderColor: color, backgroundColor: color, borderWidth: 2, pointRadius: 3, fill: false };
  }

  function errorVsRadius(el, d) {
    const r = d.residuals, c = d.radius.centre_px;
    const points = [];
    for (let i = 0; i < r.x.length; i++) {
      if (!r.used[i]) continue;
      points.push({ x: Math.hypot(r.x[i] - c[0], r.y[i] - c[1]), y: Math.hypot(r.dx[i], r.dy[i]) });
    }
    chart(el, {
      type: 'scatter',
      data: { datasets: [
        binnedMedianLine(d.radius.bins, 'median per radius bin', '#d1495b'),
        { label: 'corner', data: points, pointRadius: 1.5, backgroundColor: 'rgba(36,86,166,0.35)' },
      ] },
      options: { scales: { x: axis('distance from the image centre [px]', { type: 'linear', min: 0 }), y: axis('|r| [px]', { beginAtZero: true }) } },
    });
  }

  function heatmap(el, d, key) {
    const g = d[key];
    const vals = g.values.filter(finite);
    const lo = Math.min.apply(null, vals.length ? vals : [0]), hi = Math.max.apply(null, vals.length ? vals : [1]);
    const span = hi > lo ? hi - lo : 1;
    const W = d.image_size[0], H = d.image_size[1];
    const c = sizedCanvas(el, H / W, 480, 80);
    const plotW = c.plotWidth;
    const s = plotW / W;
    const cw = W / g.cols * s, ch = H / g.rows * s;
    const ctx = c.ctx;
    for (let r = 0; r < g.rows; r++) {
      for (let q = 0; q < g.cols; q++) {
        const v = g.values[r * g.cols + q];
        ctx.fillStyle = finite(v) ? rampColor((v - lo) / span) : '#ccc';
        ctx.fillRect(q * cw, r * ch, cw + 0.5, ch + 0.5);
      }
    }
    // Cells without observed corners (outside the board region) are hatched.
    if (g.in_board_region && g.in_board_region.length) {
      ctx.strokeStyle = 'rgba(255,255,255,0.75)';
      ctx.lineWidth = 1;
      for (let r = 0; r < g.rows; r++) {
        for (let q = 0; q < g.cols; q++) {
          if (g.in_board_region[r * g.cols + q]) continue;
          ctx.save();
          ctx.beginPath();
          ctx.rect(q * cw, r * ch, cw, ch);
          ctx.clip();
          ctx.beginPath();
          for (let k = -ch; k < cw; k += 6) { ctx.moveTo(q * cw + k, r * ch + ch); ctx.lineTo(q * cw + k + ch, r * ch); }
          ctx.stroke();
          ctx.restore();
        }
      }
    }
    // Colour bar.
    const bx = plotW + 14, bw = 16, bh = H * s;
    for (let i = 0; i < bh; i++) {
      ctx.fillStyle = rampColor(1 - i / bh);
      ctx.fillRect(bx, i, bw, 1.5);
    }
    ctx.fillStyle = '#1d2330';
    ctx.font = '11px sans-serif';
    ctx.fillText(fmt(hi, 3), bx + bw + 4, 10);
    ctx.fillText(fmt(lo, 3), bx + bw + 4, bh - 2);
    ctx.save();
    ctx.translate(bx + bw + 14, bh / 2);
    ctx.rotate(Math.PI / 2);
    ctx.textAlign = 'center';
    ctx.fillText(g.label || '', 0, 0);
    ctx.restore();
    c.canvas.addEventListener('mousemove', (event) => {
      const rect = c.canvas.getBoundingClientRect();
      const q = Math.floor((event.clientX - rect.left) / cw), r = Math.floor((event.clientY - rect.top) / ch);
      if (q < 0 || r < 0 || q >= g.cols || r >= g.rows) { showTooltip(event, ''); return; }
      const v = g.values[r * g.cols + q];
      showTooltip(event, 'cell (' + q + ', ' + r + '): ' + (finite(v) ? fmt(v, 4) + ' px' : 'no ray') +
        (g.in_board_region && g.in_board_region[r * g.cols + q] ? '\nboard region' : ''));
    });
    c.canvas.addEventListener('mouseleave', (event) => showTooltip(event, ''));
  }

  // ---------------------------------------------------------------- 3D views
  function invertPose(m) {
    const R = [[m[0][0], m[1][0], m[2][0]], [m[0][1], m[1][1], m[2][1]], [m[0][2], m[1][2], m[2][2]]];
    const t = [m[0][3], m[1][3], m[2][3]];
    const ti = R.map((row) => -(row[0] * t[0] + row[1] * t[1] + row[2] * t[2]));
    return [[R[0][0], R[0][1], R[0][2], ti[0]], [R[1][0], R[1][1], R[1][2], ti[1]], [R[2][0], R[2][1], R[2][2], ti[2]], [0, 0, 0, 1]];
  }
  const apply = (m, p) => [0, 1, 2].map((i) => m[i][0] * p[0] + m[i][1] * p[1] + m[i][2] * p[2] + m[i][3]);
  const IDENTITY = [[1, 0, 0, 0], [0, 1, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1]];

  function boardItems(b, pose, color, fill, label, items) {
    const s = b.square_mm, m = b.margin_mm || 0;
    const x0 = -s - m, x1 = (b.squares_cols - 1) * s + m, y0 = -s - m, y1 = (b.squares_rows - 1) * s + m;
    items.push({ poly: [[x0, y0, 0], [x1, y0, 0], [x1, y1, 0], [x0, y1, 0]].map((p) => apply(pose, p)), fill, stroke: color, label });
    const ix = (b.squares_cols - 2) * s, iy = (b.squares_rows - 2) * s;
    items.push({ poly: [[0, 0, 0], [ix, 0, 0], [ix, iy, 0], [0, iy, 0]].map((p) => apply(pose, p)), stroke: color });
  }
  function frustumItems(size, aspect, pose, color, label, items) {
    const a = size * 0.6, bh = size * 0.6 * aspect;
    const o = apply(pose, [0, 0, 0]);
    const c = [[-a, -bh, size], [a, -bh, size], [a, bh, size], [-a, bh, size]].map((p) => apply(pose, p));
    for (const p of c) items.push({ line: [o, p], stroke: color });
    items.push({ poly: c, stroke: color, fill: color.replace(/[\d.]+\)$/, '0.12)'), label });
    // The image's top edge, thicker: which way is up.
    items.push({ line: [c[0], c[1]], stroke: color, width: 3 });
  }

  function poses3d(el, d, key) {
    const mode = key.split(':')[1];
    const b = d.board;
    const diag = Math.hypot(b.squares_cols * b.square_mm, b.squares_rows * b.square_mm);
    const aspect = d.image_size[1] / d.image_size[0];
    const items = [];
    if (mode === 'camera') {
      frustumItems(0.35 * diag, aspect, IDENTITY, 'rgba(20,20,20,1)', 'camera', items);
      d.poses.forEach((p) => boardItems(b, p.camera_T_board, indexColor(p.image), indexColor(p.image, 0.18), String(p.image), items));
    } else {
      boardItems(b, IDENTITY, 'rgba(20,20,20,1)', 'rgba(120,120,120,0.25)', 'board', items);
      d.poses.forEach((p) => frustumItems(0.25 * diag, aspect, invertPose(p.camera_T_board), indexColor(p.image), String(p.image), items));
    }
    const axisLength = 0.3 * diag;
    items.push({ line: [[0, 0, 0], [axisLength, 0, 0]], stroke: '#d00', width: 2, label: 'x' });
    items.push({ line: [[0, 0, 0], [0, axisLength, 0]], stroke: '#090', width: 2, label: 'y' });
    items.push({ line: [[0, 0, 0], [0, 0, axisLength]], stroke: '#00c', width: 2, label: 'z' });

    // Fit: the centroid of every point, and the farthest point from it.
    const all = [];
    for (const it of items) for (const p of (it.poly || it.line)) all.push(p);
    const centre = [0, 1, 2].map((k) => all.reduce((acc, p) => acc + p[k], 0) / all.length);
    const radius = Math.max(1, Math.max.apply(null, all.map((p) => Math.hypot(p[0] - centre[0], p[1] - centre[1], p[2] - centre[2]))));

    const el3d = el;
    el3d.classList.add('pp-3d');
    const c = sizedCanvas(el3d, 0.75, 520);
    const initial = { yaw: 0.6, pitch: -0.45, zoom: 1 };
    const view = Object.assign({}, initial);
    const project = (p) => {
      const x = p[0] - centre[0], y = p[1] - centre[1], z = p[2] - centre[2];
      const cy = Math.cos(view.yaw), sy = Math.sin(view.yaw), cp = Math.cos(view.pitch), sp = Math.sin(view.pitch);
      const x1 = cy * x + sy * z, z1 = -sy * x + cy * z;  // about the screen's vertical
      const y2 = cp * y - sp * z1, z2 = sp * y + cp * z1;  // about the screen's horizontal
      const scale = 0.46 * Math.min(c.width, c.height) / radius * view.zoom;
      return [c.width / 2 + scale * x1, c.height / 2 + scale * y2, z2];
    };
    const draw = () => {
      const ctx = c.ctx;
      ctx.clearRect(0, 0, c.width, c.height);
      ctx.fillStyle = '#fbfbfc';
      ctx.fillRect(0, 0, c.width, c.height);
      const drawn = items.map((it) => {
        const pts = (it.poly || it.line).map(project);
        return { it, pts, depth: pts.reduce((acc, p) => acc + p[2], 0) / pts.length };
      });
      drawn.sort((a, b2) => b2.depth - a.depth);  // far first
      for (const { it, pts } of drawn) {
        ctx.beginPath();
        ctx.moveTo(pts[0][0], pts[0][1]);
        for (let i = 1; i < pts.length; i++) ctx.lineTo(pts[i][0], pts[i][1]);
        if (it.poly) {
          ctx.closePath();
          if (it.fill) { ctx.fillStyle = it.fill; ctx.fill(); }
        }
        ctx.strokeStyle = it.stroke || '#333';
        ctx.lineWidth = it.width || 1;
        ctx.stroke();
        if (it.label) {
          const p = it.poly ? pts[0] : pts[pts.length - 1];
          ctx.fillStyle = it.stroke || '#333';
          ctx.font = '11px sans-serif';
          ctx.fillText(it.label, p[0] + 3, p[1] - 3);
        }
      }
    };
    draw();
    let drag = null;
    c.canvas.addEventListener('mousedown', (e) => { drag = { x: e.clientX, y: e.clientY, yaw: view.yaw, pitch: view.pitch }; e.preventDefault(); });
    window.addEventListener('mouseup', () => { drag = null; });
    window.addEventListener('mousemove', (e) => {
      if (!drag) return;
      view.yaw = drag.yaw + 0.01 * (e.clientX - drag.x);
      view.pitch = Math.max(-1.55, Math.min(1.55, drag.pitch - 0.01 * (e.clientY - drag.y)));
      draw();
    });
    c.canvas.addEventListener('wheel', (e) => { view.zoom *= Math.exp(-0.001 * e.deltaY); draw(); e.preventDefault(); }, { passive: false });
    c.canvas.addEventListener('dblclick', () => { Object.assign(view, initial); draw(); });
    hint(el3d, mode === 'camera' ? 'camera frame: x right, y down, z forward [mm]' : 'board frame: x along the columns, y along the rows [mm]');
  }

  // ---------------------------------------------------------------- registration
  function boardView(el, d) {
    const balls = d.balls;
    const offsets = balls.filter((b) => b.predicted_px).map((b) => Math.hypot(b.pixel[0] - b.predicted_px[0], b.pixel[1] - b.predicted_px[1]));
    offsets.sort((a, b) => a - b);
    const p95 = offsets.length ? offsets[Math.min(offsets.length - 1, Math.ceil(0.95 * offsets.length) - 1)] : 1;
    const k = niceNumber(0.04 * d.image_size[0] / Math.max(p95, 1e-9));
    const g = d.board_grid;
    const view = imagePlane(el, d.image_size, d.backdrop, (v) => {
      const ctx = v.ctx;
      ctx.strokeStyle = 'rgba(36,86,166,0.7)';
      ctx.lineWidth = 1;
      const at = (q, r) => g.corners_px[r * g.cols + q];
      ctx.beginPath();
      for (let r = 0; r < g.rows; r++) {
        for (let q = 0; q < g.cols; q++) {
          const p = at(q, r);
          if (!p) continue;
          const right = q + 1 < g.cols ? at(q + 1, r) : null, down = r + 1 < g.rows ? at(q, r + 1) : null;
          if (right) { ctx.moveTo(v.x(p[0]), v.y(p[1])); ctx.lineTo(v.x(right[0]), v.y(right[1])); }
          if (down) { ctx.moveTo(v.x(p[0]), v.y(p[1])); ctx.lineTo(v.x(down[0]), v.y(down[1])); }
        }
      }
      ctx.stroke();
      for (const b of balls) {
        ctx.fillStyle = ballColor(b.color, 0.85);
        ctx.strokeStyle = '#111';
        ctx.lineWidth = 1;
        ctx.beginPath();
        ctx.arc(v.x(b.pixel[0]), v.y(b.pixel[1]), 4, 0, 2 * Math.PI);
        ctx.fill();
        ctx.stroke();
        if (b.predicted_px) {
          const x0 = v.x(b.predicted_px[0]), y0 = v.y(b.predicted_px[1]);
          ctx.strokeStyle = '#b42318';
          ctx.lineWidth = 1.5;
          arrow(ctx, x0, y0, x0 + v.s * k * (b.pixel[0] - b.predicted_px[0]), y0 + v.s * k * (b.pixel[1] - b.predicted_px[1]), 5);
        }
      }
    });
    hint(el, 'arrows \u00d7' + k + ': known centre\'s predicted centroid \u2192 detected');
    const points = balls.map((b) => [view.x(b.pixel[0]), view.y(b.pixel[1])]);
    hoverNearest(view.canvas, points, 10, (i) => {
      const b = balls[i];
      return b.label + ' (' + b.color + ')\nerror ' + fmt(b.error_mm, 3) + ' mm' +
        '\ndetected (' + fmt(b.pixel[0], 2) + ', ' + fmt(b.pixel[1], 2) + ') px' +
        (b.predicted_px ? '\npredicted (' + fmt(b.predicted_px[0], 2) + ', ' + fmt(b.predicted_px[1], 2) + ') px' : '') +
        '\nknown (' + b.true_mm.map((x) => fmt(x, 2)).join(', ') + ') mm' +
        (b.located_mm ? '\nlocated (' + b.located_mm.map((x) => fmt(x, 2)).join(', ') + ') mm' : '');
    });
  }

  function ballErrorVsRadius(el, d) {
    const balls = d.balls.filter((b) => finite(b.error_mm));
    chart(el, {
      type: 'scatter',
      data: { datasets: [
        binnedMedianLine(d.radius.bins, 'median per radius bin', '#2456a6'),
        { label: 'ball', data: balls.map((b) => ({ x: b.radius_px, y: b.error_mm })), pointRadius: 4,
          backgroundColor: balls.map((b) => ballColor(b.color, 0.8)), borderColor: '#111', borderWidth: 0.5 },
      ] },
      options: {
        scales: { x: axis('distance from the image centre [px]', { type: 'linear', min: 0 }), y: axis('localization error [mm]', { beginAtZero: true }) },
        plugins: { tooltip: { callbacks: { label: (item) => item.datasetIndex === 1
          ? balls[item.dataIndex].label + ': ' + fmt(item.parsed.y, 3) + ' mm at ' + fmt(item.parsed.x, 0) + ' px'
          : 'median ' + fmt(item.parsed.y, 3) + ' mm' } } },
      },
    });
  }

  function steps(el, d) {
    const labels = d.steps.map((s) => s.name);
    const ds = (key, label, color) => ({ label, data: d.steps.map((s) => s.stats[key]), backgroundColor: color });
    chart(el, {
      type: 'bar',
      data: { labels, datasets: [ds('mean', 'mean', 'rgba(36,86,166,0.8)'), ds('p95', 'p95', 'rgba(233,160,59,0.8)'), ds('max', 'max', 'rgba(209,73,91,0.8)')] },
      options: { scales: { x: axis('step', { ticks: { maxRotation: 30 } }), y: axis('localization error [mm]', { type: 'logarithmic' }) } },
    });
  }

  function correctionCurve(el, d) {
    const curve = d.refinement.correction_curve;
    chart(el, {
      type: 'line',
      data: { datasets: [{ label: 'displacement', data: curve.map((p) => ({ x: p[0], y: p[1] })), borderColor: '#2456a6', pointRadius: 0 }] },
      options: { scales: { x: axis('radius [px]', { type: 'linear' }), y: axis('displacement [px]') }, plugins: { legend: { display: false } } },
    });
  }

  // ---------------------------------------------------------------- motion
  function jointSeries(el, d, key) {
    const t = d.t_s;
    const series = d[key];
    const datasets = series.map((values, j) => ({
      type: 'line', label: d.names[j], data: values.map((y, i) => ({ x: t[i], y })), borderColor: jointColor(j),
      backgroundColor: jointColor(j), pointRadius: 0, borderWidth: 1.8, spanGaps: false,
    }));
    const ends = [t[0], t[t.length - 1]];
    if (d.limits && d.limits.length) {
      d.limits.forEach((l, j) => {
        if (key === 'q_deg') {
          datasets.push(lineAt(l.name + ' min', ends, l.min_deg, jointColor(j, 0.6)));
          datasets.push(lineAt(l.name + ' max', ends, l.max_deg, jointColor(j, 0.6)));
        } else if (key === 'qd_deg_s' || key === 'qdd_deg_s2') {
          const v = key === 'qd_deg_s' ? l.max_velocity_deg_s : l.max_acceleration_deg_s2;
          datasets.push(lineAt(l.name + ' +limit', ends, v, jointColor(j, 0.6)));
          datasets.push(lineAt(l.name + ' \u2212limit', ends, -v, jointColor(j, 0.6)));
        }
      });
    }
    const unit = { q_deg: 'position [deg]', qd_deg_s: 'velocity [deg/s]', qdd_deg_s2: 'acceleration [deg/s\u00b2]', error_deg: 'measured \u2212 planned [deg]' }[key];
    chart(el, {
      data: { datasets },
      options: {
        scales: { x: axis('time [s]', { type: 'linear' }), y: axis(unit) },
        interaction: { mode: 'nearest', intersect: false },
        plugins: { legend: { labels: { filter: (item) => !/limit|min$|max$/.test(item.text) } } },
      },
    });
  }

  // ---------------------------------------------------------------- sorting
  function sortTimeline(el, d) {
    const balls = d.balls;
    const labels = balls.map((b) => '#' + b.id + ' ' + b.color + (b.outcome === 'sorted' ? '' : ' (' + b.outcome + ')'));
    const span = (a, b2) => (finite(a) && finite(b2) ? [a, b2] : null);
    chart(el, {
      type: 'bar',
      data: { labels, datasets: [
        { label: 'reach and pick', data: balls.map((b) => span(b.pick_start_s, b.pick_end_s)), backgroundColor: balls.map((b) => ballColor(b.color, 0.35)), borderColor: balls.map((b) => ballColor(b.color)), borderWidth: 1 },
        { label: 'carry and place', data: balls.map((b) => span(b.pick_end_s, b.place_end_s)), backgroundColor: balls.map((b) => ballColor(b.color, 0.85)), borderColor: '#111', borderWidth: 1 },
      ] },
      options: {
        indexAxis: 'y',
        scales: { x: axis('time since the start [s]', { min: 0, max: Math.max(d.duration_s, 0.001), stacked: false }), y: { stacked: true } },
        plugins: { tooltip: { callbacks: { afterBody: (items) => {
          const b = balls[items[0].dataIndex];
          return b.outcome + (b.reason ? ': ' + b.reason : '') + ', ' + b.retries + ' retries' + (finite(b.error_mm) ? ', error ' + fmt(b.error_mm, 2) + ' mm' : '');
        } } } },
      },
    });
  }

  function outcomes(el, d) {
    const c = d.counted;
    chart(el, {
      type: 'bar',
      data: { labels: ['sorted', 'skipped', 'failed'], datasets: [{ label: 'balls', data: [c.sorted, c.skipped, c.failed], backgroundColor: ['#2a9d8f', '#9aa1ad', '#b42318'] }] },
      options: { scales: { y: axis('balls', { beginAtZero: true, ticks: { precision: 0 } }) }, plugins: { legend: { display: false } } },
    });
  }

  function sortErrors(el, d) {
    const balls = d.balls.filter((b) => finite(b.error_mm));
    chart(el, {
      type: 'bar',
      data: { labels: balls.map((b) => '#' + b.id + ' ' + b.color), datasets: [{ label: 'error [mm]', data: balls.map((b) => b.error_mm), backgroundColor: balls.map((b) => ballColor(b.color, 0.8)) }] },
      options: { scales: { y: axis('|detected \u2212 true| [mm]', { beginAtZero: true }) }, plugins: { legend: { display: false } } },
    });
  }

  // ---------------------------------------------------------------- tracking
  function trackError(el, d) {
    const log = d.log, t = log.t_s;
    const errors = log.error_mm.map((y, i) => ({ x: t[i], y }));
    const datasets = [{ type: 'line', label: 'tracking error', data: errors, borderColor: '#2456a6', pointRadius: 0, borderWidth: 1.8, spanGaps: false }];
    const lost = [];
    log.detected.forEach((v, i) => { if (!v) lost.push({ x: t[i], y: 0 }); });
    if (lost.length) datasets.push({ type: 'scatter', label: 'no detection', data: lost, pointStyle: 'line', pointRadius: 5, borderColor: '#b42318', backgroundColor: '#b42318' });
    const s = d.summary || {};
    if (finite(s.reach_threshold_mm)) datasets.push(lineAt('reach threshold ' + fmt(s.reach_threshold_mm, 1) + ' mm', [t[0], t[t.length - 1]], s.reach_threshold_mm, '#2a9d8f'));
    if (finite(s.time_to_reach_s)) {
      const top = Math.max.apply(null, log.error_mm.filter(finite).concat([1]));
      datasets.push({ type: 'line', label: 'reached at ' + fmt(s.time_to_reach_s, 3) + ' s', data: [{ x: t[0] + s.time_to_reach_s, y: 0 }, { x: t[0] + s.time_to_reach_s, y: top }], borderColor: '#e9a03b', borderDash: [3, 3], pointRadius: 0 });
    }
    chart(el, { data: { datasets }, options: { scales: { x: axis('time [s]', { type: 'linear' }), y: axis('error [mm]', { beginAtZero: true }) }, interaction: { mode: 'nearest', intersect: false } } });
  }

  function trackCompute(el, d) {
    const log = d.log;
    chart(el, {
      type: 'line',
      data: { datasets: [{ label: 'compute time', data: log.compute_ms.map((y, i) => ({ x: log.t_s[i], y })), borderColor: '#7b4fa0', pointRadius: 0, borderWidth: 1.5 }] },
      options: { scales: { x: axis('time [s]', { type: 'linear' }), y: axis('compute [ms]', { beginAtZero: true }) }, plugins: { legend: { display: false } } },
    });
  }

  function trackPaths(el, d) {
    const log = d.log;
    const path = (key) => (log[key] ? log[key][0].map((x, i) => (finite(x) && finite(log[key][1][i]) ? { x, y: log[key][1][i] } : null)).filter((p) => p) : []);
    const datasets = [
      { label: 'detected ball', data: path('detected_mm'), pointRadius: 2, backgroundColor: 'rgba(209,73,91,0.6)' },
      { label: 'filtered ball', data: path('filtered_mm'), showLine: true, pointRadius: 0, borderColor: '#d1495b', borderWidth: 1.5 },
      { label: 'predicted ball', data: path('predicted_mm'), showLine: true, pointRadius: 0, borderColor: '#e9a03b', borderDash: [4, 3], borderWidth: 1.2 },
      { label: 'end effector', data: path('ee_mm'), showLine: true, pointRadius: 0, borderColor: '#2456a6', borderWidth: 2 },
    ].filter((ds) => ds.data.length);
    chart(el, { type: 'scatter', data: { datasets }, options: { scales: { x: axis('base x [mm]', { type: 'linear' }), y: axis('base y [mm]') } } });
  }

  const PLOTS = {
    imageErrors, residualField, histogram, errorVsRadius, heatmap, poses3d, boardView, ballErrorVsRadius, steps,
    correctionCurve, jointSeries, sortTimeline, outcomes, sortErrors, trackError, trackCompute, trackPaths,
  };

  // ---------------------------------------------------------------- drawing the page
  let data;
  try {
    data = JSON.parse(document.getElementById('pickplace-report-data').textContent);
  } catch (err) {
    reportError('the embedded data is not readable: ' + err.message);
    state.started = true;
    finishIfIdle();
    return;
  }
  state.data = data;
  if (typeof Chart === 'undefined') reportError('Chart.js did not load');
  const sections = {};
  data.sections.forEach((s) => { sections[s.id] = s; });
  document.querySelectorAll('section.pp-section').forEach((sec) => {
    const s = sections[sec.id];
    if (!s) { reportError(sec.id + ': no embedded data'); return; }
    sec.querySelectorAll('[data-plot]').forEach((el) => {
      const name = el.dataset.plot;
      try {
        if (!PLOTS[name]) throw new Error('no drawing for "' + name + '"');
        PLOTS[name](el, s.data, el.dataset.key, s);
        el.dataset.drawn = 'yes';
        state.plots++;
      } catch (err) {
        reportError(sec.id + ' / ' + name + ': ' + err.message);
        const p = document.createElement('p');
        p.className = 'pp-errors';
        p.textContent = 'This figure could not be drawn: ' + err.message;
        el.appendChild(p);
      }
    });
  });
  state.started = true;
  finishIfIdle();
})();
