// Independent validation of an alma MCAP file with the readers Foxglove uses:
//   node tests/bag/js/validate.mjs FILE
// 1. @mcap/core McapStreamReader (every record, chunk CRCs validated) reads the whole file.
// 2. @mcap/core McapIndexedReader (footer, summary CRC, chunk indexes) reads every message again; the data
//    section CRC of DataEnd is recomputed with @foxglove/crc.
// 3. Every message is decoded against its channel's embedded schema (encoding omgidl) with
//    @foxglove/omgidl-parser + @foxglove/omgidl-serialization (Foxglove's CDR decoding path).
// Prints one JSON object: {"messages": N, "topics": {topic: {type, count, decoded, seq_first, seq_last,
// seq_unique, stamp_monotonic}}}; exits 1 with a message on any failure.
import { readFile } from "node:fs/promises";
import { McapStreamReader, McapIndexedReader } from "@mcap/core";
import { parseIDL } from "@foxglove/omgidl-parser";
import { MessageReader } from "@foxglove/omgidl-serialization";
import { crc32 } from "@foxglove/crc";
import zstd from "@foxglove/wasm-zstd";
import lz4 from "@foxglove/wasm-lz4";

function fail(message) {
  console.error(`validate.mjs: ${message}`);
  process.exit(1);
}

const file = process.argv[2];
if (!file) fail("usage: validate.mjs FILE.mcap");

await zstd.isLoaded;
await lz4.isLoaded;
const decompressHandlers = {
  zstd: (buffer, size) => zstd.decompress(buffer, Number(size)),
  lz4: (buffer, size) => lz4(buffer, Number(size)),
};

const bytes = new Uint8Array(await readFile(file));

// 1. Stream reader.
const stream = new McapStreamReader({ validateCrcs: true, decompressHandlers });
stream.append(bytes);
const schemas = new Map();
const channels = new Map();
const streamCounts = new Map();
let sawFooter = false;
let streamMessages = [];
for (;;) {
  let record;
  try {
    record = stream.nextRecord();
  } catch (e) {
    fail(`stream reader: ${e.message}`);
  }
  if (record === undefined) break;
  if (record.type === "Schema") schemas.set(record.id, record);
  else if (record.type === "Channel") channels.set(record.id, record);
  else if (record.type === "Message") {
    streamCounts.set(record.channelId, (streamCounts.get(record.channelId) ?? 0) + 1);
    streamMessages.push(record);
  } else if (record.type === "Footer") sawFooter = true;
}
if (!sawFooter || !stream.done()) fail("stream reader: the file does not end with a Footer and the magic");

// 2. Indexed reader.
const readable = {
  size: async () => BigInt(bytes.length),
  read: async (offset, length) => bytes.subarray(Number(offset), Number(offset + length)),
};
let indexed;
try {
  indexed = await McapIndexedReader.Initialize({ readable, decompressHandlers });
} catch (e) {
  fail(`indexed reader: ${e.message}`);
}
if (indexed.chunkIndexes.length === 0 && streamMessages.length > 0) fail("indexed reader: no chunk indexes");
const dataEndOffset = Number(indexed.footer.summaryStart) - 13; // DataEnd = opcode + length + crc
if (indexed.dataSectionCrc !== undefined) {
  const crc = crc32(bytes.subarray(0, dataEndOffset));
  if (crc !== indexed.dataSectionCrc) fail(`data section CRC ${crc} != DataEnd ${indexed.dataSectionCrc}`);
} else {
  fail("DataEnd has no data section CRC");
}
const indexedCounts = new Map();
let lastLogTime = -1n;
try {
  for await (const m of indexed.readMessages({ validateCrcs: true })) {
    indexedCounts.set(m.channelId, (indexedCounts.get(m.channelId) ?? 0) + 1);
    if (m.logTime < lastLogTime) fail("indexed reader: messages out of log-time order");
    lastLogTime = m.logTime;
  }
} catch (e) {
  fail(`indexed reader: ${e.message}`);
}
const stats = indexed.statistics;
if (!stats) fail("no Statistics record");
if (Number(stats.messageCount) !== streamMessages.length) {
  fail(`Statistics message_count ${stats.messageCount} != ${streamMessages.length} messages read`);
}
for (const [id, count] of streamCounts) {
  if (indexedCounts.get(id) !== count) fail(`channel ${id}: stream reader ${count}, indexed reader ${indexedCounts.get(id)}`);
  if (Number(stats.channelMessageCounts.get(id)) !== count) fail(`channel ${id}: Statistics disagree`);
}

// 3. Decode every message against its embedded schema.
const readers = new Map();
const topics = {};
for (const [id, channel] of channels) {
  const schema = schemas.get(channel.schemaId);
  if (!schema) fail(`channel ${channel.topic} has no schema`);
  if (schema.encoding !== "omgidl") fail(`schema ${schema.name}: encoding '${schema.encoding}', expected omgidl`);
  if (channel.messageEncoding !== "cdr") fail(`channel ${channel.topic}: message encoding '${channel.messageEncoding}'`);
  let reader;
  try {
    reader = new MessageReader(schema.name, parseIDL(new TextDecoder().decode(schema.data)));
  } catch (e) {
    fail(`schema ${schema.name}: ${e.message}`);
  }
  readers.set(id, reader);
  topics[channel.topic] = {
    type: schema.name, count: 0, decoded: 0, seq_first: null, seq_last: null, seq_unique: 0,
    stamp_monotonic: true, qos: Object.fromEntries(channel.metadata),
  };
}
const seen = new Map();
const lastStamp = new Map();
for (const m of streamMessages) {
  const channel = channels.get(m.channelId);
  const t = topics[channel.topic];
  t.count += 1;
  let msg;
  try {
    msg = readers.get(m.channelId).readMessage(m.data);
  } catch (e) {
    fail(`${channel.topic}: message ${t.count - 1} does not decode: ${e.message}`);
  }
  if (!msg || typeof msg !== "object" || !msg.header) fail(`${channel.topic}: decoded message has no header`);
  t.decoded += 1;
  const seq = Number(msg.header.seq);
  if (!seen.has(channel.topic)) seen.set(channel.topic, new Set());
  seen.get(channel.topic).add(seq);
  t.seq_first = t.seq_first === null ? seq : Math.min(t.seq_first, seq);
  t.seq_last = t.seq_last === null ? seq : Math.max(t.seq_last, seq);
  const stamp = BigInt(msg.header.stamp_ns);
  if (lastStamp.has(channel.topic) && stamp < lastStamp.get(channel.topic)) t.stamp_monotonic = false;
  lastStamp.set(channel.topic, stamp);
}
for (const [topic, set] of seen) topics[topic].seq_unique = set.size;
console.log(JSON.stringify({ messages: streamMessages.length, chunks: indexed.chunkIndexes.length, topics }));
