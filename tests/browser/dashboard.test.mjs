#!/usr/bin/env node
// Issue 9, the web dashboard in headless Chromium (Debian's chromium, driven
// by playwright-core): the page loads with no console errors, anchors appear
// within 3 s of start on the simulated kitchen, the map moves when objects
// move (cross-checked against /api/v1/anchors), the sentence form posts and
// shows the episode (and a refusal), the camera view has boxes, the page fits
// a phone, and it notices when the daemon goes away (then still no uncaught
// exception, and no console error but network failures). No console message
// may name the Content Security Policy. Screenshots are saved as artifacts. It codes against the page contract only (ids and data-*
// attributes; README.md, "The dashboard").
//
//   node dashboard.test.mjs --anchord BIN --web-root DIR [--models DIR] \
//        --prefix NPM_PREFIX --artifacts DIR        starts its own daemon
//   node dashboard.test.mjs --url http://127.0.0.1:PORT/ --prefix ... --artifacts ...
//                                                    a daemon that runs already
//
// Exit 0 pass, 1 fail, 77 skip: only when Chromium or playwright-core is not
// installed (deploy/install-deps and the browser_setup test install them).
import { spawn } from 'node:child_process';
import fs from 'node:fs';
import { createRequire } from 'node:module';
import os from 'node:os';
import path from 'node:path';

const args = parseArgs(process.argv.slice(2));
const chromiumPath = args.chromium ?? '/usr/bin/chromium';
const artifacts = path.resolve(args.artifacts ?? path.join(os.tmpdir(), 'anchord-browser-artifacts'));
const started = Date.now();
const since = () => `${((Date.now() - started) / 1000).toFixed(1)} s`;
const step = (s) => console.log(`== [${since()}] ${s}`);

function parseArgs(argv) {
  const out = {};
  for (let i = 0; i < argv.length; i += 2) {
    if (!argv[i].startsWith('--') || i + 1 >= argv.length) usage(`bad argument '${argv[i]}'`);
    out[argv[i].slice(2).replace(/-([a-z])/g, (_, c) => c.toUpperCase())] = argv[i + 1];
  }
  if (!out.url && !out.anchord) usage('give --url or --anchord');
  return out;
}
function usage(msg) {
  console.error(`dashboard.test.mjs: ${msg}\nusage: node dashboard.test.mjs (--anchord BIN --web-root DIR [--models DIR] | --url URL) ` +
                '[--prefix NPM_PREFIX] [--artifacts DIR] [--chromium PATH] [--source SOURCE]');
  process.exit(2);
}
function skip(msg) {
  console.log(`SKIP: ${msg}`);
  process.exit(77);
}
class Failure extends Error {}
function check(cond, msg) {
  if (!cond) throw new Failure(msg);
}
const sleep = (ms) => new Promise((r) => setTimeout(r, ms));

// --- what is installed -------------------------------------------------------
if (!fs.existsSync(chromiumPath))
  skip(`${chromiumPath} is absent: Debian's chromium package could not be installed (deploy/install-deps warns why)`);
let chromium;
try {
  const prefix = path.resolve(args.prefix ?? path.dirname(new URL(import.meta.url).pathname));
  ({ chromium } = createRequire(path.join(prefix, 'package.json'))('playwright-core'));
} catch (e) {
  skip(`playwright-core is not installed under ${args.prefix ?? 'tests/browser'} (the browser_setup test installs it with npm ci): ${e.message.split('\n')[0]}`);
}

