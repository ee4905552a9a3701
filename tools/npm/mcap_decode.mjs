// node decode.mjs FILE: every message of FILE decoded with Foxglove's omgidl parser and CDR
// reader, from the schema in the file; the first message of each topic printed.
import { McapIndexedReader } from "@mcap/core";
import { decompress } from "fzstd";
import { parseIDL } from "@foxglove/omgidl-parser";
import { MessageReader } from "@foxglove/omgidl-serialization";
import { open } from "node:fs/promises";

const fh = await open(process.argv[2], "r");
const size = (await fh.stat()).size;
const readable = { size: async () => BigInt(size), read: async (o, l) => {
  const b = new Uint8Array(Number(l)); await fh.read(b, 0, Number(l), Number(o)); return b; } };
const r = await McapIndexedReader.Initialize({ readable,
  decompressHandlers: { zstd: (d, s) => decompress(d, new Uint8Array(Number(s))) } });
const readers = {};
for (const [id, ch] of r.channelsById) {
  const s = r.schemasById.get(ch.schemaId);
  const defs = parseIDL(new TextDecoder().decode(s.data));
  readers[id] = [ch.topic, new MessageReader(s.name, defs)];
}
const shown = new Set();
let n = 0;
for await (const m of r.readMessages()) {
  const [topic, reader] = readers[m.channelId];
  const v = reader.readMessage(m.data);
  n++;
  if (!shown.has(topic)) {
    shown.add(topic);
    const text = JSON.stringify(v, (k, x) => typeof x === "bigint" ? x.toString() :
      (Array.isArray(x) || ArrayBuffer.isView(x)) && x.length > 3 ? `[${x.length} values: ${Array.from(x).slice(0, 2).join(", ")}, ...]` : x);
    console.log(topic, text.slice(0, 260));
  }
}
console.log(n, "messages decoded");
