// Screenshots of refuel_ros logs as a user sees them in a real viewer: a Lichtblick (or
// Foxglove) web build, opened on each log with the package's layout, in headless Chromium
// with SwiftShader WebGL. Not part of the test suite (it needs npm and a viewer build).
//
//   node screenshots.mjs --viewer WEB_BUILD_DIR [--layout FILE] [--out DIR]
//        [--at 0,0.5,1] [--time-format SEC|TOD] [--tabs] LOG_DIR...
//
// The layout is LOG_DIR/foxglove_layout.json (refuel simulate writes it beside the log) when
// there is one and --layout is not given, else config/foxglove_layout.json.
// For each log it waits until the page stops changing, then saves OUT/NAME-<fraction>.png
// at each fraction of the log's span (typed into the playback time field, as a user seeks),
// (with --tabs, every tab of the layout: OUT/NAME-<fraction>-<tab>.png), and
// OUT/NAME.console.txt with the page's console and errors.
import { createReadStream, existsSync, mkdirSync, mkdtempSync, readFileSync, readdirSync, rmSync, statSync,
  writeFileSync } from "node:fs";
import { createHash } from "node:crypto";
import http from "node:http";
import { tmpdir } from "node:os";
import path from "node:path";
import puppeteer from "puppeteer-core";

const PLACEHOLDER = "/*LICHTBLICK_SUITE_DEFAULT_LAYOUT_PLACEHOLDER*/";
const TYPES = { ".html": "text/html", ".js": "text/javascript", ".css": "text/css",
  ".json": "application/json", ".wasm": "application/wasm", ".png": "image/png",
  ".svg": "image/svg+xml", ".woff2": "font/woff2", ".mcap": "application/octet-stream" };

function options(argv) {
  const here = path.dirname(new URL(import.meta.url).pathname);
  const o = { layout: undefined, fallback: path.join(here, "../../config/foxglove_layout.json"),
    out: "screenshots",
    at: [0, 0.5, 1], timeFormat: "SEC", viewer: undefined, logs: [], settle: 8000,
    timeout: 900000, browser: "/usr/bin/chromium" };
  for (let i = 2; i < argv.length; i++) {
    const a = argv[i];
    const next = () => argv[++i];
    if (a === "--viewer") o.viewer = next();
    else if (a === "--layout") o.layout = next();
    else if (a === "--out") o.out = next();
    else if (a === "--at") o.at = next().split(",").map(Number);
    else if (a === "--time-format") o.timeFormat = next();
    else if (a === "--browser") o.browser = next();
    else if (a === "--settle-ms") o.settle = Number(next());
    else if (a === "--tabs") o.tabs = true;
    else o.logs.push(a);
  }
  if (!o.viewer || o.logs.length === 0) {
    console.error("usage: node screenshots.mjs --viewer WEB_BUILD_DIR [--layout FILE] " +
      "[--out DIR] [--at 0,0.5,1] [--time-format SEC|TOD] LOG_DIR...");
    process.exit(2);
  }
  return o;
}

function mcapOf(log) {
  if (statSync(log).isFile()) return log;
  const files = readdirSync(log).filter((n) => n.endsWith(".mcap"));
  if (files.length !== 1) throw new Error(`${log}: expected one .mcap file, found ${files.length}`);
  return path.join(log, files[0]);
}

// One static server for the viewer and the logs, answering HTTP Range requests (the viewer
// reads a remote MCAP by ranges: its summary first, then the chunks it needs).
// /view/K/ is the viewer with log K's layout as its default layout.
function serve(viewer, layouts, logs) {
  const index = readFileSync(path.join(viewer, "index.html"), "utf8");
  if (!index.includes(PLACEHOLDER)) throw new Error(`${viewer}/index.html has no ${PLACEHOLDER}`);
  const pages = layouts.map((l) => index.replace(PLACEHOLDER, readFileSync(l, "utf8")));
  const server = http.createServer((req, res) => {
    const url = new URL(req.url, "http://x");
    const view = url.pathname.match(/^\/view\/(\d+)(\/.*)$/);
    if (view && (view[2] === "/" || view[2] === "/index.html")) {
      res.writeHead(200, { "content-type": "text/html" });
      return res.end(pages[Number(view[1])]);
    }
    const m = url.pathname.match(/^\/logs\/(\d+)\.mcap$/);
    const asset = view ? view[2] : url.pathname;
    const file = m ? logs[Number(m[1])] : path.join(viewer, path.normalize(asset));
    let size;
    try { size = statSync(file).size; } catch { res.writeHead(404); return res.end(); }
    const headers = { "content-type": TYPES[path.extname(file)] ?? "application/octet-stream",
      "accept-ranges": "bytes", "access-control-allow-origin": "*" };
    const range = /bytes=(\d*)-(\d*)/.exec(req.headers.range ?? "");
    if (range) {
      const start = range[1] ? Number(range[1]) : size - Number(range[2]);
      const end = range[1] && range[2] ? Math.min(Number(range[2]), size - 1) : size - 1;
      res.writeHead(206, { ...headers, "content-range": `bytes ${start}-${end}/${size}`,
        "content-length": end - start + 1 });
      return createReadStream(file, { start, end }).pipe(res);
    }
    res.writeHead(200, { ...headers, "content-length": size });
    createReadStream(file).pipe(res);
  });
  return new Promise((resolve) => server.listen(0, "127.0.0.1", () => resolve(server)));
}