// --- the daemon ----------------------------------------------------------------
let daemon = null;  // {proc, log, dir, spawnedAt, servingAt}
let tempDir = null;  // the daemon's data folder: removed on every exit (cleanupSync)
function startDaemon() {
  const dir = (tempDir = fs.mkdtempSync(path.join(os.tmpdir(), 'anchord-browser-')));
  // Any cached built-in classifier (builtin_classifier-<version>.json).
  const cached = args.models && fs.existsSync(args.models) &&
    fs.readdirSync(args.models).some((f) => /^builtin_classifier-.+\.json$/.test(f));
  if (cached) fs.cpSync(args.models, path.join(dir, 'models'), { recursive: true });
  else console.log('note: no cached classifier (--models); anchord trains it first (about 30 s)');
  const flags = ['serve', '--port', '0', '--conceptnet-offline', '--source', args.source ?? 'sim:stir,pour',
                 '--data-dir', dir, '--actions', 'none', '--web-root', path.resolve(args.webRoot ?? 'web')];
  console.log(`$ ${args.anchord} ${flags.join(' ')}`);
  const proc = spawn(args.anchord, flags, { stdio: ['ignore', 'pipe', 'pipe'] });
  const d = { proc, log: '', dir, spawnedAt: Date.now(), servingAt: null, url: null, exited: null };
  const take = (chunk) => {
    d.log += chunk;
    const m = !d.url && d.log.match(/serving (http:\/\/127\.0\.0\.1:\d+\/)/);
    if (m) { d.url = m[1]; d.servingAt = Date.now(); }
  };
  proc.stdout.setEncoding('utf8').on('data', take);
  proc.stderr.setEncoding('utf8').on('data', take);
  proc.on('exit', (code, signal) => { d.exited = { code, signal }; });
  proc.on('error', (e) => { d.exited = { error: e.message }; });  // could not start (ENOENT, EACCES)
  return d;
}
async function waitServing(d, ms) {
  for (const end = Date.now() + ms; Date.now() < end; await sleep(20)) {
    if (d.url) return;
    check(!d.exited, `anchord exited (${JSON.stringify(d.exited)}) before serving:\n${d.log}`);
  }
  throw new Failure(`anchord did not log 'serving http://...' within ${ms / 1000} s:\n${d.log}`);
}
function stopDaemon() {
  if (daemon && !daemon.exited) daemon.proc.kill('SIGTERM');
}
// Synchronous, for 'exit' and the signal handlers: kill the daemon if it
// still runs and remove its data folder.
function cleanupSync() {
  if (daemon && !daemon.exited) {
    try { daemon.proc.kill('SIGKILL'); } catch { /* gone */ }
  }
  if (tempDir) {
    try { fs.rmSync(tempDir, { recursive: true, force: true }); } catch { /* best effort */ }
    tempDir = null;
  }
}
process.on('exit', cleanupSync);
for (const signal of ['SIGINT', 'SIGTERM']) {
  process.on(signal, () => {
    console.log(`FAIL: interrupted by ${signal}`);
    cleanupSync();
    process.exit(1);
  });
}

// --- REST, from the test's side --------------------------------------------------
let base;
async function api(p, init) {
  const r = await fetch(new URL(`api/v1/${p}`, base), init);
  const body = await r.json();
  return { status: r.status, body };
}
async function anchorsById() {
  const { status, body } = await api('anchors');
  check(status === 200, `GET /api/v1/anchors answered ${status}`);
  return new Map(body.anchors.map((a) => [a.anchor_id, a]));
}

// Distance between two camera-frame positions on the table plane (the map's
// plane): with the table [a,b,c,d] (unit normal), the 3-D distance less its
// component along the normal; before a table is known the page maps (x, z).
function planar(p, q, table) {
  const dx = p.x - q.x, dy = p.y - q.y, dz = p.z - q.z;
  if (!table) return Math.hypot(dx, dz);
  const [a, b, c] = table;
  const n = Math.hypot(a, b, c);
  const along = (a * dx + b * dy + c * dz) / n;
  return Math.sqrt(Math.max(0, dx * dx + dy * dy + dz * dz - along * along));
}
const dist3 = (p, q) => Math.hypot(p.x - q.x, p.y - q.y, p.z - q.z);

// Sentences the simulated kitchen's pairs can be labelled with (the lexicon
// says a category with spaces for underscores).
const SENTENCES = [
  { action: 'stir', categories: ['wooden_spoon', 'soup_bowl'], text: 'I am stirring the soup bowl with the wooden spoon' },
  { action: 'pour', categories: ['beer_bottle', 'coffee_mug'], text: 'I am pouring the beer bottle into the coffee mug' },
];

// --- the test ----------------------------------------------------------------------
let browser = null;
let page = null;
const consoleErrors = [];  // {where, phase, kind (console|pageerror), text, url}
const cspMessages = [];    // console messages of any level naming the Content Security Policy
let phase = 'load';
let allowedInPhase = null;  // phase -> predicate for expected browser-logged errors

