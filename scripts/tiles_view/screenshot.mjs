// Screenshots a tileset in headless Chromium through index.html, once it has stopped loading:
//   node screenshot.mjs http://127.0.0.1:8123/<tileset.json> walk|above out.png [ERROR_PX]
// Prints the page's status (tiles loaded, instances and points drawn, failures) as JSON.
import { chromium } from "playwright-core";

const [url, view, out, error] = process.argv.slice(2);
const browser = await chromium.launch({
  executablePath: "/usr/bin/chromium",
  args: ["--no-sandbox", "--disable-gpu", "--use-angle=swiftshader", "--enable-unsafe-swiftshader",
    "--disable-background-networking", "--disable-component-update", "--disable-sync", "--no-first-run"],
});
const [width, height] = (process.env.SIZE || "960x540").split("x").map(Number);
const page = await browser.newPage({ viewport: { width, height } });
const errors = [];
page.on("pageerror", (e) => errors.push(String(e)));
page.on("console", (m) => { if (m.type() === "error") errors.push(m.text()); });
const base = new URL(url);
await page.goto(`${base.origin}/scripts/tiles_view/index.html?tileset=${encodeURIComponent(base.pathname)}&view=${view}&error=${error || 16}`);
// A page that is still loading when the time is up is screenshotted as it stands (its status
// then says done: false).
await page
  .waitForFunction(() => window.sylvaStatus && window.sylvaStatus.done, null, { timeout: Number(process.env.TIMEOUT_MS || 480000), polling: 1000 })
  .catch(() => {});
await page.screenshot({ path: out, timeout: 180000 });
const status = await page.evaluate(() => window.sylvaStatus);
console.log(JSON.stringify({ ...status, errors }));
await browser.close();
process.exit(status.failed.length || errors.length || !status.done ? 1 : 0);
