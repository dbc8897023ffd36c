// Measures the drive page's real-time factor: `spotdog drive` (pinned to one core with
// taskset when DRIVE_CORE is set) with the page open in chromium for SECONDS seconds.
// Usage: node measure-drive.mjs [SECONDS] [terrain] [slope]
import { spawn } from 'node:child_process';
import { launch, newPage, spotdog } from './common.mjs';

const seconds = Number(process.argv[2] || 60);
const terrain = process.argv[3] || 'hills';
const slope = process.argv[4] || '5';
const cmd = process.env.DRIVE_CORE ? 'taskset' : spotdog;
const args = ['drive', '--port', '0', '--terrain', terrain, '--slope', slope];
const child = spawn(cmd, process.env.DRIVE_CORE ? ['-c', process.env.DRIVE_CORE, spotdog, ...args] : args, { stdio: ['ignore', 'pipe', 'inherit'] });
let text = '';
const base = await new Promise((resolve) => child.stdout.on('data', (d) => {
  text += d;
  const m = text.match(/http:\/\/(127\.0\.0\.1:\d+)\//);
  if (m) resolve(`http://${m[1]}`);
}));
const browser = await launch();
const { page, errors } = await newPage(browser);
await page.goto(base + '/');
await new Promise((r) => setTimeout(r, seconds * 1000));
console.log(await page.evaluate(() => document.getElementById('hud').textContent));
await page.close({ runBeforeUnload: true });
await new Promise((r) => child.on('exit', r));
await browser.close();
console.log(text.trim().split('\n').pop());
if (errors.length) console.log('page errors:', errors);
