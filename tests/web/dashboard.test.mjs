// Browser tests of the dashboard (ctest label `web`): a real snowpiled with a
// temporary database and a real snowpile-web, both on free loopback ports,
// driven through Debian's chromium by playwright-core.
import { test, before, after } from 'node:test';
import assert from 'node:assert/strict';
import { spawn, execFileSync } from 'node:child_process';
import { mkdtempSync, mkdirSync, writeFileSync, rmSync } from 'node:fs';
import { tmpdir } from 'node:os';
import path from 'node:path';
import { chromium } from 'playwright-core';

const build = process.env.SNOWPILE_BUILD_DIR || path.resolve('../../build');
const artifacts = process.env.SNOWPILE_WEB_ARTIFACTS || path.join(build, 'tests', 'web-artifacts');
const cli = path.join(build, 'client', 'snowpile');
mkdirSync(artifacts, { recursive: true });

const tmp = mkdtempSync(path.join(tmpdir(), 'snowpile-web-'));
const children = [];
let daemon, web, tokenWeb, browser, page;
let watchedJob, sweepId, sweepJobs;
const TOKEN = 'web-test-token-5f1c';

// Starts a program that prints its address on its first line.
function start(cmd, args, pattern) {
  return new Promise((resolve, reject) => {
    const child = spawn(cmd, args, { stdio: ['ignore', 'pipe', 'pipe'] });
    children.push(child);
    let out = '', err = '';
    const timer = setTimeout(() => reject(new Error(`${cmd} printed no address: ${err}`)), 15000);
    child.stdout.on('data', (d) => {
      out += d;
      const m = out.match(pattern);
      if (m) { clearTimeout(timer); resolve({ child, port: Number(m[1]) }); }
    });
    child.stderr.on('data', (d) => { err += d; });
    child.on('exit', (code) => { clearTimeout(timer); if (code !== null && code !== 0) reject(new Error(`${cmd} exited ${code}: ${err}`)); });
  });
}

const snowpile = (...args) => execFileSync(cli, args, { encoding: 'utf8', env: { ...process.env, SNOWPILE_SERVER: `127.0.0.1:${daemon.port}` } });
const base = () => `http://127.0.0.1:${web.port}`;
async function getJson(url) { const r = await fetch(url); return r.json(); }
async function waitFor(what, predicate, timeoutMs) {
  const t0 = Date.now();
  for (;;) {
    const value = await predicate();
    if (value) return value;
    if (Date.now() - t0 > timeoutMs) throw new Error(`timed out waiting for ${what}`);
    await new Promise((r) => setTimeout(r, 250));
  }
}
const shot = (name) => page.screenshot({ path: path.join(artifacts, `${name}.png`), fullPage: true });

