// The replay page in a real browser: `spotdog eval --replay` writes it, chromium opens it
// from the file (offline), the slider moves the robot, and the page logs no error.
import { test } from 'node:test';
import assert from 'node:assert/strict';
import { execFileSync } from 'node:child_process';
import { mkdtempSync, statSync, writeFileSync } from 'node:fs';
import { tmpdir } from 'node:os';
import { join } from 'node:path';
import { pathToFileURL } from 'node:url';
import { around, launch, newPage, shots, spotdog } from './common.mjs';

test('the replay page shows the walk and the slider moves the robot', async () => {
  const dir = mkdtempSync(join(tmpdir(), 'spotdog-replay-'));
  const file = join(dir, 'walk.html');
  const out = execFileSync(spotdog, ['eval', '--slope', '11', '--heading', '30', '--seconds', '10', '--replay', file], { encoding: 'utf8' });
  assert.match(out, /replay +.*walk\.html/);
  const bytes = statSync(file).size;
  console.log(`replay of a 10 s walk: ${bytes} bytes (${(bytes / 1e6).toFixed(2)} MB)`);
  assert.ok(bytes < 2e6, `a 10 s walk's replay is ${bytes} bytes, over 2 MB`);

  const browser = await launch();
  try {
    const { page, errors } = await newPage(browser);
    // Offline: any request beyond the file itself fails the test.
    const requests = [];
    page.on('request', (r) => { if (!r.url().startsWith('file:') && !r.url().startsWith('data:') && !r.url().startsWith('blob:')) requests.push(r.url()); });
    await page.goto(pathToFileURL(file).href);
    await page.waitForFunction(() => window.spotdogReplay && window.spotdogReplay.ready);
    const info = await page.evaluate(() => ({ frames: window.spotdogReplay.frames, webgl: window.spotdogReplay.webgl }));
    assert.equal(info.frames, 500, 'a 10 s walk at 50 Hz is 500 frames');
    assert.ok(info.webgl, 'WebGL is available, so the robot is drawn');
    await page.selectOption('#camera', 'orbit');

    const view = await page.locator('#view').boundingBox();
    const slider = page.locator('#slider');
    const at = async (frame, name) => {
      await slider.fill(String(frame));
      await page.waitForFunction((k) => window.spotdogReplay.index() === k, frame);
      await page.evaluate(() => new Promise((r) => requestAnimationFrame(() => requestAnimationFrame(r))));
      const box = await page.evaluate(() => window.spotdogReplay.robotScreenBox());
      const time = await page.evaluate(() => window.spotdogReplay.time());
      await page.screenshot({ path: join(shots, `${name}.png`) });
      return { box, time };
    };
    const a = await at(75, 'replay-1.5s');
    const b = await at(400, 'replay-8.0s');
    assert.ok(Math.abs(a.time - 1.52) < 0.03 && Math.abs(b.time - 8.02) < 0.03, `slider times ${a.time} and ${b.time}`);
    // The robot moved on the screen: it walked about 2 m up the slope.
    const moved = Math.hypot(b.box.x - a.box.x, b.box.y - a.box.y);
    assert.ok(moved > 20, `the robot moved ${moved.toFixed(1)} px on the screen`);

    // Where the robot is, the two views differ; in a corner far from it (and from the
    // text in the top left) they are the same pixels.
    const shot = async (frame, clip) => {
      await slider.fill(String(frame));
      await page.waitForFunction((k) => window.spotdogReplay.index() === k, frame);
      await page.evaluate(() => new Promise((r) => requestAnimationFrame(() => requestAnimationFrame(r))));
      return page.screenshot({ clip: { x: view.x + clip.x, y: view.y + clip.y, width: clip.width, height: clip.height } });
    };
    const robot = around(a.box, b.box, 6, view);
    const corners = [
      { x: view.width - 90, y: view.height - 90, width: 80, height: 80 },
      { x: 10, y: view.height - 90, width: 80, height: 80 },
      { x: view.width - 90, y: 40, width: 80, height: 80 },
    ];
    const apart = (c) => c.x > robot.x + robot.width || c.x + c.width < robot.x || c.y > robot.y + robot.height || c.y + c.height < robot.y;
    const quiet = corners.find(apart);
    assert.ok(quiet, 'a corner of the view away from the robot');
    const [ra, rb] = [await shot(75, robot), await shot(400, robot)];
    assert.notDeepEqual(ra, rb, 'the view differs where the robot is');
    const [qa, qb] = [await shot(75, quiet), await shot(400, quiet)];
    assert.deepEqual(qa, qb, 'the view is the same away from the robot');

    // Play runs the clock forward; the charts take a click as a seek.
    await page.click('#play');
    await page.waitForFunction(() => window.spotdogReplay.index() > 400 || window.spotdogReplay.index() < 375, null, { timeout: 5000 });
    await page.click('#play');
    const chart = await page.locator('#roll').boundingBox();
    await page.mouse.click(chart.x + 40 + 0.5 * (chart.width - 48), chart.y + chart.height / 2);
    const mid = await page.evaluate(() => window.spotdogReplay.time());
    assert.ok(Math.abs(mid - 5) < 0.3, `a click mid-chart seeks to ${mid} s`);

    // The following camera rides behind the robot.
    await page.selectOption('#camera', 'follow');
    await slider.fill('300');
    await page.waitForFunction(() => window.spotdogReplay.index() === 300);
    const near = await page.evaluate(() => window.spotdogReplay.robotScreenBox());
    assert.ok(near.width > 2 * b.box.width, `the follow camera is closer: ${near.width} px against ${b.box.width} px`);
    await page.screenshot({ path: join(shots, 'replay-follow.png') });

    writeFileSync(join(shots, 'replay-errors.txt'), errors.join('\n'));
    assert.deepEqual(errors, [], 'the page logged no error');
    assert.deepEqual(requests, [], 'the page asked the network for nothing');
  } finally {
    await browser.close();
  }
});

