// node page_check.mjs --url URL --until EXPR [--timeout S] [--settle S] [--screenshot FILE]
//                    [--width PX] [--height PX] [--chromium PATH]
//
// Opens URL in a headless Chromium driven through the DevTools protocol (its WebSocket, with
// the `ws` package), evaluates the JavaScript expression EXPR in the page every 250 ms until it
// is true or S seconds (default 60) have passed, waits --settle seconds more (default 0.5, for
// the last frame), takes a screenshot of the whole page (PNG) and prints one JSON object:
//   {"met": true|false, "seconds": ..., "dataset": {<document.body.dataset>},
//    "screenshot": FILE|null, "console": [errors and warnings of the page]}
// Exit status 0 when EXPR became true, 1 when it did not, 2 when Chromium could not be driven.
import { spawn } from "node:child_process";
import { mkdtempSync, readFileSync, rmSync, writeFileSync, existsSync } from "node:fs";
import { tmpdir } from "node:os";
import path from "node:path";
import WebSocket from "ws";

function parseArgs(argv) {
  const o = { timeout: 60, settle: 0.5, width: 1200, height: 900, chromium: "/usr/bin/chromium" };
  for (let i = 0; i < argv.length; i += 2) {
    const k = argv[i].replace(/^--/, "");
    if (!(k in o) && !["url", "until", "screenshot"].includes(k)) fail(`unknown option --${k}`);
    if (i + 1 >= argv.length) fail(`--${k} needs a value`);
    o[k] = ["timeout", "settle", "width", "height"].includes(k) ? Number(argv[i + 1]) : argv[i + 1];
    if (typeof o[k] === "number" && !(o[k] >= 0)) fail(`--${k} ${argv[i + 1]}: not a number >= 0`);
  }
  if (!o.url || !o.until) fail("--url and --until are required");
  return o;
}

function fail(msg) {
  console.error("page_check: " + msg);
  process.exit(2);
}

const sleep = (ms) => new Promise((r) => setTimeout(r, ms));

// A DevTools session on one page target: send(method, params) -> result.
class Cdp {
  constructor(url) {
    this.ws = new WebSocket(url, { perMessageDeflate: false });
    this.next = 1;
    this.pending = new Map();
    this.listeners = [];
    this.ws.on("message", (data) => {
      const msg = JSON.parse(data.toString());
      if (msg.id && this.pending.has(msg.id)) {
        const { resolve, reject } = this.pending.get(msg.id);
        this.pending.delete(msg.id);
        if (msg.error) reject(new Error(msg.error.message));
        else resolve(msg.result);
      } else if (msg.method) {
        for (const l of this.listeners) l(msg);
      }
    });
  }
  open() {
    return new Promise((resolve, reject) => {
      this.ws.once("open", resolve);
      this.ws.once("error", reject);
    });
  }
  send(method, params = {}) {
    const id = this.next++;
    this.ws.send(JSON.stringify({ id, method, params }));
    return new Promise((resolve, reject) => this.pending.set(id, { resolve, reject }));
  }
  close() { this.ws.close(); }
}

async function main() {
  const o = parseArgs(process.argv.slice(2));
  const profile = mkdtempSync(path.join(tmpdir(), "flexarm-page-check-"));
  const chromium = spawn(o.chromium, [
    "--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
    "--disable-background-networking", "--disable-component-update", "--disable-sync",
    "--hide-scrollbars", `--user-data-dir=${profile}`, "--remote-debugging-port=0",
    `--window-size=${o.width},${o.height}`, "about:blank",
  ], { stdio: ["ignore", "ignore", "pipe"] });
  let chromiumErr = "";
  chromium.stderr.on("data", (d) => { chromiumErr += d.toString(); });
  let exited = null;
  chromium.on("exit", (code, signal) => { exited = { code, signal }; });
  const cleanup = () => {
    if (exited === null) chromium.kill("SIGKILL");
    try { rmSync(profile, { recursive: true, force: true }); } catch { /* still in use */ }
  };
  const t0 = Date.now();
  try {
    // Chromium writes its port and the browser target's path here once it listens.
    const portFile = path.join(profile, "DevToolsActivePort");
    while (!existsSync(portFile) || readFileSync(portFile, "utf8").split("\n").length < 2) {
      if (exited) throw new Error(`chromium exited (${JSON.stringify(exited)}): ${chromiumErr.slice(-2000)}`);
      if (Date.now() - t0 > 30000) throw new Error("chromium wrote no DevToolsActivePort in 30 s");
      await sleep(100);
    }
    const port = Number(readFileSync(portFile, "utf8").split("\n")[0]);
    const targets = await (await fetch(`http://127.0.0.1:${port}/json/list`)).json();
    const page = targets.find((t) => t.type === "page");
    if (!page) throw new Error("chromium has no page target");
    const cdp = new Cdp(page.webSocketDebuggerUrl);
    await cdp.open();
    const consoleLines = [];
    cdp.listeners.push((m) => {
      if (m.method === "Runtime.consoleAPICalled" && ["error", "warning"].includes(m.params.type)) {
        consoleLines.push(m.params.type + ": " + m.params.args.map((a) => a.value ?? a.description).join(" "));
      } else if (m.method === "Runtime.exceptionThrown") {
        const d = m.params.exceptionDetails;
        consoleLines.push("exception: " + (d.exception?.description || d.text));
      } else if (m.method === "Log.entryAdded" && m.params.entry.level === "error") {
        consoleLines.push("log: " + m.params.entry.text + (m.params.entry.url ? " " + m.params.entry.url : ""));
      }
    });
    await cdp.send("Runtime.enable");
    await cdp.send("Log.enable");
    await cdp.send("Page.enable");
    await cdp.send("Emulation.setDeviceMetricsOverride",
                   { width: o.width, height: o.height, deviceScaleFactor: 1, mobile: false });
    await cdp.send("Page.navigate", { url: o.url });
    const evaluate = async (expression) => {
      const r = await cdp.send("Runtime.evaluate", { expression, returnByValue: true });
      return r.exceptionDetails ? undefined : r.result.value;
    };
    const start = Date.now();
    let met = false;
    while (Date.now() - start < o.timeout * 1000) {
      if (await evaluate(`Boolean(${o.until})`)) { met = true; break; }
      await sleep(250);
    }
    const seconds = (Date.now() - start) / 1000;
    await sleep(o.settle * 1000);
    const dataset = await evaluate("Object.assign({}, document.body ? document.body.dataset : {})");
    let shot = null;
    if (o.screenshot) {
      const m = await cdp.send("Page.getLayoutMetrics");
      const size = m.cssContentSize || m.contentSize;
      const r = await cdp.send("Page.captureScreenshot", {
        format: "png", captureBeyondViewport: true,
        clip: { x: 0, y: 0, width: Math.ceil(size.width), height: Math.ceil(size.height), scale: 1 },
      });
      writeFileSync(o.screenshot, Buffer.from(r.data, "base64"));
      shot = path.resolve(o.screenshot);
    }
    cdp.close();
    console.log(JSON.stringify({ met, seconds, dataset, screenshot: shot, console: consoleLines }));
    cleanup();
    process.exit(met ? 0 : 1);
  } catch (e) {
    cleanup();
    fail(e.message);
  }
}

main();