before(async () => {
  daemon = await start(path.join(build, 'server', 'app', 'snowpiled'),
    ['--listen', '127.0.0.1:0', '--db', path.join(tmp, 'web.db'), '--workers', '2', '--threads-per-job', '1', '--log-level', 'warn'],
    /listening on [^:]+:(\d+)/);
  web = await start(path.join(build, 'web', 'snowpile-web'),
    ['--listen', '127.0.0.1:0', '--server', `127.0.0.1:${daemon.port}`, '--poll-interval-s', '0.25'], /http:\/\/[^:]+:(\d+)\//);
  writeFileSync(path.join(tmp, 'token'), `${TOKEN}\n`);
  tokenWeb = await start(path.join(build, 'web', 'snowpile-web'),
    ['--listen', '127.0.0.1:0', '--server', `127.0.0.1:${daemon.port}`, '--token-file', path.join(tmp, 'token')], /http:\/\/[^:]+:(\d+)\//);
  // One pile to watch, then a work-of-adhesion sweep of short ones. The watched pile is
  // quick's scene at full stiffness: its pour takes minutes of wall time where quick's
  // own takes seconds, so no machine is fast enough to finish it before the page looks
  // (at E/1000 it once did: the bar read 1 from the start). Its test cancels it.
  watchedJob = Number(snowpile('submit', '--preset', 'quick', '--set', 'repose.numerics.youngs_modulus_scale=1',
    '--set', 'repose.stop.max_time_s=0.25', '--json').match(/"job_id":\s*"?(\d+)/)[1]);
  const sweep = JSON.parse(snowpile('sweep', '--preset', 'quick', '--set', 'repose.stop.max_time_s=0.2',
    '--axis', 'repose.interactions[0].work_of_adhesion_j_m2=0.05,0.218,0.436', '--json'));
  sweepId = Number(sweep.sweep_id);
  sweepJobs = sweep.job_ids.map(Number);
  browser = await chromium.launch({
    executablePath: process.env.CHROMIUM || '/usr/bin/chromium',
    headless: true,
    args: ['--no-sandbox', '--disable-background-networking', '--disable-gpu', '--disable-component-update', '--disable-sync', '--no-first-run'],
  });
  page = await browser.newPage({ viewport: { width: 1280, height: 900 } });
});

after(async () => {
  if (browser) await browser.close();
  for (const c of children) c.kill('SIGTERM');
  rmSync(tmp, { recursive: true, force: true });
});

test('the jobs table lists the submitted jobs', async () => {
  await page.goto(`${base()}/#/`);
  await page.waitForFunction((n) => document.querySelectorAll('#jobs-table tbody tr').length === n, 1 + sweepJobs.length);
  const ids = await page.$$eval('#jobs-table tbody tr', (rows) => rows.map((r) => Number(r.dataset.jobId)));
  assert.deepEqual(ids.sort((a, b) => a - b), [watchedJob, ...sweepJobs].sort((a, b) => a - b));
  const params = await page.textContent(`#jobs-table tr[data-job-id="${sweepJobs[1]}"] .params`);
  assert.match(params, /work_of_adhesion_j_m2 = 0\.218/);
  await shot('jobs-table');
});

test("a running job's progress bar advances without a reload", async () => {
  await page.goto(`${base()}/#/`);
  await page.evaluate(() => { window.__not_reloaded = true; });
  const bar = `#jobs-table tr[data-job-id="${watchedJob}"] [role=progressbar]`;
  const value = () => page.$eval(bar, (b) => Number(b.getAttribute('aria-valuenow'))).catch(() => 0);
  const first = await waitFor('the job to report progress', async () => {
    const v = await value();
    return v > 0 && v < 0.9 ? v : 0;
  }, 120000).catch(async (e) => {
    // Say whether the job had not started, or had finished before the page looked
    // (this wait once timed out on a loaded machine, and the log said no more).
    const job = await getJson(`${base()}/api/jobs/${watchedJob}`).catch(() => ({}));
    throw new Error(`${e.message}: the bar read ${await value()}; the job: ${JSON.stringify({ state: job.state, simulated_time_s: job.progress?.simulated_time_s })}`);
  });
  const later = await waitFor('the bar to move', async () => { const v = await value(); return v > first ? v : 0; }, 60000);
  assert.ok(later > first);
  assert.equal(await page.evaluate(() => window.__not_reloaded), true, 'the page was reloaded');
  await shot('progress-advancing');
  snowpile('cancel', String(watchedJob));
  await waitFor('the watched job to be cancelled', async () => (await getJson(`${base()}/api/jobs/${watchedJob}`)).state === 'CANCELLED', 30000);
});

test("a finished sweep's chart has one point per job, beside table 4.2", async () => {
  await waitFor('the sweep to finish', async () => {
    const s = await getJson(`${base()}/api/sweeps/${sweepId}`);
    return s.rows.every((r) => r.state === 'SUCCEEDED');
  }, 300000);
  await page.goto(`${base()}/#/sweep/${sweepId}`);
  await page.waitForSelector('#sweep-chart circle.job-point');
  assert.equal(await page.locator('#sweep-chart circle.job-point').count(), sweepJobs.length);
  assert.equal(await page.locator('#sweep-chart circle.reference-point').count(), 5);
  const csv = await (await fetch(`${base()}/api/sweeps/${sweepId}.csv`)).text();
  assert.equal(csv.trim().split('\n').length, 1 + sweepJobs.length);
  assert.match(csv.split('\n')[0], /work_of_adhesion_j_m2/);
  await shot('sweep-chart');
});

test('the job page shows the profile chart and the angle', async () => {
  const finishedJob = sweepJobs[1];
  const job = await waitFor('a sweep job to finish', async () => {
    const j = await getJson(`${base()}/api/jobs/${finishedJob}`);
    return j.state === 'SUCCEEDED' ? j : null;
  }, 300000);
  const repose = job.result.repose;
  assert.ok(repose.profile.length > 0, 'the pile has a profile');
  await page.goto(`${base()}/#/job/${finishedJob}`);
  await page.waitForSelector('#profile-chart circle.point');
  // Its last progress in words, as the daemon stored it, its step count included.
  assert.ok(Number(job.progress.steps) > 0, `the stored progress counts steps: ${JSON.stringify(job.progress)}`);
  const words = await page.textContent('#job-progress-text');
  const count = (n) => Number(n).toLocaleString('en');
  assert.match(words, new RegExp(`t = [0-9.]+ s · ${count(job.progress.steps)} steps · ${count(job.progress.particles)} particles`));
  // And the pile's height, which says how near its hopper a column stands.
  assert.ok(job.progress.pile_height_m > 0, `the stored progress has the pile's height: ${JSON.stringify(job.progress)}`);
  assert.match(words, / · pile [0-9.e+-]+ g, [0-9.]+ mm high$/);
  const angleText = await page.textContent('#angle');
  assert.equal(angleText, `${repose.angle_of_repose_deg.toFixed(1)} ± ${repose.angle_of_repose_std_deg.toFixed(1)}°`);
  assert.equal(await page.locator('#profile-chart .profile-points circle').count(), repose.profile.length);
  assert.equal(await page.locator('#profile-chart .flank-fit path').count(), 1);
  await page.waitForSelector('#side-view .particles circle');
  assert.ok(await page.locator('#side-view .particles circle').count() > 0);
  assert.ok(await page.locator('#history-chart .history path').count() === 1, 'pile mass history drawn');
  // Its height under the hopper's outlet, a line at the spec's fall height.
  assert.equal(await page.locator('#height-chart .pile-height path').count(), 1, 'pile height history drawn');
  assert.equal(await page.locator('#height-chart .hopper-outlet path').count(), 1, 'the hopper outlet drawn');
  // Where its wall time went: a row a section and one for the contact loop, a
  // part of force shown under it, the shares as the stored result gives them.
  const times = job.result.stats.time_breakdown;
  assert.equal(await page.locator('#time-table tr').count(), 7);
  const forceShare = await page.textContent('#time-table tr[data-section="force"] .share');
  assert.equal(forceShare, `${((100 * times.force_s) / times.wall_s).toFixed(1)}%`);
  // The rows' names and what each holds are result.proto's time_section options,
  // as the gateway gives them and the CLI prints them, in their order.
  const { time_sections: sections } = await getJson(`${base()}/api/info`);
  assert.deepEqual(await page.locator('#time-table tr').evaluateAll((rows) => rows.map((r) => r.dataset.section)),
    sections.map((s) => s.name));
  assert.equal(await page.textContent('#time-table tr[data-section="neighbor"] td.muted'),
    sections.find((s) => s.field === 'neighbor_s').holds);
  const contactRow = page.locator('#time-table tr[data-section="force"] + tr');
  assert.equal(await contactRow.getAttribute('data-section'), 'contacts');
  assert.equal(await contactRow.getAttribute('class'), 'part');
  assert.equal(await contactRow.locator('.share').textContent(), `${((100 * times.contacts_s) / times.wall_s).toFixed(1)}%`);
  await shot('job-page');
});

test('numbers in a URL that no field can hold are refused with 400, naming the field and its range', async () => {
  const cases = [
    ['/api/jobs/99999999999999999999', /^job_id = '99999999999999999999' is not a whole number in \[0, 9223372036854775807\]$/],
    ['/api/sweeps/99999999999999999999.csv', /^sweep_id = '99999999999999999999' is not a whole number in \[0, 9223372036854775807\]$/],
    ['/api/jobs?page_size=99999999999', /^page_size = '99999999999' is not a whole number in \[-2147483648, 2147483647\]$/],
    ['/api/jobs?after=1e3', /^after = '1e3' is not a whole number/],
    ['/api/jobs/1/particles?max=-1', /^max = '-1' is not a whole number in \[0, 4294967295\] \(particles\)$/],
  ];
  for (const [path, message] of cases) {
    const r = await fetch(`${base()}${path}`);
    assert.equal(r.status, 400, path);
    assert.match((await r.json()).error, message, path);
  }
  // In range, the daemon answers with its own limits.
  const r = await fetch(`${base()}/api/jobs?page_size=-3`);
  assert.equal(r.status, 400);
  assert.match((await r.json()).error, /^page_size = -3 is out of range: allowed \[0, 10000\]/);
});

test('without a token, requests that change state are refused with 403', async () => {
  const before = (await getJson(`${base()}/api/jobs`)).jobs.length;
  const spec = JSON.parse(snowpile('run', 'impact', '--print-spec'));
  const results = await page.evaluate(async (spec) => {
    const post = (url, body) => fetch(url, { method: 'POST', headers: { 'Content-Type': 'application/json' }, body: JSON.stringify(body) }).then((r) => r.status);
    return [await post('/api/jobs', { spec }), await post('/api/jobs/1/cancel', {}), await post('/api/sweeps', { base: spec }),
      await fetch('/api/jobs/1', { method: 'DELETE' }).then((r) => r.status)];
  }, spec);
  assert.deepEqual(results, [403, 403, 403, 403]);
  assert.equal((await getJson(`${base()}/api/jobs`)).jobs.length, before, 'nothing was submitted');
});

test('/api/info is JSON whatever daemon address the operator gave', async () => {
  // The gateway dials lazily, so an address that reaches nothing still serves /api/info.
  const server = 'dns:///no"such\\host:1';
  const odd = await start(path.join(build, 'web', 'snowpile-web'),
    ['--listen', '127.0.0.1:0', '--server', server], /http:\/\/[^:]+:(\d+)\//);
  const info = await getJson(`http://127.0.0.1:${odd.port}/api/info`);
  assert.equal(info.server, server);
  assert.equal(info.read_only, true);
});

test('with a token, only a caller presenting it may change state, and the browser is never sent it', async () => {
  const url = `http://127.0.0.1:${tokenWeb.port}`;
  const spec = JSON.parse(snowpile('run', 'impact', '--print-spec'));
  const submit = (auth) => fetch(`${url}/api/jobs`, { method: 'POST', headers: { 'Content-Type': 'application/json', ...(auth ? { Authorization: auth } : {}) }, body: JSON.stringify({ spec }) });
  assert.equal((await submit(null)).status, 403);
  assert.equal((await submit('Bearer wrong-token')).status, 403);
  const ok = await submit(`Bearer ${TOKEN}`);
  assert.equal(ok.status, 200);
  assert.ok(Number((await ok.json()).job_id) > 0);
  for (const p of ['/', '/app.js', '/api/info', '/api/jobs']) {
    assert.ok(!(await (await fetch(url + p)).text()).includes(TOKEN), `${p} exposes the token`);
  }
});
