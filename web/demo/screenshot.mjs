// Opens the demo in headless chromium (SwiftShader WebGL 2) at one time and saves a
// screenshot: web/docs/demo.png is made this way.
// usage: node web/demo/screenshot.mjs SRC_URL_PATH T OUT.png   (SRC under the repository root)
import { serve } from '../test/server.mjs';
import { launch } from '../test/browser.mjs';

const [src, t, out] = process.argv.slice(2);
const server = await serve();
const browser = await launch();
try {
  const page = await browser.newPage();
  await page.setViewport({ width: 960, height: 640 });
  await page.goto(`http://127.0.0.1:${server.address().port}/web/demo/?src=${encodeURIComponent(src)}&t=${t}`);
  await page.waitForFunction('window.pdeanimDemoError || window.pdeanimDemoFrames > 5', { timeout: 120000 });
  const err = await page.evaluate('window.pdeanimDemoError');
  if (err) throw new Error(err);
  await page.screenshot({ path: out });
  console.log(await page.evaluate(() => document.getElementById('info').textContent));
} finally {
  await browser.close();
  server.close();
}