async function run() {
  fs.mkdirSync(artifacts, { recursive: true });
  step(`launch ${chromiumPath}`);
  browser = await chromium.launch({
    executablePath: chromiumPath,
    headless: true,
    // As documented for this machine: no sandbox as root, and none of
    // Chromium's own network traffic (this machine reaches no other host).
    args: ['--no-sandbox', '--disable-gpu', '--disable-quic', '--no-first-run', '--disable-background-networking',
           '--disable-component-update', '--disable-sync'],
  });
  console.log(`chromium ${browser.version()}`);

  // The pages come first, so that the page opens as soon as the daemon serves.
  const context = await browser.newContext({ viewport: { width: 1280, height: 800 } });
  page = await context.newPage();
  watchConsole(page, 'desktop');
  const probe = await context.newPage();

  if (args.anchord) {
    step('start anchord on the simulated kitchen');
    daemon = startDaemon();
    await waitServing(daemon, args.models ? 30000 : 120000);
    base = daemon.url;
  } else {
    base = new URL(args.url).href;
  }

  // (b) anchors within 3 s.
  const navAt = Date.now();
  if (daemon) console.log(`serving ${base} ${(daemon.servingAt - daemon.spawnedAt) / 1000} s after its launch`);
  step(`open ${base}`);
  await page.goto(base, { waitUntil: 'domcontentloaded' });
  try {
    await page.waitForSelector('#anchors [data-anchor-id]', { timeout: Math.max(1, 3000 - (Date.now() - navAt)) });
  } catch {
    throw new Failure(`no anchor row (#anchors [data-anchor-id]) within 3 s of opening the page; #conn is ` +
                      `${await page.getAttribute('#conn', 'data-state').catch(() => 'absent')}`);
  }
  const firstRowAt = Date.now();
  const fromNav = (firstRowAt - navAt) / 1000;
  const fromStart = daemon ? (firstRowAt - daemon.servingAt) / 1000 : null;
  console.log(`first anchor row ${fromNav.toFixed(2)} s after opening the page` +
              (daemon ? `, ${fromStart.toFixed(2)} s after the daemon started serving ` +
                        `(${((firstRowAt - daemon.spawnedAt) / 1000).toFixed(2)} s after its launch)` : ''));
  check(fromNav <= 3, `first anchor row ${fromNav} s after opening the page (limit 3 s)`);
  if (daemon) check(fromStart <= 3, `first anchor row ${fromStart} s after the daemon started (limit 3 s)`);
  await page.waitForSelector('#conn[data-state=live]', { timeout: 3000 })
    .catch(async () => { throw new Failure(`#conn is not live: ${await page.getAttribute('#conn', 'data-state').catch(() => 'absent')}`); });
  const rows = await page.$$eval('#anchors [data-anchor-id]', (els) => els.map((e) => [e.dataset.anchorId, e.dataset.state]));
  const rest0 = await anchorsById();
  for (const [id, state] of rows) {
    check(rest0.has(id), `anchor row ${id} is not in /api/v1/anchors`);
    check(state === 'active' || state === 'lost', `anchor row ${id} has data-state='${state}' (active|lost)`);
  }
  console.log(`ok: ${rows.length} anchor rows, #conn live: ${rows.map((r) => r[0]).join(', ')}`);

  const health = (await api('health')).body;
  console.log(`daemon: ${health.source}, uptime ${health.uptime_s} s, source ${health.source_state}`);
  if (!daemon) console.log(`(a daemon of --url: the first row came about ${(health.uptime_s - (Date.now() - firstRowAt) / 1000).toFixed(1)} s after its start)`);

  // The table plane, as the page gets it (stats over the stream), from a
  // second page of the same origin that is not the dashboard.
  await probe.goto(new URL('api/v1/health', base).href);
  // It also keeps the latest frame stamp: the `t` of any message but stats
  // (snapshot, anchor.*, action.predicted), the clock of the sentence window.
  await probe.evaluate(() => {
    window.table = null;
    window.statsSeen = 0;
    window.frameT = null;
    window.streamed = new Map();  // anchor id -> [{at, p}]
    const ws = new WebSocket(`${location.origin.replace(/^http/, 'ws')}/api/v1/stream`);
    ws.onopen = () => ws.send(JSON.stringify({ type: 'subscribe', types: [
      'stats', 'anchor.acquired', 'anchor.reacquired', 'anchor.tracked', 'anchor.lost', 'anchor.deleted',
      'anchor.merged', 'anchor.relabelled', 'action.predicted'] }));
    ws.onmessage = (m) => {
      const j = JSON.parse(m.data);
      if (j.type === 'stats') { window.statsSeen++; if (j.table) window.table = j.table; }
      else if (typeof j.t === 'number' && j.t > 0) window.frameT = j.t;
      // Every position the stream sends, per anchor, when it arrived.
      const a = j.anchor;
      if (a && a.position && typeof j.anchor_id === 'string') {
        if (!window.streamed.has(j.anchor_id)) window.streamed.set(j.anchor_id, []);
        window.streamed.get(j.anchor_id).push({ at: Date.now(), p: a.position });
      }
    };
    window.streamedSince = (since) => {
      const out = {};
      for (const [id, list] of window.streamed) {
        while (list.length && list[0].at < since - 5000) list.shift();
        out[id] = list.filter((s) => s.at >= since).map((s) => s.p);
      }
      return out;
    };
  });

  // (e) the camera view.
  step('camera view');
  await page.waitForSelector('#camera-state[data-state=ok]', { timeout: 5000 })
    .catch(async () => { throw new Failure(`#camera-state is ${await page.getAttribute('#camera-state', 'data-state').catch(() => 'absent')}, ` +
                                           `not ok: ${await page.textContent('#camera-state').catch(() => '')}`); });
  check(await page.$('#camera'), 'no #camera element');
  await page.waitForSelector('#camera-boxes rect', { timeout: 3000 })
    .catch(() => { throw new Failure('no box (#camera-boxes rect) over the camera view within 3 s'); });
  const boxIds = await page.$$eval('#camera-boxes rect', (els) => els.map((e) => e.dataset.anchorId));
  const restNow = await anchorsById();
  check(boxIds.some((id) => restNow.has(id)), `no camera box names an anchor of /api/v1/anchors: ${JSON.stringify(boxIds)}`);
  console.log(`ok: camera ok, ${boxIds.length} boxes`);

  // (c) the map moves: sample the markers, between two REST reads, until an
  // object (not a hand) has moved >= 5 cm on the map (a still object's centroid
  // jitters by 1-2 cm as the hand occludes it). Every marker must be an
  // anchor, and the distances between markers must be the REST positions'
  // distances on the table plane: between two anchors that REST shows still
  // over the last LAG s, and between a still one and a moving one at one of
  // the moving one's REST positions, or of the positions the stream sent it,
  // of the last LAG s (the page draws the stream a little later than REST
  // answers, and throttles its drawing).
  step('the map moves with the objects');
  // The page projects onto the table once the first stats message brings
  // it ((x, z) before): start measuring after that switch, or it reads as motion.
  for (const end = Date.now() + 3000; Date.now() < end && !(await probe.evaluate(() => window.table)); await sleep(100));
  check(await probe.evaluate(() => window.table), 'no table plane in the stats messages within 3 s');
  await sleep(500);
  const LAG = 2000;
  const samples = [];
  const restLog = [];  // {at, byId}
  const firstSeen = new Map();
  const awayCount = new Map();  // marker id -> samples running >= 5 cm from where first seen
  const unknownSince = new Map();  // marker id -> when REST first lacked it
  let moved = null;
  const counts = { still: 0, moving: 0, movedAnchor: 0 };
  let worst = { err: 0 };
  const mapDist = (A, B) => Math.hypot(A.x - B.x, A.y - B.y);
  for (const end = Date.now() + 20000; Date.now() < end; await sleep(150)) {
    const before = await anchorsById();
    restLog.push({ at: Date.now(), byId: before });
    const markers = await page.$$eval('#map g.anchor', (els) => els.map((e) => ({
      id: e.dataset.anchorId, x: Number(e.dataset.x), y: Number(e.dataset.y), hasTrail: !!e.querySelector('polyline.trail') })));
    const after = await anchorsById();
    const at = Date.now();
    restLog.push({ at, byId: after });
    const table = await probe.evaluate(() => window.table);
    const streamed = await probe.evaluate((since) => window.streamedSince(since), at - LAG);
    samples.push({ at, markers });
    check(markers.length > 0, 'no anchor on the map (#map g.anchor)');
    for (const m of markers) {
      check(Number.isFinite(m.x) && Number.isFinite(m.y), `map marker ${m.id} has data-x/data-y '${m.x}', '${m.y}'`);
      // The page draws the stream a little after REST answers: an anchor
      // deleted (or acquired) just now may be on one and not yet the other.
      const a = after.get(m.id) ?? before.get(m.id);
      if (!a) {
        check(restLog.some((r) => r.at >= at - LAG && r.byId.has(m.id)) || (Date.now() - (unknownSince.get(m.id) ?? Date.now())) < LAG,
              `map marker ${m.id} is not in /api/v1/anchors, nor was it in the last 2 s`);
        if (!unknownSince.has(m.id)) unknownSince.set(m.id, at);
        continue;
      }
      unknownSince.delete(m.id);
      // Motion is measured from the first sample after LAG ms of REST reads,
      // where the distances below hold the markers to REST: in one run the
      // page, just loaded, still drew the spoon where it was acquired 22 cm
      // away while REST had it at the bowl (a motion REST never saw).
      if (restLog[0].at > at - LAG) continue;
      if (!firstSeen.has(m.id)) firstSeen.set(m.id, { ...m, at, rest: a.position });
      const f = firstSeen.get(m.id);
      const d = Math.hypot(m.x - f.x, m.y - f.y);
      // Moved: 5 cm away in two samples running, not a one-frame jump of the anchor.
      awayCount.set(m.id, d >= 0.05 ? (awayCount.get(m.id) ?? 0) + 1 : 0);
      if (a.category !== 'hand' && awayCount.get(m.id) >= 2 && !moved)
        moved = { id: m.id, category: a.category, d, seconds: (at - f.at) / 1000, firstAt: f.at, restNow: a.position };
    }
    // REST positions of the last LAG ms, per anchor; still = within 5 mm.
    const recent = restLog.filter((r) => r.at >= at - LAG);
    if (restLog[0].at > at - LAG) continue;  // not LAG ms of REST yet
    const track = (id) => recent.map((r) => r.byId.get(id)?.position).filter(Boolean);
    const isStill = (ps) => ps.length === recent.length && ps.every((p) => dist3(p, ps[0]) < 0.005);
    const here = markers.map((m) => ({ ...m, track: track(m.id) })).filter((m) => m.track.length > 0);
    for (const A of here) {
      for (const B of here) {
        const [sA, sB] = [isStill(A.track), isStill(B.track)];
        if (A === B || !sB || (sA && A.id > B.id)) continue;  // B is a still reference; still pairs once
        const got = mapDist(A, B);
        const expected = (sA ? [A.track.at(-1)] : A.track).map((p) => planar(p, B.track.at(-1), table));
        // A moving anchor may be drawn at a position no REST read answered:
        // one between two reads, or a one-frame jump (a 30 s run of this
        // scene had the spoon's anchor jump 14-16 cm for one frame and back,
        // twice). So it matches either a position the stream sent it in the
        // last LAG ms (as the probe page received them), or REST's positions
        // within its largest step between consecutive reads (a hand moves
        // ~5 cm in one).
        const sent = sA ? [] : (streamed[A.id] ?? []).map((p) => planar(p, B.track.at(-1), table));
        const nearest = (list) => list.reduce((x, y) => (Math.abs(got - y) < Math.abs(got - x) ? y : x), Infinity);
        let step = 0;
        for (let i = 1; !sA && i < expected.length; ++i) step = Math.max(step, Math.abs(expected[i] - expected[i - 1]));
        const best = nearest(expected), fromStream = nearest(sent);
        const err = Math.abs(got - best), streamErr = Math.abs(got - fromStream);
        const tolerance = 0.02 + step;
        const onStream = streamErr <= 0.02;
        const excess = onStream ? streamErr : err - step;
        if (excess > worst.err) worst = { err: excess, a: A.id, b: B.id };
        check(onStream || err <= tolerance, `map distance ${A.id}-${B.id} is ${got.toFixed(3)} m; the REST positions' on the ` +
                           `${table ? 'table plane' : '(x, z) plane'} ${sA ? 'is' : 'was at best, over the last 2 s,'} ${best.toFixed(3)} m ` +
                           `(tolerance ${tolerance.toFixed(3)}; ${A.id} ${sA ? 'still' : 'moving'}, ${B.id} still)` +
                           (sA ? '' : `; the stream's ${sent.length} positions of ${A.id} in that time at best ${fromStream.toFixed(3)} m`));
        if (sA) counts.still++; else counts.moving++;
        if (moved && A.id === moved.id) counts.movedAnchor++;
      }
    }
    if (moved && counts.still > 0 && counts.movedAnchor > 0) break;
  }
  check(moved, `no object (other than a hand) moved 5 cm on the map in ${samples.length} samples over 20 s`);
  check(counts.still > 0, 'no two still anchors on the map with REST positions: no distance to compare');
  check(counts.movedAnchor > 0, `the moving ${moved.id} was never compared with a still anchor`);
  // REST must have seen that motion too: over the same samples and the LAG
  // before them, since the page draws the stream later than REST answers (on
  // a loaded machine up to about 2 s: a clean clone once had the spoon reach
  // the bowl in REST before the first sample, and on the map after it).
  const restMoved = Math.max(0, ...restLog.filter((r) => r.at >= moved.firstAt - LAG && r.byId.has(moved.id))
    .map((r) => r.byId.get(moved.id).position).filter(Boolean).map((p) => dist3(p, moved.restNow)));
  check(restMoved >= 0.025, `${moved.id} moved ${moved.d.toFixed(3)} m on the map but ${restMoved.toFixed(3)} m in /api/v1/anchors`);
  const table = await probe.evaluate(() => window.table);
  const trails = samples.at(-1).markers.filter((m) => m.hasTrail).length;
  console.log(`ok: ${moved.id} (${moved.category}) moved ${(moved.d * 100).toFixed(1)} cm on the map in ${moved.seconds.toFixed(1)} s ` +
              `(${(restMoved * 100).toFixed(1)} cm in /api/v1/anchors); ${samples.length} samples; map distances match REST or the stream on the ` +
              `${table ? 'table plane' : '(x, z) plane (no table yet)'} for ${counts.still} still pairs and ${counts.moving} ` +
              `moving-to-still pairs (worst ${(worst.err * 100).toFixed(1)} cm, ${worst.a}-${worst.b}); ` +
              `${trails} of ${samples.at(-1).markers.length} markers have a trail`);

  // (d) the sentence form.
  step('label what happened with the sentence form');
  const present = new Set([...(await anchorsById()).values()].filter((a) => a.state === 'active').map((a) => a.category));
  const sentence = SENTENCES.find((s) => s.categories.every((c) => present.has(c)));
  check(sentence, `no labelling sentence fits the active categories ${[...present].join(', ')}`);
  const defaults = [await page.inputValue('#sentence-from'), await page.inputValue('#sentence-to')];
  check(Number(defaults[0]) === 30 && Number(defaults[1]) === 0 && defaults[1] !== '',
        `#sentence-from/#sentence-to default to '${defaults[0]}'/'${defaults[1]}', not 30 s ago to now (30, 0)`);
  const episodesBefore = (await api('episodes')).body.episodes;
  await page.fill('#sentence-text', sentence.text);
  // The latest frame t just before and just after the click (the page reads
  // its "now" in between, when the form submits).
  const frameBefore = await probe.evaluate(() => window.frameT);
  check(Number.isFinite(frameBefore), 'the probe saw no frame message (no t) on the stream');
  await page.click('#sentence-submit');
  const frameAfter = await probe.evaluate(() => window.frameT);
  phase = 'sentence';
  await page.waitForSelector('#sentence-result[data-state=ok], #sentence-result[data-state=error]', { timeout: 5000 })
    .catch(() => { throw new Failure('#sentence-result shows no data-state=ok|error within 5 s of submitting'); });
  const result = await page.$eval('#sentence-result', (e) => ({ state: e.dataset.state, text: e.textContent }));
  check(result.state === 'ok', `'${sentence.text}' was refused: ${result.text}`);
  const episodesAfter = (await api('episodes')).body.episodes;
  const added = episodesAfter.filter((e) => !episodesBefore.some((b) => b.episode_id === e.episode_id));
  check(added.length === 1, `the sentence stored ${added.length} episodes (want 1): ${JSON.stringify(added)}`);
  const episode = added[0];
  check(episode.text === sentence.text && episode.action === sentence.action,
        `the stored episode is not the sentence's: ${JSON.stringify(episode)}`);
  for (const c of sentence.categories)
    check(episode.anchors.some((a) => a.category === c), `the episode binds no ${c}: ${JSON.stringify(episode.anchors)}`);
  check(new RegExp(`\\b${episode.episode_id}\\b`).test(result.text),
        `#sentence-result does not show the episode id ${episode.episode_id}: '${result.text}'`);
  for (const a of episode.anchors)
    check(result.text.includes(a.anchor_id), `#sentence-result does not show the binding ${a.anchor_id}: '${result.text}'`);
  // The window is on the daemon's frame clock: "now" is the latest frame t.
  const off = episode.to < frameBefore ? episode.to - frameBefore : episode.to > frameAfter ? episode.to - frameAfter : 0;
  check(Math.abs(off) <= 1.0,
        `the episode's to ${episode.to} is ${off.toFixed(3)} s off the latest frame t at submit ` +
        `(${frameBefore} before the click, ${frameAfter} after; limit 1 s)`);
  check(Math.abs(episode.to - episode.from - 30) <= 0.5,
        `the episode's window is ${(episode.to - episode.from).toFixed(3)} s (from ${episode.from} to ${episode.to}), not 30 s`);
  console.log(`ok: the window ends ${off.toFixed(3)} s off the latest frame t at submit (${(episode.to - frameBefore).toFixed(3)} s ` +
              `after it before the click, ${(episode.to - frameAfter).toFixed(3)} s after it after the click) and spans ` +
              `${(episode.to - episode.from).toFixed(3)} s`);
  console.log(`ok: episode ${episode.episode_id} (${episode.action}: ${episode.anchors.map((a) => a.anchor_id).join(', ')}) ` +
              `stored; the page shows '${result.text.trim().replace(/\s+/g, ' ')}'`);

  step('a sentence the daemon cannot read is refused with its message');
  const refused = 'I am juggling the lemon';
  phase = 'refusal';
  // Chromium itself logs a failed fetch as a console error; that one is expected.
  allowedInPhase = { refusal: (e) => /status of 4\d\d/.test(e.text) && /\/api\/v1\/sentences/.test(`${e.url} ${e.text}`) };
  await page.fill('#sentence-text', refused);
  await page.click('#sentence-submit');
  await page.waitForSelector('#sentence-result[data-state=error]', { timeout: 5000 })
    .catch(async () => { throw new Failure(`'${refused}': #sentence-result is ${await page.getAttribute('#sentence-result', 'data-state')}, ` +
                                           `not error, 5 s after submitting: ${await page.textContent('#sentence-result')}`); });
  const now = Date.now() / 1000;
  const direct = await api('sentences', { method: 'POST', headers: { 'Content-Type': 'application/json' },
                                          body: JSON.stringify({ text: refused, from: now - 30, to: now }) });
  check(direct.status === 422, `POST /api/v1/sentences '${refused}' answered ${direct.status}: ${JSON.stringify(direct.body)}`);
  const shown = await page.textContent('#sentence-result');
  check(shown.includes(direct.body.error.message), `#sentence-result '${shown}' does not show the server's message '${direct.body.error.message}'`);
  const field = direct.body.error.details?.field;
  check(!field || shown.includes(field), `#sentence-result '${shown}' does not name the field '${field}'`);
  check((await api('episodes')).body.episodes.length === episodesAfter.length, 'the refused sentence stored an episode');
  console.log(`ok: refused, the page shows '${shown.trim().replace(/\s+/g, ' ')}'`);
  phase = 'screens';

  // (g) screenshots, and the phone layout.
  step('screenshots');
  const desktopPng = path.join(artifacts, 'dashboard.png');
  await page.screenshot({ path: desktopPng, fullPage: true });
  console.log(`artifact: ${desktopPng}`);
  const phone = await browser.newContext({ viewport: { width: 375, height: 667 }, isMobile: true, hasTouch: true, deviceScaleFactor: 2 });
  const phonePage = await phone.newPage();
  watchConsole(phonePage, 'phone');
  await phonePage.goto(base, { waitUntil: 'domcontentloaded' });
  await phonePage.waitForSelector('#anchors [data-anchor-id]', { timeout: 5000 })
    .catch(() => { throw new Failure('no anchor row on the phone-size page within 5 s'); });
  await phonePage.waitForSelector('#conn[data-state=live]', { timeout: 3000 })
    .catch(() => { throw new Failure('#conn is not live on the phone-size page'); });
  await sleep(1000);
  const widths = await phonePage.evaluate(() => ({ scroll: document.documentElement.scrollWidth, client: document.documentElement.clientWidth }));
  const phonePng = path.join(artifacts, 'dashboard-phone.png');
  await phonePage.screenshot({ path: phonePng, fullPage: true });
  console.log(`artifact: ${phonePng}`);
  check(widths.scroll <= 375 + 1, `at 375x667 the page is ${widths.scroll} px wide (client ${widths.client}): it scrolls sideways`);
  console.log(`ok: at 375x667 the page is ${widths.scroll} px wide`);

  // (a) no console errors nor uncaught exceptions up to here.
  step('console');
  checkCsp();
  const unexpected = consoleErrors.filter((e) => !(allowedInPhase?.[e.phase]?.(e)));
  check(unexpected.length === 0, `${unexpected.length} console errors or uncaught exceptions:\n${summarize(unexpected)}`);
  console.log(`ok: no console errors (${consoleErrors.length - unexpected.length} expected: Chromium's log of the refused POST)`);

  // (f) the daemon goes away.
  if (daemon) {
    step('the daemon stops: the page says so');
    phase = 'down';  // from here Chromium logs the failed reconnects; not the page's errors
    const stoppedAt = Date.now();
    stopDaemon();
    await page.waitForSelector('#conn[data-state=down]', { timeout: 5000 })
      .catch(async () => { throw new Failure(`#conn is ${await page.getAttribute('#conn', 'data-state')} 5 s after the daemon stopped, not down`); });
    console.log(`ok: #conn down ${((Date.now() - stoppedAt) / 1000).toFixed(2)} s after SIGTERM: '${(await page.textContent('#conn')).trim()}'`);
    for (let i = 0; i < 100 && !daemon.exited; i++) await sleep(20);
    check(daemon.exited?.code === 0, `anchord did not exit 0 on SIGTERM: ${JSON.stringify(daemon.exited)}`);
    // Let the page retry a few times, then: no uncaught exception, and no
    // console error but Chromium's log of the failed reconnects.
    await sleep(2500);
    const downErrors = consoleErrors.filter((e) => e.phase === 'down' && (e.kind === 'pageerror' || !NETWORK_FAILURE.test(e.text)));
    check(downErrors.length === 0, `${downErrors.length} uncaught exceptions or non-network console errors with the daemon down:\n${summarize(downErrors)}`);
    const network = consoleErrors.filter((e) => e.phase === 'down').length;
    console.log(`ok: with the daemon down, no uncaught exception and no console error but ${network} network failures`);
  }
  checkCsp();
}