test('a walk on the hills opens with its terrain, and without WebGL the charts still draw', async () => {
  const dir = mkdtempSync(join(tmpdir(), 'spotdog-replay-'));
  const file = join(dir, 'hills.html');
  execFileSync(spotdog, ['eval', '--terrain', 'hills', '--seed', '4', '--seconds', '4', '--controller', 'pid', '--replay', file]);
  const browser = await launch();
  try {
    const { page, errors } = await newPage(browser);
    await page.goto(pathToFileURL(file).href);
    await page.waitForFunction(() => window.spotdogReplay && window.spotdogReplay.ready);
    assert.equal(await page.evaluate(() => window.spotdogReplay.frames), 200);
    const kind = await page.evaluate(() => JSON.parse(document.getElementById('walk').textContent).terrain.kind);
    assert.equal(kind, 'hills');
    await page.screenshot({ path: join(shots, 'replay-hills.png') });
    assert.deepEqual(errors, [], 'the page logged no error');

    // A browser without WebGL: the page says so, and the slider and charts work.
    const ctx = await browser.newContext();
    await ctx.addInitScript(() => {
      const get = HTMLCanvasElement.prototype.getContext;
      HTMLCanvasElement.prototype.getContext = function (type, ...rest) {
        return /webgl/.test(type) ? null : get.call(this, type, ...rest);
      };
    });
    const bare = await ctx.newPage();
    const bareErrors = [];
    bare.on('pageerror', (e) => bareErrors.push(e.message));
    await bare.goto(pathToFileURL(file).href);
    await bare.waitForFunction(() => window.spotdogReplay && window.spotdogReplay.ready);
    assert.equal(await bare.evaluate(() => window.spotdogReplay.webgl), false);
    assert.ok(await bare.isVisible('#nogl'), 'the page says it needs WebGL');
    await bare.locator('#slider').fill('100');
    assert.equal(await bare.evaluate(() => window.spotdogReplay.index()), 100);
    assert.deepEqual(bareErrors, []);
  } finally {
    await browser.close();
  }
});
