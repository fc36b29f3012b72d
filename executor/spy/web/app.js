// parex-spy --web: the fleet, the daemons, the runs, and the latest run as a live Gantt chart
// and as its behaviour tree, from the snapshots the spy streams (server-sent events).
(function () {
  'use strict';
  var NS = 'http://www.w3.org/2000/svg';

  function cell(row, text, cls) {
    var td = document.createElement('td');
    td.textContent = text;
    if (cls) td.className = cls;
    row.appendChild(td);
    return td;
  }
  function fill(id, items, columns) {
    var body = document.querySelector('#' + id + ' tbody');
    body.textContent = '';
    items.forEach(function (item) {
      var tr = document.createElement('tr');
      columns(item).forEach(function (c) { cell(tr, c[0], c[1]); });
      if (item.key !== undefined) tr.dataset.key = item.key;
      body.appendChild(tr);
    });
  }

  function latestRun(s) {
    var best = null;
    s.runs.forEach(function (r) {
      if (!best || (r.start || 0) > (best.start || 0)) best = r;
    });
    return best;
  }

  function gantt(s, run) {
    var svg = document.getElementById('gantt');
    while (svg.firstChild) svg.removeChild(svg.firstChild);
    // From the first RUNNING sample to the final one (still running: until now).
    var drawn = ['RUNNING', 'SUCCEEDED', 'FAILED', 'CANCELLED'];
    var steps = s.steps.filter(function (st) { return st.run === run.run && st.start > 0 && drawn.indexOf(st.state) >= 0; });
    var lanes = [];
    steps.forEach(function (st) { if (lanes.indexOf(st.agent) < 0) lanes.push(st.agent); });
    lanes.sort();
    var t0 = run.start || Math.min.apply(null, steps.map(function (st) { return st.start; }));
    var t1 = Math.max(s.now, t0 + 1);
    var left = 150, width = 900, lane = 22;
    svg.setAttribute('height', String(30 + lane * lanes.length));
    function x(t) { return left + (t - t0) / (t1 - t0) * width; }
    for (var i = 0; i <= 10; i++) {
      var gx = left + width * i / 10;
      var line = document.createElementNS(NS, 'line');
      line.setAttribute('x1', gx); line.setAttribute('x2', gx); line.setAttribute('y1', 16); line.setAttribute('y2', 20 + lane * lanes.length);
      line.setAttribute('class', 'grid');
      svg.appendChild(line);
      var label = document.createElementNS(NS, 'text');
      label.setAttribute('x', gx); label.setAttribute('y', 12); label.setAttribute('text-anchor', 'middle');
      label.textContent = ((t1 - t0) * i / 10).toFixed(1) + ' s';
      svg.appendChild(label);
    }
    lanes.forEach(function (name, l) {
      var t = document.createElementNS(NS, 'text');
      t.setAttribute('x', left - 6); t.setAttribute('y', 20 + l * lane + 14); t.setAttribute('text-anchor', 'end');
      t.textContent = name || '(no agent)';
      svg.appendChild(t);
    });
    steps.forEach(function (st) {
      var end = st.end > 0 ? st.end : s.now;
      var r = document.createElementNS(NS, 'rect');
      r.setAttribute('x', x(st.start));
      r.setAttribute('y', 20 + lanes.indexOf(st.agent) * lane + 3);
      r.setAttribute('width', Math.max(1, x(end) - x(st.start)));
      r.setAttribute('height', lane - 6);
      r.setAttribute('class', 'bar-' + st.state);
      r.dataset.step = String(st.step);
      var title = document.createElementNS(NS, 'title');
      title.textContent = 'step ' + st.step + ' ' + (st.text || '') + ': ' + st.state + (st.message ? ' (' + st.message + ')' : '');
      r.appendChild(title);
      svg.appendChild(r);
    });
  }

  function tree(s, run) {
    var box = document.getElementById('tree');
    if (!s.tree || !s.tree.nodes.length) return;
    if (s.tree.run && s.tree.run !== run.run) return;
    box.textContent = '';
    (function walk(i, depth) {
      var n = s.tree.nodes[i];
      var div = document.createElement('div');
      div.className = 'node-' + n.status;
      div.textContent = '  '.repeat(depth) + n.label + '  [' + ['IDLE', 'RUNNING', 'SUCCESS', 'FAILURE', 'SKIPPED'][n.status] + ']';
      box.appendChild(div);
      n.children.forEach(function (c) { walk(c, depth + 1); });
    })(0, 0);
  }

  function render(s) {
    fill('agents', s.agents.map(function (a) { a.key = a.id; return a; }), function (a) {
      return [[a.id], [a.alive ? 'alive' : 'LOST', a.alive ? 'alive' : 'lost'], [a.state, 'st-' + a.state], [a.step >= 0 ? String(a.step) : ''],
              [a.capabilities.join(', ')]];
    });
    fill('daemons', s.daemons.map(function (d) { d.key = d.name; return d; }), function (d) {
      return [[d.name], [d.alive ? 'alive' : 'LOST', d.alive ? 'alive' : 'lost'], [d.host + ' pid ' + d.pid], [d.running.join(', ')],
              [d.queued.join(', ')], [String(d.finished)]];
    });
    fill('runs', s.runs.map(function (r) { r.key = r.run; return r; }), function (r) {
      return [[r.run], [r.state, 'st-' + r.state], [r.succeeded + '/' + r.total + ' done, ' + r.running + ' running, ' + r.failed + ' failed'],
              [r.message]];
    });
    var run = latestRun(s);
    document.getElementById('run-id').textContent = run ? run.run : '(none yet)';
    if (!run) return;
    var steps = s.steps.filter(function (st) { return st.run === run.run; });
    fill('steps', steps.map(function (st) { st.key = String(st.step); return st; }), function (st) {
      return [[String(st.step)], [st.text || ''], [st.state, 'st-' + st.state], [st.agent],
              [st.state === 'RUNNING' ? Math.round(100 * st.progress) + ' %' : ''], [(st.message || '').split('\n')[0]]];
    });
    gantt(s, run);
    tree(s, run);
  }

  var status = document.getElementById('status');
  var updates = 0;
  function show(s) {
    render(s);
    updates += 1;
    document.body.dataset.updates = String(updates);
    status.textContent = 'live: ' + s.agents.length + ' agent(s), ' + s.runs.length + ' run(s); update ' + updates;
  }
  // ?once: one snapshot, no stream (for a headless browser that dumps the page once it settles).
  var once = /[?&]once\b/.test(window.location.search);
  fetch('api/snapshot').then(function (r) { return r.json(); }).then(show).then(function () {
    if (once) return;
    var events = new EventSource('events');
    events.onmessage = function (e) { show(JSON.parse(e.data)); };
    events.onerror = function () { status.textContent = 'disconnected: retrying…'; };
  }).catch(function (e) { status.textContent = 'cannot reach the spy: ' + e; });
})();
