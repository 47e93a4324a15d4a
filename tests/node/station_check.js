// Drives the station's page in Debian's chromium (headless, through
// puppeteer-core): the page loads, the trajectory grows as poses arrive,
// holding the "forward" button moves the simulated robot, and a screenshot
// is saved. Prints one JSON line with what it saw.
// Then it loads a TUM file to compare with, prints "READY_FOR_SILENCE" (the
// test stops the robot) and waits for the page to say the robot went silent.
// With a fourth argument "mosaic", the station serves a floor mosaic: the
// page must draw it under the trajectory.
//   node station_check.js URL SCREENSHOT.png COMPARE.tum [mosaic]
'use strict';
const puppeteer = require('puppeteer-core');

const [, , url, shot, tum, mosaic] = process.argv;
const sleep = (ms) => new Promise((r) => setTimeout(r, ms));

async function waitFor(page, fn, arg, timeoutMs, what) {
  const t0 = Date.now();
  for (;;) {
    if (await page.evaluate(fn, arg)) return;
    if (Date.now() - t0 > timeoutMs) throw new Error(`timed out waiting for ${what}`);
    await sleep(100);
  }
}

(async () => {
  const out = { ok: false };
  const browser = await puppeteer.launch({
    executablePath: process.env.CHROMIUM || '/usr/bin/chromium',
    headless: true,
    args: ['--no-sandbox', '--disable-gpu', '--disable-dev-shm-usage', '--window-size=1400,1000'],
    defaultViewport: { width: 1400, height: 1000 },
  });
  try {
    const page = await browser.newPage();
    const errors = [];
    page.on('pageerror', (e) => errors.push(String(e)));
    await page.goto(url, { waitUntil: 'load', timeout: 20000 });
    out.title = await page.title();
    // Poses arrive and the trajectory grows.
    await waitFor(page, () => window.suelo && window.suelo.poses.length >= 5, null, 20000, 'poses');
    const n0 = await page.evaluate(() => window.suelo.poses.length);
    await sleep(1500);
    const n1 = await page.evaluate(() => window.suelo.poses.length);
    out.poses_before = n0;
    out.poses_after = n1;
    await waitFor(page, () => window.suelo.link && window.suelo.link.alive, null, 10000, 'link alive');
    out.link_text = await page.$eval('#link', (e) => e.textContent);
    // Hold "forward" for 2 s: the robot must move forward.
    const last = () => { const p = window.suelo.poses; return p[p.length - 1]; };
    const start = await page.evaluate(last);
    const btn = await page.$('#fwd');
    const box = await btn.boundingBox();
    await page.mouse.move(box.x + box.width / 2, box.y + box.height / 2);
    await page.mouse.down();
    await sleep(2000);
    await page.mouse.up();
    await sleep(1000);
    const end = await page.evaluate(last);
    out.x_start = start.x;
    out.x_end = end.x;
    out.moved_m = Math.hypot(end.x - start.x, end.y - start.y);
    out.commands = await page.evaluate(() => window.suelo.link.commands);
    out.status_has_cmd = await page.evaluate(() => /cmd_ok=\d+/.test(window.suelo.status));
    out.pose_text = await page.$eval('#p_x', (e) => e.textContent);
    // A TUM file to compare with.
    const input = await page.$('#tum');
    await input.uploadFile(tum);
    await waitFor(page, () => window.suelo.compare.length > 0, null, 5000, 'the TUM file');
    out.compare_poses = await page.evaluate(() => window.suelo.compare.length);
    out.tum_info = await page.$eval('#tuminfo', (e) => e.textContent);
    if (mosaic === 'mosaic') {
      await waitFor(page, () => window.suelo.mosaic && window.suelo.mosaic.drawn, null, 5000,
                    'the floor mosaic drawn');
      out.mosaic_width = await page.evaluate(() => window.suelo.mosaic.img.naturalWidth);
    }
    await sleep(300);
    await page.screenshot({ path: shot });
    out.screenshot = shot;
    // The robot stops answering: the page must say so.
    console.log('READY_FOR_SILENCE');
    await waitFor(page, () => /silent/.test(document.getElementById('link').textContent), null,
                  15000, 'the robot-silent indicator');
    out.silent_text = await page.$eval('#link', (e) => e.textContent);
    out.page_errors = errors;
    out.ok = errors.length === 0;
  } catch (e) {
    out.error = String(e);
  } finally {
    await browser.close();
  }
  console.log(JSON.stringify(out));
  process.exit(out.ok ? 0 : 1);
})();