async function settled(page, quietMs, timeoutMs) {
  // The page has settled when its screenshot stays the same for quietMs.
  const start = Date.now();
  let last = "", since = Date.now();
  while (Date.now() - start < timeoutMs) {
    const shot = createHash("sha1").update(await page.screenshot()).digest("hex");
    if (shot !== last) { last = shot; since = Date.now(); }
    else if (Date.now() - since >= quietMs) return Date.now() - start;
    await new Promise((r) => setTimeout(r, 500));
  }
  return -1;
}

async function seek(page, seconds) {
  const field = await page.waitForSelector('[data-testid="PlaybackTime-text"] input');
  await field.click({ clickCount: 3 });
  await page.keyboard.type(seconds.toFixed(3));
  await page.keyboard.press("Enter");
  await page.mouse.click(800, 5);  // blur: the field submits on blur as well
}

async function shoot(o, server, k, log) {
  const name = path.basename(path.resolve(log));
  const profile = mkdtempSync(path.join(tmpdir(), "viewer-profile-"));
  const browser = await puppeteer.launch({ executablePath: o.browser, headless: true,
    userDataDir: profile, defaultViewport: { width: 1600, height: 1000 },
    args: ["--no-sandbox", "--use-gl=angle", "--use-angle=swiftshader",
      "--enable-unsafe-swiftshader", "--disable-background-networking", "--no-first-run",
      "--disable-component-update", "--disable-sync", "--disable-quic"] });
  const lines = [];
  try {
    const page = await browser.newPage();
    page.on("console", (m) => lines.push(`${m.type()}: ${m.text()}`));
    page.on("pageerror", (e) => lines.push(`pageerror: ${e.message}`));
    await page.evaluateOnNewDocument((format) => {
      localStorage.setItem("studio.app-configuration.time.format", JSON.stringify(format));
    }, o.timeFormat);
    const port = server.address().port;
    const started = Date.now();
    await page.goto(`http://127.0.0.1:${port}/view/${k}/?ds=remote-file&ds.url=` +
      encodeURIComponent(`http://127.0.0.1:${port}/logs/${k}.mcap`));
    const loaded = await settled(page, o.settle, o.timeout);
    console.log(`${name}: settled ${loaded < 0 ? "never" : `after ${(Date.now() - started) / 1000} s`}`);
    for (const f of o.at) {
      const t = spanOf(o.spans[k], f);
      if (f !== 0) {
        await seek(page, t);
        await settled(page, o.settle, o.timeout);
      }
      const file = path.join(o.out, `${name}-${String(f).replace(".", "_")}.png`);
      await page.screenshot({ path: file });
      console.log(`${name}: t = ${t.toFixed(3)} s -> ${file}`);
      if (o.tabs) await shootTabs(o, page, file);
    }
  } finally {
    writeFileSync(path.join(o.out, `${name}.console.txt`), lines.join("\n") + "\n");
    await browser.close();
    rmSync(profile, { recursive: true, force: true });
  }
}

// Click each tab of the layout's Tab panel but the first, screenshot it, then go back.
async function shootTabs(o, page, file) {
  const tabs = await page.$$('[data-testid="toolbar-tab"]');
  for (let i = 1; i < tabs.length; i++) {
    const title = (await tabs[i].evaluate((e) => e.querySelector("input")?.value ||
      e.textContent || "")).trim() || `tab${i}`;
    await tabs[i].click();
    await settled(page, o.settle, o.timeout);
    const out = file.replace(/\.png$/, `-${title.replace(/[^A-Za-z0-9]+/g, "_")}.png`);
    await page.screenshot({ path: out });
    console.log(`  tab ${title} -> ${out}`);
  }
  if (tabs.length > 1) {
    await tabs[0].click();
    await settled(page, o.settle, o.timeout);
  }
}

function spanOf([first, last], f) {
  return (first + f * (last - first)) / 1e9;
}

// First and last log time (ns) from the MCAP summary's Statistics record.
function logSpan(file) {
  const data = readFileSync(file);
  const footer = data.length - 8 - 29;  // Footer record: opcode, length, 3 x uint64... magic
  const summaryStart = Number(data.readBigUInt64LE(footer + 9));
  let p = summaryStart;
  while (p < footer) {
    const op = data[p], len = Number(data.readBigUInt64LE(p + 1));
    if (op === 0x0b) {  // Statistics
      return [Number(data.readBigUInt64LE(p + 9 + 26)), Number(data.readBigUInt64LE(p + 9 + 34))];
    }
    p += 9 + len;
  }
  throw new Error(`${file}: no statistics record in its summary`);
}

const o = options(process.argv);
const logs = o.logs.map(mcapOf);
o.spans = logs.map(logSpan);
mkdirSync(o.out, { recursive: true });
const layouts = o.logs.map((log) => {
  const beside = path.join(log, "foxglove_layout.json");
  return o.layout ?? (statSync(log).isDirectory() && existsSync(beside) ? beside : o.fallback);
});
layouts.forEach((l, k) => console.log(`${o.logs[k]}: layout ${l}`));
const server = await serve(o.viewer, layouts, logs);
try {
  for (let k = 0; k < logs.length; k++) await shoot(o, server, k, o.logs[k]);
} finally {
  server.close();
}
