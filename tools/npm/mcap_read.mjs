// node read.mjs FILE [stream]: @mcap/core reads FILE with its indexed reader (CRCs checked,
// messages per topic, a seek 1 s in), or with "stream" its stream reader (a file without
// summary, from a killed recorder). zstd chunks through fzstd.
import { McapIndexedReader, McapStreamReader } from "@mcap/core";
import { decompress } from "fzstd";
import { open, readFile } from "node:fs/promises";

const path = process.argv[2];
const fh = await open(path, "r");
const size = (await fh.stat()).size;
const readable = {
  size: async () => BigInt(size),
  read: async (offset, length) => {
    const buf = new Uint8Array(Number(length));
    await fh.read(buf, 0, Number(length), Number(offset));
    return buf;
  },
};
const decompressHandlers = { zstd: (data, size) => decompress(data, new Uint8Array(Number(size))) };
if (process.argv[3] === "stream") {
  // A file without summary (killed recorder): the stream reader, up to where it ends.
  const r = new McapStreamReader({ decompressHandlers, validateCrcs: true });
  r.append(await readFile(path));
  const counts = {};
  let rec;
  while ((rec = r.nextRecord())) counts[rec.type] = (counts[rec.type] ?? 0) + 1;
  console.log(path, "stream:", JSON.stringify(counts), "done:", r.done());
} else {
  const r = await McapIndexedReader.Initialize({ readable, decompressHandlers });
  const topics = {};
  for (const [id, ch] of r.channelsById) {
    const s = r.schemasById.get(ch.schemaId);
    topics[id] = ch.topic;
    if (id === 1) console.log("channel", ch.topic, ch.messageEncoding, "schema", s.name, s.encoding, s.data.length, "bytes");
  }
  const counts = {};
  let n = 0;
  for await (const m of r.readMessages({ validateCrcs: true })) {
    counts[topics[m.channelId]] = (counts[topics[m.channelId]] ?? 0) + 1;
    n++;
  }
  console.log(path, "indexed:", r.chunkIndexes.length, "chunks,", n, "messages,",
    "statistics", r.statistics.messageCount, JSON.stringify(counts));
  const sensor = [...r.channelsById.values()].find(c => c.topic === "flexarm/sensor").id;
  let k = 0;
  for await (const m of r.readMessages({ topics: ["flexarm/sensor"], startTime: r.statistics.messageStartTime + 1000000000n })) {
    if (k++ === 0) console.log("seek 1 s in: first sensor message at", m.logTime - r.statistics.messageStartTime, "ns, seq", m.sequence, "bytes", m.data.length);
  }
}
