// node mcap_dump.mjs FILE...: every message of the MCAP files, read with the viewers' own
// libraries and decoded from the schema stored in the file, as JSON lines on stdout.
//
// A file with a summary is read with @mcap/core's indexed reader (over @mcap/nodejs's
// FileHandleReadable: chunk indexes, CRCs validated); one without (a recorder killed with
// SIGKILL) with its stream reader, up to the last complete record. Each message is decoded by
// @foxglove/omgidl-serialization's MessageReader from @foxglove/omgidl-parser's parse of the
// channel's omgidl schema. zstd chunks through fzstd, lz4 through lz4js.
//
// Line 1 per file: {"file", "reader": "indexed"|"stream", "library", "channels", "messages",
// "complete"}; then one line per message: {"file", "topic", "schema", "sequence", "log_time",
// "publish_time", "message"}. 64-bit integers are written as decimal strings, typed arrays as
// arrays, NaN as null. Exit status 0, 1 when a file cannot be read or a message not decoded
// (the message names the file, the channel and the sequence).
import { McapIndexedReader, McapStreamReader } from "@mcap/core";
import { FileHandleReadable } from "@mcap/nodejs";
import { parseIDL } from "@foxglove/omgidl-parser";
import { MessageReader } from "@foxglove/omgidl-serialization";
import { decompress as zstdDecompress } from "fzstd";
import lz4 from "lz4js";
import { open, readFile } from "node:fs/promises";

const decompressHandlers = {
  zstd: (data, size) => zstdDecompress(data, new Uint8Array(Number(size))),
  lz4: (data, size) => {
    const out = new Uint8Array(Number(size));
    lz4.decompressFrame(data, out);
    return out;
  },
};

const replacer = (_key, value) => {
  if (typeof value === "bigint") return value.toString();
  if (ArrayBuffer.isView(value)) return Array.from(value, (x) => (typeof x === "bigint" ? x.toString() : x));
  return value;
};
const print = (object) => process.stdout.write(JSON.stringify(object, replacer) + "\n");

function decoders(channels, schemas, file) {
  const out = new Map();
  for (const [id, ch] of channels) {
    const s = schemas.get(ch.schemaId);
    if (!s || s.encoding !== "omgidl" || ch.messageEncoding !== "cdr")
      throw new Error(`${file}: channel ${id} (${ch.topic}) is not omgidl/cdr`);
    out.set(id, { topic: ch.topic, schema: s.name,
                  reader: new MessageReader(s.name, parseIDL(new TextDecoder().decode(s.data))) });
  }
  return out;
}

function emit(file, decoder, m) {
  let message;
  try {
    message = decoder.reader.readMessage(m.data);
  } catch (e) {
    throw new Error(`${file}: ${decoder.topic} sequence ${m.sequence}: ${e.message}`);
  }
  print({ file, topic: decoder.topic, schema: decoder.schema, sequence: m.sequence,
          log_time: m.logTime, publish_time: m.publishTime, message });
}

async function indexed(file) {
  const fh = await open(file, "r");
  try {
    const r = await McapIndexedReader.Initialize({ readable: new FileHandleReadable(fh), decompressHandlers });
    const dec = decoders(r.channelsById, r.schemasById, file);
    print({ file, reader: "indexed", library: r.header.library, channels: dec.size,
            messages: r.statistics ? Number(r.statistics.messageCount) : null, complete: true });
    for await (const m of r.readMessages({ validateCrcs: true })) emit(file, dec.get(m.channelId), m);
  } finally {
    await fh.close();
  }
}

async function stream(file) {
  const r = new McapStreamReader({ decompressHandlers, validateCrcs: true });
  r.append(await readFile(file));
  const schemas = new Map();
  const channels = new Map();
  const lines = [];
  let library = null;
  let rec;
  while ((rec = r.nextRecord())) {
    if (rec.type === "Header") library = rec.library;
    else if (rec.type === "Schema") schemas.set(rec.id, rec);
    else if (rec.type === "Channel") channels.set(rec.id, rec);
    else if (rec.type === "Message") lines.push(rec);
  }
  const dec = decoders(channels, schemas, file);
  print({ file, reader: "stream", library, channels: dec.size, messages: lines.length,
          complete: r.done() });
  for (const m of lines) emit(file, dec.get(m.channelId), m);
}

// A complete file ends with the footer and the magic; a killed writer's does not.
async function complete(file) {
  const fh = await open(file, "r");
  try {
    const size = (await fh.stat()).size;
    if (size < 8) return false;
    const tail = new Uint8Array(8);
    await fh.read(tail, 0, 8, size - 8);
    return Buffer.from(tail).equals(Buffer.from([0x89, 0x4d, 0x43, 0x41, 0x50, 0x30, 0x0d, 0x0a]));
  } finally {
    await fh.close();
  }
}

try {
  for (const file of process.argv.slice(2)) {
    if (await complete(file)) await indexed(file);
    else await stream(file);
  }
} catch (e) {
  process.stderr.write(`mcap_dump: ${e.message}\n`);
  process.exit(1);
}
