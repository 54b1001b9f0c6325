// Opens an arthro report.html in Debian's chromium (through playwright-core, offline: every
// request that is not the file itself is refused and counted) and checks what a reader sees:
// no console errors or page errors, every chart and the 3D view rendered (element screenshots
// that are not blank), the 3D view plays the motion and switches to the implanted joint, and
// every number on the page equals report.json's.
//
//   node report_check.cjs REPORT.html REPORT.json SHOTS_DIR
// Prints a JSON summary; exit 0 when every check passed, 1 otherwise (the problems listed).
'use strict';
const fs = require('node:fs');
const path = require('node:path');
const { chromium } = require('playwright-core');

const [htmlFile, jsonFile, shotsDir] = process.argv.slice(2);
if (!htmlFile || !jsonFile || !shotsDir) {
  console.error('usage: node report_check.cjs REPORT.html REPORT.json SHOTS_DIR');
  process.exit(2);
}
const report = JSON.parse(fs.readFileSync(jsonFile, 'utf8'));
fs.mkdirSync(shotsDir, { recursive: true });
const problems = [];
const summary = { numbers_checked: 0, charts: 0, network_requests: 0 };

function lookup(pointer) {
  let v = report;
  for (const raw of pointer.split('/').slice(1)) {
    const key = raw.replace(/~1/g, '/').replace(/~0/g, '~');
    if (v === null || typeof v !== 'object' || !(key in v)) return undefined;
    v = v[key];
  }
  return v;
}

// Fraction of an image's pixels within `tolerance` of an RGB colour, or (colour null) not
// within 12 of the page background: measured in the browser on a canvas.
async function coverage(page, png, colour, tolerance) {
  return page.evaluate(async ([data, c, tol]) => {
    const img = new Image();
    img.src = 'data:image/png;base64,' + data;
    await img.decode();
    const canvas = document.createElement('canvas');
    canvas.width = img.width;
    canvas.height = img.height;
    const ctx = canvas.getContext('2d');
    ctx.drawImage(img, 0, 0);
    const px = ctx.getImageData(0, 0, img.width, img.height).data;
    const bg = [px[0], px[1], px[2]];
    let hit = 0;
    for (let i = 0; i < px.length; i += 4) {
      const ref = c || bg;
      const d = Math.max(Math.abs(px[i] - ref[0]), Math.abs(px[i + 1] - ref[1]), Math.abs(px[i + 2] - ref[2]));
      if (c ? d <= tol : d > 12) ++hit;
    }
    return hit / (px.length / 4);
  }, [png.toString('base64'), colour, tolerance]);
}

