// node bridge_client.mjs --url ws://HOST:PORT --out FILE [--seconds S] [--connect-timeout S]
//
// A Foxglove WebSocket client of flexarm-bridge built on Foxglove's own client
// (@foxglove/ws-protocol, with the `ws` package as the WebSocket): it connects (retrying until
// --connect-timeout, default 20 s), subscribes to every advertised channel, decodes every
// message with @foxglove/omgidl-serialization from the channel's omgidl schema, and writes
// JSON lines to FILE:
//   {"kind":"serverInfo", ...the message}
//   {"kind":"advertise","channels":[...as advertised]}
//   {"kind":"sample","topic":"flexarm/sensor","subscription":N,"receive_ns":"...","value":{...}}
//     one per flexarm/sensor message (64-bit integers as decimal strings)
//   {"kind":"status", ...} for every status message
//   {"kind":"summary","messages":{topic: n},"decode_errors":n,"time_frames":n,"close_code":c}
// It ends when the server closes the connection, or after --seconds (default: none).
// Exit status 0 when it connected and decoded every message, 1 otherwise.
import wsProtocol from "@foxglove/ws-protocol"; // CommonJS: no named exports
import { parseIDL } from "@foxglove/omgidl-parser";
import { MessageReader } from "@foxglove/omgidl-serialization";
import WebSocket from "ws";
import { createWriteStream } from "node:fs";

const { FoxgloveClient } = wsProtocol;

const args = process.argv.slice(2);
const opt = (name, fallback) => {
  const i = args.indexOf(name);
  return i >= 0 && i + 1 < args.length ? args[i + 1] : fallback;
};
const url = opt("--url", "ws://127.0.0.1:8765");
const outPath = opt("--out", null);
const seconds = Number(opt("--seconds", "0"));
const connectTimeout = Number(opt("--connect-timeout", "20"));
if (!outPath) {
  console.error("bridge_client: --out FILE is required");
  process.exit(2);
}
const out = createWriteStream(outPath);
const json = (v) =>
  JSON.stringify(v, (k, x) =>
    typeof x === "bigint" ? x.toString() : ArrayBuffer.isView(x) ? Array.from(x) : x);
const write = (v) => out.write(json(v) + "\n");

const channels = new Map(); // id -> {topic, reader}
const bySubscription = new Map(); // subscription id -> channel id
const messages = {};
let decodeErrors = 0;
let timeFrames = 0;
let connected = false;
let finished = false;
const started = Date.now();

function finish(code, closeCode) {
  if (finished) return;
  finished = true;
  write({ kind: "summary", messages, decode_errors: decodeErrors, time_frames: timeFrames,
          close_code: closeCode ?? null, connected });
  out.end(() => process.exit(code));
}

function connect() {
  const ws = new WebSocket(url, [FoxgloveClient.SUPPORTED_SUBPROTOCOL]);
  const client = new FoxgloveClient({ ws });
  client.on("open", () => {
    connected = true;
    if (seconds > 0) setTimeout(() => { client.close(); finish(decodeErrors === 0 ? 0 : 1, 1000); },
                                seconds * 1000);
  });
  client.on("error", () => {
    if (connected || finished) return;
    if (Date.now() - started > connectTimeout * 1000) {
      console.error(`bridge_client: cannot connect to ${url}`);
      finish(1, null);
    } else {
      setTimeout(connect, 200);
    }
  });
  client.on("close", (event) => {
    if (!connected) return; // an attempt that failed; "error" retries
    finish(decodeErrors === 0 ? 0 : 1, event?.code);
  });
  client.on("serverInfo", (info) => write({ kind: "serverInfo", ...info }));
  client.on("status", (s) => write({ kind: "status", ...s }));
  client.on("advertise", (list) => {
    write({ kind: "advertise", channels: list });
    for (const ch of list) {
      let reader = null;
      try {
        reader = new MessageReader(ch.schemaName, parseIDL(ch.schema));
      } catch (e) {
        console.error(`bridge_client: ${ch.topic}: schema ${ch.schemaName}: ${e.message}`);
        ++decodeErrors;
      }
      channels.set(ch.id, { topic: ch.topic, reader });
      bySubscription.set(client.subscribe(ch.id), ch.id);
    }
  });
  client.on("time", () => ++timeFrames);
  client.on("message", ({ subscriptionId, timestamp, data }) => {
    const ch = channels.get(bySubscription.get(subscriptionId));
    if (!ch) {
      ++decodeErrors;
      return;
    }
    messages[ch.topic] = (messages[ch.topic] ?? 0) + 1;
    if (!ch.reader) return;
    try {
      const value = ch.reader.readMessage(
        new Uint8Array(data.buffer, data.byteOffset, data.byteLength));
      if (ch.topic === "flexarm/sensor")
        write({ kind: "sample", topic: ch.topic, subscription: subscriptionId,
                receive_ns: timestamp, value });
    } catch (e) {
      if (decodeErrors++ < 5) console.error(`bridge_client: ${ch.topic}: ${e.message}`);
    }
  });
}

process.on("SIGTERM", () => finish(decodeErrors === 0 ? 0 : 1, null));
connect();
