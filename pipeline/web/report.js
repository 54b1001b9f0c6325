// arthro report.html: builds the page from the two JSON blocks arthro embeds (report-data: the
// numbers of report.json; view-data: meshes, motions and curves) with plotly.js.
// Every number shown carries data-key (a JSON pointer into report.json) and data-decimals, so a
// test can check that the page shows what report.json says.
(function () {
  'use strict';
  var report = JSON.parse(document.getElementById('report-data').textContent);
  var view = JSON.parse(document.getElementById('view-data').textContent);
  var app = document.getElementById('app');
  var plots = [];
  var colours = { native: '#1f77b4', implanted: '#d62728', bone: '#d9cbb0', metal: '#8c96a3', murray: 'rgba(44,160,44,0.18)' };

  function el(tag, attrs, children) {
    var e = document.createElement(tag);
    Object.keys(attrs || {}).forEach(function (k) { e.setAttribute(k, attrs[k]); });
    (children || []).forEach(function (c) { e.appendChild(typeof c === 'string' ? document.createTextNode(c) : c); });
    return e;
  }
  function pointer(parts) {
    return '/' + parts.map(function (p) { return String(p).replace(/~/g, '~0').replace(/\//g, '~1'); }).join('/');
  }
  function lookup(parts) {
    var v = report;
    for (var i = 0; i < parts.length; ++i) {
      if (v === null || v === undefined) return undefined;
      v = v[parts[i]];
    }
    return v;
  }
  // A table cell showing report.json's value at `parts` with `decimals` decimals.
  function num(parts, decimals) {
    var v = lookup(parts);
    if (typeof v !== 'number') return el('td', { 'class': 'missing' }, [v === true ? 'yes' : v === false ? 'no' : '–']);
    return el('td', { 'class': 'num', 'data-key': pointer(parts), 'data-decimals': String(decimals) }, [v.toFixed(decimals)]);
  }
  function text(v) { return el('td', {}, [v === null || v === undefined ? '–' : v === true ? 'yes' : v === false ? 'no' : String(v)]); }
  function table(head, rows) {
    var t = el('table', {}, [el('thead', {}, [el('tr', {}, head.map(function (h) { return el('th', {}, [h]); }))])]);
    var body = el('tbody');
    rows.forEach(function (r) { body.appendChild(el('tr', {}, r)); });
    t.appendChild(body);
    return t;
  }
  function section(id, title, intro) {
    var s = el('section', { id: id }, [el('h2', {}, [title])]);
    if (intro) s.appendChild(el('p', { 'class': 'intro' }, [intro]));
    app.appendChild(s);
    return s;
  }
  function chart(parent, id, traces, layout) {
    var div = el('div', { id: id, 'class': 'chart' });
    parent.appendChild(div);
    var base = { margin: { l: 60, r: 20, t: 40, b: 50 }, legend: { orientation: 'h', y: -0.2 }, font: { size: 12 } };
    Object.keys(layout).forEach(function (k) { base[k] = layout[k]; });
    plots.push(Plotly.newPlot(div, traces, base, { responsive: true, displaylogo: false }));
    return div;
  }

  // --- header ---------------------------------------------------------------------------
  var header = el('header', {}, [
    el('h1', {}, ['arthro report: ' + report.joint]),
    el('p', {}, ['arthro ' + report.arthro_version + ' · config ' + report.config.file + ' · sha256 ' + report.config.sha256.slice(0, 16) + '…'])
  ]);
  app.appendChild(header);

  // --- inputs and stages ----------------------------------------------------------------
  var inputs = section('inputs', 'Inputs', 'Every file the run read, with its SHA-256 (a stage is reused only while these are unchanged).');
  inputs.appendChild(table(['stage', 'file', 'sha256'], report.inputs.map(function (i) {
    return [text(i.stage), text(i.file), el('td', { 'class': 'hash', title: i.sha256 }, [i.sha256.slice(0, 16) + '…'])];
  })));
  var stages = section('stages', 'Stages');
  stages.appendChild(table(['stage', 'status', 'time [s]'], report.stages.map(function (s, k) {
    return [text(s.stage), text(s.status), num(['stages', k, 'seconds'], 1)];
  })));

  // --- scan to mesh ---------------------------------------------------------------------
  var bones = Object.keys(report.reconstruction);
  if (bones.length) {
    var recon = section('reconstruction', 'Scan to mesh', 'Distances in mm. Scan to surface: cleaned scan points to the reconstructed surface. To reference: both ways between the surface and the true one (max is the Hausdorff distance).');
    recon.appendChild(table(['bone', 'scan points', 'faces', 'closed', 'scan→surface mean', 'p99', 'max', 'to reference mean', 'p99', 'Hausdorff'], bones.map(function (b) {
      var r = ['reconstruction', b];
      return [text(b), num(r.concat(['scan_points']), 0), num(r.concat(['faces']), 0), text(report.reconstruction[b].closed_manifold),
        num(r.concat(['scan_to_surface_mm', 'mean']), 3), num(r.concat(['scan_to_surface_mm', 'p99']), 3), num(r.concat(['scan_to_surface_mm', 'max']), 3),
        num(r.concat(['to_reference_mm', 'mean']), 3), num(r.concat(['to_reference_mm', 'p99']), 3), num(r.concat(['to_reference_mm', 'max']), 3)];
    })));
  }

  // --- the joint spec adapted onto this patient (scans.adapt) ---------------------------
  if (report.adaptation) {
    var ad = report.adaptation;
    var adapted = section('adaptation', 'Joint spec adapted to this patient',
      'The template ' + ad.template + ' (a ' + ad.side.template + ' arm' + (ad.side.mirrored ? ', mirrored' : '') + ') registered onto the reconstructed bones of a ' +
      ad.side.patient + ' arm (side by ' + ad.side.decided_by + '); landmarks, articular regions and tissue attachments carried through each bone\'s map. ' +
      'Distances in mm, both ways between the deformed template and the patient\'s bone; seat: the RMS difference of the articular gaps from the template\'s, as carried and after seating.');
    adapted.appendChild(table(['bone', 'scale', 'volume ratio', 'template→patient mean', 'p95', 'max', 'patient→template mean', 'p95', 'max', 'smallest Jacobian', 'seated on', 'gap carried', 'gap seated', 'points carried', 'farthest off the bone', 'that point'],
      Object.keys(ad.bones).map(function (b) {
        var r = ['adaptation', 'bones', b], w = ad.bones[b].worst_point;
        return [text(b), num(r.concat(['scale']), 4), num(r.concat(['volume_ratio']), 3),
          num(r.concat(['residuals_mm', 'template_to_patient', 'mean']), 3), num(r.concat(['residuals_mm', 'template_to_patient', 'p95']), 3), num(r.concat(['residuals_mm', 'template_to_patient', 'max']), 3),
          num(r.concat(['residuals_mm', 'patient_to_template', 'mean']), 3), num(r.concat(['residuals_mm', 'patient_to_template', 'p95']), 3), num(r.concat(['residuals_mm', 'patient_to_template', 'max']), 3),
          num(r.concat(['min_jacobian']), 3), text(ad.bones[b].seated_on),
          num(r.concat(['seat_gap_rms_mm', 'carried']), 3), num(r.concat(['seat_gap_rms_mm', 'seated']), 3), num(r.concat(['points']), 0),
          num(r.concat(['worst_point', 'patient_off_surface_mm']), 3), text(w ? w.key : null)];
      })));
  }

  // --- kinematics -----------------------------------------------------------------------
  var kin = section('kinematics', 'Native vs implanted kinematics', 'Passive flexion sweep of the native joint and of the joint with the optimised implant; laxity from the loaded sweeps at 30° and 90° of flexion.');
  var rows = [
    ['ROM extension [deg]', ['rom_deg', 'extension'], 1], ['ROM flexion [deg]', ['rom_deg', 'flexion'], 1],
    ['valgus-varus range [deg]', ['valgus_varus_range_deg'], 2], ['carrying angle at extension [deg]', ['carrying_angle_deg'], 2],
    ['COR path range, sagittal [mm]', ['cor_path_range_mm'], 2],
    ['flexion axis translation [mm]', ['flexion_axis_translation_mm'], 2], ['flexion axis rotation [deg]', ['flexion_axis_rotation_deg'], 2],
    ['max penetration [mm]', ['max_penetration_mm'], 3]
  ];
  Object.keys(report.native.laxity_deg).forEach(function (load) {
    [30, 90].forEach(function (at) {
      rows.push(['laxity at ' + at + '°, ' + load.replace('load_', '') + ' [deg]', ['laxity_deg', load, 'at_' + at + '_deg'], 2]);
    });
  });
  Object.keys(report.native.moment_arms).forEach(function (m) {
    rows.push(['peak moment arm, ' + m + ' [cm]', ['moment_arms', m, 'peak_cm'], 2]);
  });
  kin.appendChild(table(['quantity', 'native', 'implanted'], rows.map(function (r) {
    return [text(r[0]), num(['native'].concat(r[1]), r[2]), num(['implanted'].concat(r[1]), r[2])];
  })));

  if (report.native_targets) {
    // The native joint is the target every implant is optimised towards: how it compares with
    // the published elbow (arthro analyze's elbow_targets).
    // With the other joint model's numbers beside the study model's when the run made them
    // (stages.both_models), matched by quantity.
    var beside = report.native_targets_beside && Array.isArray(report.native_targets_beside.targets) ? report.native_targets_beside : null;
    var title = 'Native joint against the physiological elbow (' + report.model + ' model' + (beside ? '; ' + beside.model + ' model beside it' : '') + ')';
    kin.appendChild(el('h3', {}, [title]));
    var head = ['quantity', 'published', 'source work', 'target', 'native, ' + report.model, 'met'];
    if (beside) head = head.concat(['native, ' + beside.model, 'met']);
    kin.appendChild(table(head, report.native_targets.map(function (t, i) {
      var value = typeof t.value === 'number' ? num(['native_targets', i, 'value'], 2) : text(t.value);
      var row = [text(t.quantity + (t.unit ? ' [' + t.unit + ']' : '')), text(t.published || null), text(t.source_work), text(t.target || null), value, text(t.met)];
      if (beside) {
        var j = beside.targets.findIndex(function (o) { return o.quantity === t.quantity; });
        var o = j >= 0 ? beside.targets[j] : null;
        row.push(o && typeof o.value === 'number' ? num(['native_targets_beside', 'targets', j, 'value'], 2) : text(o ? o.value : null));
        row.push(text(o ? o.met : null));
      }
      return row;
    })));
  }

  var cn = view.curves.native, ci = view.curves.implanted;
  var vv = [];
  [['native', cn], ['implanted', ci]].forEach(function (pair) {
    var c = pair[1].valgus[pair[1].reference_run];
    if (c) vv.push({ x: c.flexion_deg, y: c.valgus_deg, name: pair[0], mode: 'lines', line: { color: colours[pair[0]], dash: pair[0] === 'native' ? 'solid' : 'dash' } });
  });
  chart(kin, 'chart-valgus', vv, { title: { text: 'Valgus-varus angle over passive flexion' }, xaxis: { title: { text: 'flexion [deg]' } }, yaxis: { title: { text: 'valgus (+) [deg]' } } });

  var lax = [];
  [['native', cn], ['implanted', ci]].forEach(function (pair) {
    Object.keys(pair[1].valgus).forEach(function (run) {
      var c = pair[1].valgus[run];
      lax.push({ x: c.flexion_deg, y: c.valgus_deg, name: pair[0] + ' ' + run, mode: 'lines',
        line: { color: colours[pair[0]], dash: run === pair[1].reference_run ? 'solid' : run.indexOf('varus') >= 0 ? 'dot' : 'dashdot', width: run === pair[1].reference_run ? 2 : 1.5 } });
    });
  });
  chart(kin, 'chart-laxity', lax, { title: { text: 'Laxity: valgus-varus angle unloaded and under the valgus and varus loads' }, xaxis: { title: { text: 'flexion [deg]' } }, yaxis: { title: { text: 'valgus (+) [deg]' } } });

  chart(kin, 'chart-cor', [cn, ci].map(function (c, k) {
    var name = k === 0 ? 'native' : 'implanted';
    return { x: c.cor.x_mm, y: c.cor.y_mm, text: c.cor.flexion_deg.map(function (f) { return f.toFixed(0) + '°'; }), name: name, mode: 'lines+markers', marker: { size: 3 }, line: { color: colours[name] } };
  }), { title: { text: 'COR path (finite helical axes), sagittal plane of the humerus frame' }, xaxis: { title: { text: 'anterior [mm]' }, scaleanchor: 'y' }, yaxis: { title: { text: 'proximal [mm]' } } });

  var arms = [], shapes = [], muscles = Object.keys(cn.moment_arms), palette = ['#1f77b4', '#ff7f0e', '#2ca02c', '#9467bd', '#8c564b', '#e377c2', '#7f7f7f', '#bcbd22'];
  muscles.forEach(function (m, k) {
    var colour = palette[k % palette.length];
    arms.push({ x: cn.moment_arms[m].flexion_deg, y: cn.moment_arms[m].moment_arm_cm, name: m, mode: 'lines', line: { color: colour } });
    if (ci.moment_arms[m]) arms.push({ x: ci.moment_arms[m].flexion_deg, y: ci.moment_arms[m].moment_arm_cm, name: m + ' (implanted)', mode: 'lines', line: { color: colour, dash: 'dash' } });
    var band = report.native.moment_arms[m].murray_2002;
    if (band) shapes.push({ type: 'rect', x0: band.angle_range_deg[0], x1: band.angle_range_deg[1], y0: band.peak_range_cm[0], y1: band.peak_range_cm[1], fillcolor: colour, opacity: 0.15, line: { width: 1, color: colour } });
  });
  chart(kin, 'chart-moment-arms', arms, { title: { text: 'Moment arms (tendon excursion): native solid, implanted dashed; boxes: Murray et al. 2002 peak ranges' }, shapes: shapes, xaxis: { title: { text: 'flexion [deg]' } }, yaxis: { title: { text: 'moment arm [cm]' } } });

  // --- optimisation and parameters ------------------------------------------------------
  var opt = section('optimization', 'Implant optimisation', 'Family ' + report.optimization.family + ', ' + report.optimization.algorithm + '; stopped: ' + report.optimization.stop_reason + '.');
  var terms = Object.keys(report.optimization.terms);
  opt.appendChild(table(['', 'value'], [[text('evaluations'), num(['optimization', 'evaluations'], 0)], [text('failed evaluations'), num(['optimization', 'failed_evaluations'], 0)],
    [text('cost at the optimum'), num(['optimization', 'cost'], 4)], [text('fit RMS of the start [mm]'), num(['optimization', 'fit_rms_mm'], 3)]].concat(terms.map(function (t) {
    return [text(t), num(['optimization', 'terms', t], 4)];
  }))));
  var hist = report.optimization.history;
  var best = [], running = Infinity;
  hist.forEach(function (h) { if (h[2] && h[1] !== null) running = Math.min(running, h[1]); best.push(running === Infinity ? null : running); });
  chart(opt, 'chart-history', [
    { x: hist.map(function (h) { return h[0]; }), y: hist.map(function (h) { return h[1]; }), name: 'evaluation', mode: 'markers', marker: { color: hist.map(function (h) { return h[2] ? colours.native : colours.implanted; }), symbol: hist.map(function (h) { return h[2] ? 'circle' : 'x'; }) } },
    { x: hist.map(function (h) { return h[0]; }), y: best, name: 'best so far', mode: 'lines', line: { shape: 'hv', color: '#333' } }
  ], { title: { text: 'Optimisation history (failed evaluations: crosses, at their penalty)' }, xaxis: { title: { text: 'evaluation' } }, yaxis: { title: { text: 'cost' } } });
  var params = section('parameters', 'Final implant parameters');
  params.appendChild(table(['parameter', 'start', 'optimum', 'unit'], Object.keys(report.parameters).map(function (p) {
    return [text(p), num(['parameters', p, 'start'], 3), num(['parameters', p, 'value'], 3), text(report.parameters[p].unit)];
  })));

  // --- sensitivity ----------------------------------------------------------------------
  if (report.sensitivity) {
    var sens = section('sensitivity', 'Sensitivity (' + report.sensitivity.method + ')', report.sensitivity.points + ' points, ' + report.sensitivity.failed_points + ' failed.');
    var method = report.sensitivity.method;
    report.sensitivity.outputs.forEach(function (output, k) {
      var effects = [];
      report.sensitivity.effects.forEach(function (e, i) { if (e.output === output) effects.push([e, i]); });
      var traces;
      if (method === 'morris') {
        traces = [{ x: effects.map(function (p) { return p[0].mu_star; }), y: effects.map(function (p) { return p[0].sigma; }), text: effects.map(function (p) { return p[0].factor; }), mode: 'markers+text', textposition: 'top center', cliponaxis: false, type: 'scatter', name: output }];
        chart(sens, 'chart-sensitivity-' + k, traces, { title: { text: 'Morris μ*–σ: ' + output }, xaxis: { title: { text: 'μ* (per full range)' }, rangemode: 'tozero' }, yaxis: { title: { text: 'σ' }, rangemode: 'tozero' }, showlegend: false, margin: { l: 60, r: 120, t: 40, b: 50 } });
      } else if (method === 'sobol' || method === 'pce') {
        traces = ['first', 'total'].map(function (kind) {
          return { type: 'bar', name: kind === 'first' ? 'first order' : 'total', x: effects.map(function (p) { return p[0].factor; }), y: effects.map(function (p) { return p[0][kind]; }),
            error_y: { type: 'data', symmetric: false, array: effects.map(function (p) { return p[0][kind + '_ci'][1] - p[0][kind]; }), arrayminus: effects.map(function (p) { return p[0][kind] - p[0][kind + '_ci'][0]; }) } };
        });
        chart(sens, 'chart-sensitivity-' + k, traces, { title: { text: (method === 'pce' ? 'Sobol indices (polynomial chaos): ' : 'Sobol indices: ') + output }, barmode: 'group', yaxis: { title: { text: 'index' } } });
        if (method === 'pce') {
          // How far the surrogate's indices can be trusted: its leave-one-out accuracy.
          var q2 = ['sensitivity', 'surrogate', 'outputs', output, 'loo_q2'], v = lookup(q2);
          sens.appendChild(el('p', {}, ['Surrogate of degree ' + report.sensitivity.surrogate.degree + ', leave-one-out Q² ',
            typeof v === 'number' ? el('span', { 'class': 'num', 'data-key': pointer(q2), 'data-decimals': '3' }, [v.toFixed(3)]) : '–', ' (1: predicts every point it was not fitted to).']));
        }
      } else {
        effects.sort(function (a, b) { return Math.abs(a[0].range_effect) - Math.abs(b[0].range_effect); });
        traces = [{ type: 'bar', orientation: 'h', y: effects.map(function (p) { return p[0].factor; }), x: effects.map(function (p) { return p[0].range_effect; }), name: output }];
        chart(sens, 'chart-sensitivity-' + k, traces, { title: { text: 'Local sensitivity (tornado): ' + output }, xaxis: { title: { text: 'change over each parameter\u2019s full range' } }, margin: { l: 220, r: 20, t: 40, b: 50 } });
      }
      var cols = method === 'morris' ? ['mu', 'mu_star', 'sigma'] : method === 'sobol' || method === 'pce' ? ['first', 'total'] : ['derivative', 'elasticity', 'range_effect'];
      sens.appendChild(table(['factor'].concat(cols), effects.map(function (p) {
        return [text(p[0].factor)].concat(cols.map(function (c) { return num(['sensitivity', 'effects', p[1], c], 4); }));
      })));
    });
  }

  // --- export ---------------------------------------------------------------------------
  var ex = section('export', 'Printable files');
  ex.appendChild(table(['file', 'faces', 'volume [mm³]', 'closed', 'printable', 'sha256'], Object.keys(report.export).map(function (f) {
    var e = report.export[f];
    return [text(f), num(['export', f, 'faces'], 0), num(['export', f, 'volume_mm3'], 1), text(e.closed_manifold), text(e.printable === undefined ? '–' : e.printable),
      el('td', { 'class': 'hash', title: e.sha256 }, [String(e.sha256).slice(0, 16) + '…'])];
  })));

  // --- 3D view --------------------------------------------------------------------------
  var v3 = section('view3d', '3D view and motion', 'Bones as simulated (a bone whose cartilage was shaped, by its cartilage surface); the implant is grey on the implanted humerus. Choose the motion and play it; the line is its COR path.');
  var controls = el('div', { 'class': 'controls' });
  var select = el('select', { id: 'motion' }, [el('option', { value: 'native' }, ['native joint']), el('option', { value: 'implanted' }, ['implanted joint'])]);
  var play = el('button', { id: 'play', type: 'button' }, ['play']);
  var frames = view.motion.native.time_s.length;
  var slider = el('input', { id: 'frame', type: 'range', min: '0', max: String(frames - 1), value: '0' });
  var label = el('span', { id: 'frame-label' });
  [select, play, slider, label].forEach(function (c) { controls.appendChild(c); });
  v3.appendChild(controls);
  var scene = el('div', { id: 'view3d-plot', 'class': 'scene' });
  v3.appendChild(scene);

  function meshTrace(name, mesh, colour, extra) {
    var V = mesh.V_mm, F = mesh.F, x = [], y = [], z = [], i = [], j = [], k = [];
    for (var n = 0; n < V.length; n += 3) { x.push(V[n]); y.push(V[n + 1]); z.push(V[n + 2]); }
    for (var m = 0; m < F.length; m += 3) { i.push(F[m]); j.push(F[m + 1]); k.push(F[m + 2]); }
    var t = { type: 'mesh3d', name: name, x: x, y: y, z: z, i: i, j: j, k: k, color: colour, flatshading: false, lighting: { ambient: 0.45, diffuse: 0.8, specular: 0.15 }, hoverinfo: 'name', showlegend: true };
    Object.keys(extra || {}).forEach(function (key) { if (extra[key] === undefined) delete t[key]; else t[key] = extra[key]; });
    return t;
  }
  var traces = [], moving = {}, fixedNative = -1, fixedImplanted = -1;
  view.bones.forEach(function (b) {
    if (b.fixed) { fixedNative = traces.length; traces.push(meshTrace(b.name, b.mesh, colours.bone)); return; }
    moving[b.name] = { index: traces.length, V: b.mesh.V_mm };
    traces.push(meshTrace(b.name, b.mesh, colours.bone));
  });
  fixedImplanted = traces.length;
  traces.push(meshTrace(view.implanted_bone.name, view.implanted_bone.mesh, colours.bone, {
    intensity: view.implanted_bone.implant_vertex, colorscale: [[0, colours.bone], [1, colours.metal]], showscale: false, cmin: 0, cmax: 1, visible: false, color: undefined
  }));
  var corNative = traces.length, corImplanted = corNative + 1;
  ['native', 'implanted'].forEach(function (which) {
    var p = view.cor_world_mm[which];
    traces.push({ type: 'scatter3d', mode: 'lines', name: 'COR path (' + which + ')', x: p.map(function (q) { return q[0]; }), y: p.map(function (q) { return q[1]; }), z: p.map(function (q) { return q[2]; }),
      line: { color: colours[which], width: 6 }, visible: which === 'native' });
  });
  // Framed on the elbow: a cube about the native COR path.
  var centre = [0, 1, 2].map(function (a) {
    var p = view.cor_world_mm.native;
    return p.reduce(function (sum, q) { return sum + q[a]; }, 0) / Math.max(1, p.length);
  });
  var half = 90;
  var axis = function (a, name) { return { title: { text: name }, range: [centre[a] - half, centre[a] + half], autorange: false }; };
  var layout3d = { margin: { l: 0, r: 0, t: 0, b: 0 }, scene: { aspectmode: 'cube', xaxis: axis(0, 'x anterior [mm]'), yaxis: axis(1, 'y proximal [mm]'), zaxis: axis(2, 'z lateral [mm]'),
    camera: { eye: { x: 0.2, y: 0.1, z: 1.6 }, up: { x: 0, y: 1, z: 0 } } }, legend: { orientation: 'h' } };

  function posed(V, pose) {
    var tx = pose[0], ty = pose[1], tz = pose[2], w = pose[3], qx = pose[4], qy = pose[5], qz = pose[6];
    var r00 = 1 - 2 * (qy * qy + qz * qz), r01 = 2 * (qx * qy - w * qz), r02 = 2 * (qx * qz + w * qy);
    var r10 = 2 * (qx * qy + w * qz), r11 = 1 - 2 * (qx * qx + qz * qz), r12 = 2 * (qy * qz - w * qx);
    var r20 = 2 * (qx * qz - w * qy), r21 = 2 * (qy * qz + w * qx), r22 = 1 - 2 * (qx * qx + qy * qy);
    var x = new Array(V.length / 3), y = new Array(V.length / 3), z = new Array(V.length / 3);
    for (var n = 0, m = 0; n < V.length; n += 3, ++m) {
      var a = V[n], b = V[n + 1], c = V[n + 2];
      x[m] = r00 * a + r01 * b + r02 * c + tx; y[m] = r10 * a + r11 * b + r12 * c + ty; z[m] = r20 * a + r21 * b + r22 * c + tz;
    }
    return [x, y, z];
  }
  var state = { motion: 'native', frame: 0, timer: null };
  function show(frame) {
    state.frame = frame;
    var m = view.motion[state.motion], xs = [], ys = [], zs = [], idx = [];
    Object.keys(moving).forEach(function (name) {
      var p = posed(moving[name].V, m.poses[name][frame]);
      xs.push(p[0]); ys.push(p[1]); zs.push(p[2]); idx.push(moving[name].index);
    });
    label.textContent = 't = ' + m.time_s[frame].toFixed(2) + ' s (' + (frame + 1) + '/' + frames + ')';
    slider.value = String(frame);
    return Plotly.restyle(scene, { x: xs, y: ys, z: zs }, idx);
  }
  function setMotion(which) {
    state.motion = which;
    var implanted = which === 'implanted';
    Plotly.restyle(scene, { visible: [!implanted, implanted, !implanted, implanted] }, [fixedNative, fixedImplanted, corNative, corImplanted]);
    return show(state.frame);
  }
  plots.push(Plotly.newPlot(scene, traces, layout3d, { responsive: true, displaylogo: false }).then(function () { return show(0); }));
  select.addEventListener('change', function () { setMotion(select.value); });
  slider.addEventListener('input', function () { show(parseInt(slider.value, 10)); });
  play.addEventListener('click', function () {
    if (state.timer) { clearInterval(state.timer); state.timer = null; play.textContent = 'play'; return; }
    play.textContent = 'pause';
    state.timer = setInterval(function () { show((state.frame + 1) % frames); }, 80);
  });

  // --- figures --------------------------------------------------------------------------
  var figs = section('figures', 'Figures', 'The same figures as SVG files beside this report (for documents); each chart above also saves itself as PNG from its toolbar.');
  var list = el('ul');
  report.figures.forEach(function (f) { list.appendChild(el('li', {}, [el('a', { href: f }, [f])])); });
  figs.appendChild(list);

  Promise.all(plots).then(function () {
    document.body.setAttribute('data-rendered', String(document.querySelectorAll('.js-plotly-plot').length));
  }, function (e) {
    window.arthroErrors.push('plot failed: ' + e);
  }).then(function () {
    document.body.setAttribute('data-errors', JSON.stringify(window.arthroErrors));
    // The page is built after load, so a #section link is followed here.
    var target = location.hash && document.getElementById(location.hash.slice(1));
    if (target) target.scrollIntoView();
  });
})();