(async () => {
  const browser = await chromium.launch({
    executablePath: process.env.CHROMIUM || '/usr/bin/chromium',
    args: ['--no-sandbox', '--use-angle=swiftshader', '--enable-unsafe-swiftshader', '--disable-dev-shm-usage'],
  });
  const page = await browser.newPage({ viewport: { width: 1300, height: 900 } });
  const url = 'file://' + path.resolve(htmlFile);
  page.on('console', (m) => { if (m.type() === 'error') problems.push('console error: ' + m.text()); });
  page.on('pageerror', (e) => problems.push('page error: ' + e.message));
  await page.route('**/*', (route) => {
    if (route.request().url() === url) return route.continue();
    summary.network_requests += 1;
    problems.push('network request: ' + route.request().url());
    return route.abort();
  });
  await page.goto(url);
  await page.waitForFunction(() => document.body.hasAttribute('data-errors'), null, { timeout: 120000 });
  const pageErrors = JSON.parse(await page.getAttribute('body', 'data-errors'));
  for (const e of pageErrors) problems.push('reported by the page: ' + e);

  // Every number shown against report.json, at the decimals shown.
  const cells = await page.$$eval('[data-key]', (els) => els.map((e) => [e.dataset.key, Number(e.dataset.decimals), e.textContent]));
  for (const [key, decimals, text] of cells) {
    const value = lookup(key);
    const shown = Number(text);
    if (typeof value !== 'number') problems.push(key + ': shown ' + text + ', report.json has ' + JSON.stringify(value));
    else if (!(Math.abs(shown - value) <= 0.5 * Math.pow(10, -decimals) + 1e-9)) problems.push(key + ': shown ' + text + ', report.json has ' + value);
  }
  summary.numbers_checked = cells.length;
  if (cells.length < 50) problems.push('only ' + cells.length + ' numbers on the page');

  // A polynomial chaos study shows each output's leave-one-out Q² (checked as a number above).
  if (report.sensitivity && report.sensitivity.method === 'pce') {
    const shown = cells.filter(([key]) => key.endsWith('/loo_q2')).length;
    const known = Object.values(report.sensitivity.surrogate.outputs).filter((o) => typeof o.loo_q2 === 'number').length;
    if (shown !== known || known === 0) problems.push('sensitivity: ' + shown + ' surrogate Q² shown, report.json has ' + known);
  }

  // The native joint against the physiological elbow: a row per quantity, met as report.json says.
  if (Array.isArray(report.native_targets)) {
    const rows = await page.$$eval('table tr', (trs) => trs.map((tr) => Array.from(tr.children).map((c) => c.textContent)));
    // With the other model beside it (stages.both_models) the table has two more columns.
    const beside = report.native_targets_beside && Array.isArray(report.native_targets_beside.targets) ? report.native_targets_beside.targets : null;
    const columns = beside ? 8 : 6;
    const shown = (m) => (m === true ? 'yes' : m === false ? 'no' : '–');
    let besideRows = 0;
    for (const t of report.native_targets) {
      const label = t.quantity + (t.unit ? ' [' + t.unit + ']' : '');
      const row = rows.find((r) => r.length === columns && r[0] === label);  // the first table has some of the same labels
      if (!row) {
        problems.push('elbow targets: no row of ' + columns + ' columns for ' + label);
        continue;
      }
      if (row[5] !== shown(t.met)) problems.push('elbow targets: ' + label + ' shows met ' + row[5] + ', report.json has ' + shown(t.met));
      if (beside) {
        const o = beside.find((x) => x.quantity === t.quantity);
        if (!o) problems.push('elbow targets: ' + label + ' has no value of the model beside');
        else if (row[7] !== shown(o.met)) problems.push('elbow targets: ' + label + ' shows met ' + row[7] + ' beside, report.json has ' + shown(o.met));
        else besideRows++;
      }
    }
    summary.elbow_targets = report.native_targets.length;
    summary.elbow_targets_beside = besideRows;
  } else {
    problems.push('report.json has no native_targets');
  }

  // Charts: each rendered and not blank.
  // A run that adapted the joint spec to its patient shows a row per bone of the adaptation.
  if (report.adaptation) {
    const rows = await page.$$eval('#adaptation tbody tr', (trs) => trs.map((tr) => tr.children[0].textContent));
    const bones = Object.keys(report.adaptation.bones);
    if (JSON.stringify(rows) !== JSON.stringify(bones)) problems.push('adaptation: rows ' + JSON.stringify(rows) + ', report.json has ' + JSON.stringify(bones));
    summary.adaptation_rows = rows.length;
  }

  const charts = await page.$$eval('.chart', (els) => els.map((e) => e.id));
  summary.charts = charts.length;
  for (const id of charts) {
    const shot = await page.locator('#' + id).screenshot({ path: path.join(shotsDir, id + '.png') });
    const ink = await coverage(page, shot, null, 0);
    if (!(ink > 0.01)) problems.push(id + ': blank (' + (ink * 100).toFixed(2) + ' % ink)');
  }
  const rendered = Number(await page.getAttribute('body', 'data-rendered'));
  if (rendered !== charts.length + 1) problems.push('plots rendered: ' + rendered + ', expected ' + (charts.length + 1));

  // The 3D view: bones drawn (their colour), the motion moves them, the implanted joint shows
  // the implant's grey.
  const scene = page.locator('#view3d-plot');
  await scene.scrollIntoViewIfNeeded();
  const first = await scene.screenshot({ path: path.join(shotsDir, 'scene_native_first.png') });
  const bone = await coverage(page, first, [217, 203, 176], 60);
  if (!(bone > 0.01)) problems.push('3D view: bones cover ' + (bone * 100).toFixed(2) + ' % of it');
  const last = await page.locator('#frame').getAttribute('max');
  await page.locator('#frame').fill(last);
  await page.waitForFunction((n) => document.getElementById('frame-label').textContent.includes('(' + (Number(n) + 1) + '/'), last);
  await page.waitForTimeout(500);
  const moved = await scene.screenshot({ path: path.join(shotsDir, 'scene_native_last.png') });
  if (Buffer.compare(first, moved) === 0) problems.push('3D view: the last frame looks like the first');
  await page.selectOption('#motion', 'implanted');
  await page.waitForTimeout(800);
  const implanted = await scene.screenshot({ path: path.join(shotsDir, 'scene_implanted_last.png') });
  summary.scene_bone = bone;
  summary.scene_implant = await coverage(page, implanted, [140, 150, 163], 30);
  if (!(summary.scene_implant > 0.0005)) problems.push('3D view: no implant grey in the implanted joint (' + summary.scene_implant + ')');
  await page.click('#play');
  await page.waitForTimeout(400);
  const playing = await page.locator('#play').textContent();
  if (playing !== 'pause') problems.push('3D view: play did not start (button reads ' + playing + ')');
  await page.click('#play');

  await browser.close();
  summary.problems = problems;
  console.log(JSON.stringify(summary, null, 1));
  process.exit(problems.length ? 1 : 0);
})().catch((e) => {
  console.error('report check failed to run: ' + (e && e.stack ? e.stack : e));
  process.exit(1);
});
