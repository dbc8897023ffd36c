// What both browser tests share: the spotdog binary, Debian's chromium driven by
// playwright-core, and a page that records every error it logs.
import { chromium } from 'playwright-core';
import { existsSync, mkdirSync } from 'node:fs';
import { dirname, join, resolve } from 'node:path';
import { fileURLToPath } from 'node:url';

const here = dirname(fileURLToPath(import.meta.url));
export const root = resolve(here, '..', '..');

// The release binary `cargo build --release` leaves (or SPOTDOG).
export const spotdog = process.env.SPOTDOG || join(process.env.CARGO_TARGET_DIR || join(root, 'target'), 'release', 'spotdog');

// Screenshots land here (SPOTDOG_SCREENSHOTS, default target/browser-screenshots).
export const shots = process.env.SPOTDOG_SCREENSHOTS || join(process.env.CARGO_TARGET_DIR || join(root, 'target'), 'browser-screenshots');
mkdirSync(shots, { recursive: true });

const executablePath = process.env.CHROMIUM || ['/usr/bin/chromium', '/usr/bin/chromium-browser'].find(existsSync);

export async function launch() {
  if (!existsSync(spotdog)) throw new Error(`no spotdog binary at ${spotdog}: run cargo build --release first`);
  if (!executablePath) throw new Error('no chromium: install Debian\'s chromium (apt-get install chromium)');
  return chromium.launch({
    executablePath,
    headless: true,
    args: [
      '--no-sandbox', '--disable-gpu', '--disable-quic', '--no-first-run', '--disable-background-networking',
      '--disable-component-update', '--disable-sync',
      // WebGL in software: SwiftShader through ANGLE.
      '--use-angle=swiftshader', '--enable-unsafe-swiftshader',
    ],
  });
}

// A page whose console errors and uncaught exceptions are collected in `errors`.
export async function newPage(browser, size = { width: 1200, height: 700 }) {
  const page = await browser.newPage({ viewport: size });
  const errors = [];
  page.on('console', (m) => { if (m.type() === 'error') errors.push(`console: ${m.text()}`); });
  page.on('pageerror', (e) => errors.push(`page: ${e.message}`));
  return { page, errors };
}

// The box around two boxes, grown by `pad` px and kept inside `limit` ({width, height}).
export function around(a, b, pad, limit) {
  const x0 = Math.max(0, Math.floor(Math.min(a.x, b.x) - pad));
  const y0 = Math.max(0, Math.floor(Math.min(a.y, b.y) - pad));
  const x1 = Math.min(limit.width, Math.ceil(Math.max(a.x + a.width, b.x + b.width) + pad));
  const y1 = Math.min(limit.height, Math.ceil(Math.max(a.y + a.height, b.y + b.height) + pad));
  return { x: x0, y: y0, width: Math.max(1, x1 - x0), height: Math.max(1, y1 - y0) };
}