// What Chromium logs for a refused connection or a failed WebSocket: the
// only console errors expected while the daemon is down.
const NETWORK_FAILURE = /ERR_CONNECTION_REFUSED|net::ERR_|WebSocket connection to \S+ failed/;

function checkCsp() {
  check(cspMessages.length === 0, `${cspMessages.length} Content Security Policy messages:\n${summarize(cspMessages)}`);
}

// Each distinct message once, with how often, at most 20.
function summarize(errors) {
  const seen = new Map();
  for (const e of errors) {
    const key = `[${e.where}, ${e.phase}] ${e.text}${e.url ? ` (${e.url})` : ''}`;
    seen.set(key, (seen.get(key) ?? 0) + 1);
  }
  const lines = [...seen].slice(0, 20).map(([k, n]) => `  ${k}${n > 1 ? ` x${n}` : ''}`);
  if (seen.size > 20) lines.push(`  ... and ${seen.size - 20} more distinct messages`);
  return lines.join('\n');
}

function watchConsole(p, where) {
  p.on('console', (m) => {
    const entry = { where, phase, kind: 'console', text: m.text(), url: m.location()?.url ?? '' };
    if (/Content Security Policy/i.test(entry.text)) cspMessages.push(entry);
    if (m.type() === 'error') consoleErrors.push(entry);
  });
  p.on('pageerror', (e) => {
    consoleErrors.push({ where, phase, kind: 'pageerror', text: `uncaught: ${e.message}`, url: '' });
  });
}

let code = 0;
try {
  await run();
  console.log(`ok: the dashboard passed in ${since()}`);
} catch (e) {
  code = 1;
  console.log(`FAIL: ${e instanceof Failure ? e.message : e.stack}`);
  if (consoleErrors.length && !(e instanceof Failure && e.message.includes('console errors')))
    console.log(`console errors so far:\n${summarize(consoleErrors)}`);
  if (page && page.url() !== 'about:blank') {
    const png = path.join(artifacts, 'dashboard-failure.png');
    await page.screenshot({ path: png, fullPage: true }).then(() => console.log(`artifact: ${png}`), () => {});
  }
  if (daemon) console.log(`anchord log (last 40 lines):\n${daemon.log.split('\n').slice(-40).join('\n')}`);
} finally {
  stopDaemon();
  await browser?.close().catch(() => {});
  if (daemon) {
    for (let i = 0; i < 100 && !daemon.exited; i++) await sleep(20);
    if (!daemon.exited) daemon.proc.kill('SIGKILL');
  }
  cleanupSync();
}
process.exit(code);
