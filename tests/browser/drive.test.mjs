// The drive page in a real browser: `spotdog drive` serves it on 127.0.0.1, key presses
// change the robot's stride and the speed it reports, bad requests get error statuses,
// and closing the page ends the server.
import { test } from 'node:test';
import assert from 'node:assert/strict';
import { spawn } from 'node:child_process';
import { writeFileSync } from 'node:fs';
import { join } from 'node:path';
import { launch, newPage, shots, spotdog } from './common.mjs';

const sleep = (ms) => new Promise((r) => setTimeout(r, ms));

// Starts `spotdog drive` on a free port; resolves with the process, its address and its output.
function startDrive(args) {
  return new Promise((resolve, reject) => {
    const child = spawn(spotdog, ['drive', '--port', '0', ...args], { stdio: ['ignore', 'pipe', 'pipe'] });
    const out = { text: '' };
    child.stdout.on('data', (d) => {
      out.text += d;
      const m = out.text.match(/http:\/\/(127\.0\.0\.1:\d+)\//);
      if (m) resolve({ child, base: `http://${m[1]}`, out });
    });
    child.stderr.on('data', (d) => { out.text += d; });
    child.on('exit', (code) => reject(new Error(`spotdog drive exited (${code}) before serving: ${out.text}`)));
  });
}

const exited = (child) => new Promise((r) => {
  if (child.exitCode !== null) r(child.exitCode);
  else child.on('exit', (code) => r(code));
});

test('another address than loopback is refused unless allowed', async () => {
  const child = spawn(spotdog, ['drive', '--address', '0.0.0.0', '--port', '0'], { stdio: ['ignore', 'pipe', 'pipe'] });
  let err = '';
  child.stderr.on('data', (d) => { err += d; });
  const code = await exited(child);
  assert.equal(code, 2);
  assert.match(err, /--allow-remote/);
});

test('key presses change the speed, bad requests get an error status, closing the page ends it', async () => {
  const { child, base, out } = await startDrive(['--seconds', '300']);
  const browser = await launch();
  try {
    // Bad requests: errors with a reason, never a crash.
    const post = (path, body) => fetch(base + path, { method: 'POST', body });
    let r = await post('/command', '{"speed_mps": 5}');
    assert.equal(r.status, 400);
    assert.match((await r.json()).error, /speed_mps = 5 is out of range/);
    r = await post('/command', 'not json');
    assert.equal(r.status, 400);
    r = await post('/command', '{"speed": 1}');
    assert.equal(r.status, 400);
    assert.match((await r.json()).error, /unknown field `speed`/);
    r = await post('/scene', '{"terrain": "lava"}');
    assert.equal(r.status, 400);
    r = await post('/scene', '{"slope_deg": 80}');
    assert.equal(r.status, 400);
    r = await fetch(base + '/frames?after=soon');
    assert.equal(r.status, 400);
    r = await fetch(base + '/nowhere');
    assert.equal(r.status, 404);
    r = await fetch(base + '/command');
    assert.equal(r.status, 405);

    const { page, errors } = await newPage(browser);
    await page.goto(base + '/');
    await page.waitForFunction(() => window.spotdogDrive && window.spotdogDrive.state().frames > 150, null, { timeout: 20000 });
    assert.ok(await page.evaluate(() => window.spotdogDrive.webgl), 'WebGL is available, so the robot is drawn');
    await page.locator('#view').click();
    const state = () => page.evaluate(() => window.spotdogDrive.state());
    await sleep(2500);
    const own = await state();
    // Six presses of ↓ and two of ↑, as fast as the keyboard goes: 0.05 m/s each, from the
    // gait's own 0.3 m/s to 0 and back up to 0.1 m/s. The first command request is held
    // back half a second on its way, so that any sent after it would reach the server
    // first: the robot must still end at the last key's command.
    let held = false;
    await page.route('**/command', async (route) => {
      if (!held) { held = true; await sleep(500); }
      await route.continue();
    });
    for (let k = 0; k < 6; k++) await page.keyboard.press('ArrowDown');
    for (let k = 0; k < 2; k++) await page.keyboard.press('ArrowUp');
    await sleep(1500);
    await page.unroute('**/command');
    assert.ok(held, 'the page sent its command through the held route');
    const sent = await page.evaluate(() => window.spotdogDrive.state().commands.speed_mps);
    assert.ok(Math.abs(sent - 0.1) < 1e-9, `the last key asked for 0.1 m/s, the robot was given ${sent} m/s`);
    await sleep(3000);
    const slow = await state();
    // Three presses of ←: turn left at 30°/s.
    for (let k = 0; k < 3; k++) await page.keyboard.press('ArrowLeft');
    await page.waitForFunction(() => Math.abs(window.spotdogDrive.state().commands.turn_deg_s - 30) < 1e-9);
    await sleep(3000);
    const turning = await state();
    console.log(`reported: commanded ${own.commands.speed_mps} m/s walks ${own.speed_mps.toFixed(3)} m/s; 0.1 m/s walks ${slow.speed_mps.toFixed(3)} m/s; turning at 30°/s: ${turning.yaw_rate_deg_s.toFixed(1)}°/s`);
    assert.ok(Math.abs(own.speed_mps - 0.3) < 0.06, `the gait's own speed: ${own.speed_mps} m/s`);
    assert.ok(Math.abs(slow.speed_mps - 0.1) < 0.05, `commanded 0.1 m/s, walks ${slow.speed_mps} m/s`);
    assert.ok(turning.yaw_rate_deg_s > 20, `commanded 30°/s left, turns ${turning.yaw_rate_deg_s}°/s`);
    await page.screenshot({ path: join(shots, 'drive.png') });

    // The page changes the scene: the PID on a 5° slope; the robot starts again there.
    const before = await page.evaluate(() => window.spotdogDrive.state().scene_id);
    await page.selectOption('#controller', 'pid');
    await page.fill('#slope', '5');
    await page.click('#apply');
    await page.waitForFunction((id) => {
      const s = window.spotdogDrive.state();
      return s.scene_id > id && s.recent > 50;
    }, before, { timeout: 10000 });
    const scene = await page.evaluate(() => window.spotdogDrive.state().scene);
    assert.equal(scene.controller, 'pid');
    assert.equal(scene.slope_deg, 5);
    const rtf = await page.evaluate(() => document.getElementById('hud').textContent);
    console.log(`drive page: ${rtf.replace(/\n/g, ' | ')}`);

    writeFileSync(join(shots, 'drive-errors.txt'), errors.join('\n'));
    assert.deepEqual(errors, [], 'the page logged no error');
    // Closing the page ends the drive.
    await page.close({ runBeforeUnload: true });
    const code = await Promise.race([exited(child), sleep(10000).then(() => 'still running')]);
    assert.equal(code, 0, out.text);
    assert.match(out.text, /ended by the page was closed/);
    console.log(out.text.trim().split('\n').pop());
  } finally {
    await browser.close();
    if (child.exitCode === null) child.kill('SIGINT');
  }
});

test('Ctrl-C ends the drive cleanly', async () => {
  const { child, base, out } = await startDrive([]);
  const r = await fetch(base + '/frames');
  assert.equal(r.status, 200);
  await sleep(1500);
  child.kill('SIGINT');
  assert.equal(await exited(child), 0, out.text);
  assert.match(out.text, /ended by Ctrl-C: [\d.]+ s simulated in [\d.]+ s of walking/);
});
