// Reads a dozer-spy recording with readers that are not ours: @mcap/core (Foxglove's MCAP
// library), fzstd and lz4js for the chunks, @foxglove/ros2idl-parser for the schemas and
// @foxglove/rosmsg2-serialization (the CDR decoder Foxglove uses for ROS 2 data).
//
//   node check_mcap.mjs MODULES_DIR FILE EXPECT.json           indexed read of a finished file
//   node check_mcap.mjs MODULES_DIR FILE --lenient              streaming read of a killed one
//
// Indexed mode checks the summary (footer, CRCs, statistics, chunk and message indexes), the
// topics and message counts against the recorder's own, that every schema parses and the first
// message of every channel decodes, and one PointCloud2 and one ControlStatus field by field
// against EXPECT (values the C++ test decoded with the generated Fast DDS types). Lenient mode
// streams the records up to where the file ends and checks that every channel's sequence
// numbers are 0..n-1 without a gap. Both print a JSON line {"topics":{topic:count}} last; exit 1
// with "FAIL: ..." lines on any mismatch.
import { createRequire } from "node:module";
import { readFileSync, openSync, readSync, fstatSync } from "node:fs";

const [modules, file, third] = process.argv.slice(2);
const require = createRequire(modules.replace(/\/?$/, "/") + "node_modules/");
const { McapIndexedReader, McapStreamReader } = require("@mcap/core");
const { decompress } = require("fzstd");
const lz4 = require("lz4js");
const { parseRos2idl } = require("@foxglove/ros2idl-parser");
const { MessageReader } = require("@foxglove/rosmsg2-serialization");

const failures = [];
const fail = (what) => failures.push(what);
const decompressHandlers = {
  zstd: (buffer, size) => decompress(buffer, new Uint8Array(Number(size))),
  lz4: (buffer, size) => Uint8Array.from(lz4.decompress(buffer, Number(size))),
};

// Decoders by schema id; the root definition is the one named like the schema.
const readers = new Map();
function decoder(schema) {
  if (!readers.has(schema.id)) {
    if (schema.encoding !== "ros2idl") throw new Error(`schema ${schema.name}: encoding ${schema.encoding}`);
    const text = new TextDecoder().decode(schema.data);
    const defs = parseRos2idl(text);
    const root = defs.findIndex((d) => d.name === schema.name);
    if (root < 0) throw new Error(`schema ${schema.name}: no definition of that name`);
    defs.unshift(...defs.splice(root, 1));
    readers.set(schema.id, new MessageReader(defs));
  }
  return readers.get(schema.id);
}

function near(a, b, what) {
  const x = Number(a), y = Number(b);
  if (!(Math.abs(x - y) <= 1e-6 * Math.max(1, Math.abs(y)))) fail(`${what}: ${a} != ${b}`);
}

function same(a, b, what) {
  if (String(a) !== String(b)) fail(`${what}: ${a} != ${b}`);
}

async function indexed(expect) {
  const fd = openSync(file, "r");
  const size = BigInt(fstatSync(fd).size);
  const readable = {
    size: async () => size,
    read: async (offset, length) => {
      const buf = new Uint8Array(Number(length));
      readSync(fd, buf, 0, Number(length), Number(offset));
      return buf;
    },
  };
  const reader = await McapIndexedReader.Initialize({ readable, decompressHandlers });
  const topics = {};
  const channelOf = new Map();
  for (const [id, ch] of reader.channelsById) {
    channelOf.set(id, ch);
    topics[ch.topic] = 0;
    if (ch.messageEncoding !== "cdr") fail(`${ch.topic}: message encoding ${ch.messageEncoding}`);
    const schema = reader.schemasById.get(ch.schemaId);
    if (!schema) {
      fail(`${ch.topic}: no schema`);
      continue;
    }
    const wanted = expect.schemas?.[ch.topic];
    if (wanted !== undefined) same(schema.name, wanted, `${ch.topic} schema name`);
    try {
      decoder(schema);
    } catch (e) {
      fail(`${ch.topic}: schema does not parse: ${e.message}`);
    }
  }
  same(Object.keys(topics).sort().join(" "), Object.keys(expect.topics).sort().join(" "), "topics");
  const stats = reader.statistics;
  if (!stats) fail("no Statistics record");
  const firstDecoded = new Set();
  let cloud = null, status = null, total = 0, lastTime = 0n;
  for await (const m of reader.readMessages()) {
    const ch = channelOf.get(m.channelId);
    topics[ch.topic] += 1;
    total += 1;
    if (m.logTime < lastTime) fail(`messages not in log-time order at ${ch.topic} #${m.sequence}`);
    lastTime = m.logTime;
    const schema = reader.schemasById.get(ch.schemaId);
    if (!schema) continue;
    let decoded = null;
    const wantCloud = expect.cloud && ch.topic === expect.cloud.topic && m.sequence === expect.cloud.sequence;
    const wantStatus = expect.status && ch.topic === expect.status.topic && m.sequence === expect.status.sequence;
    if (!firstDecoded.has(ch.topic) || wantCloud || wantStatus) {
      try {
        decoded = decoder(schema).readMessage(m.data);
      } catch (e) {
        fail(`${ch.topic} #${m.sequence} does not decode: ${e.message}`);
      }
      firstDecoded.add(ch.topic);
    }
    if (wantCloud) cloud = decoded;
    if (wantStatus) status = decoded;
  }
  for (const [topic, n] of Object.entries(expect.topics)) same(topics[topic], n, `${topic} messages (recorder's count)`);
  if (stats) {
    same(stats.messageCount, total, "Statistics.message_count");
    for (const [id, n] of stats.channelMessageCounts) same(n, topics[channelOf.get(id).topic], `Statistics count of channel ${id}`);
    same(stats.chunkCount, reader.chunkIndexes.length, "Statistics.chunk_count vs chunk indexes");
  }
  if (expect.cloud) {
    if (!cloud) fail("the expected PointCloud2 was not found");
    else {
      for (const k of ["width", "height", "point_step", "row_step", "is_bigendian", "is_dense"]) same(cloud[k], expect.cloud[k], `cloud.${k}`);
      same(cloud.header.frame_id, expect.cloud.frame_id, "cloud.header.frame_id");
      same(cloud.data.length, expect.cloud.data_length, "cloud.data length");
      same(cloud.fields.map((f) => f.name).join(","), expect.cloud.fields, "cloud.fields");
      const x = new DataView(cloud.data.buffer, cloud.data.byteOffset, cloud.data.byteLength).getFloat32(
        cloud.fields.find((f) => f.name === "x").offset, true);
      near(x, expect.cloud.first_x, "cloud first point x");
      console.log(`PointCloud2 #${expect.cloud.sequence}: ${cloud.width}x${cloud.height} points, point_step ${cloud.point_step}, frame ${cloud.header.frame_id}, x0 ${x}`);
    }
  }
  if (expect.status) {
    if (!status) fail("the expected ControlStatus was not found");
    else {
      for (const k of ["cycle", "mode", "subtask", "fault_flags", "feedforward_enabled"]) same(status[k], expect.status[k], `status.${k}`);
      for (const k of ["c_L_raw", "z_d", "distance", "valve_command"]) near(status[k], expect.status[k], `status.${k}`);
      if (!(status.mode >= 0 && status.mode <= 4)) fail(`status.mode ${status.mode} outside MODE_*`);
      console.log(`ControlStatus #${expect.status.sequence}: cycle ${status.cycle} mode ${status.mode} c_L_raw ${status.c_L_raw} z_d ${status.z_d}`);
    }
  }
  console.log(`indexed: ${total} messages, ${reader.chunkIndexes.length} chunks, ${Object.keys(topics).length} topics`);
  return topics;
}

async function lenient() {
  const stream = new McapStreamReader({ decompressHandlers });
  stream.append(readFileSync(file));
  const channels = new Map();
  const topics = {};
  const next = new Map();
  let record;
  while ((record = stream.nextRecord())) {
    if (record.type === "Channel") {
      channels.set(record.id, record.topic);
      topics[record.topic] = 0;
    } else if (record.type === "Message") {
      const topic = channels.get(record.channelId);
      if (topic === undefined) fail(`message on channel ${record.channelId} before its Channel record`);
      const want = next.get(record.channelId) ?? 0;
      if (record.sequence !== want) fail(`${topic}: sequence ${record.sequence}, expected ${want}`);
      next.set(record.channelId, record.sequence + 1);
      topics[topic] += 1;
    }
  }
  if (stream.done()) fail("the stream reader saw a footer: the file was not cut");
  const total = Object.values(topics).reduce((a, b) => a + b, 0);
  if (total === 0) fail("no message read");
  let indexedRefused = false;
  try {
    await McapIndexedReader.Initialize({
      readable: { size: async () => BigInt(readFileSync(file).length), read: async (o, l) => readFileSync(file).subarray(Number(o), Number(o + l)) },
      decompressHandlers,
    });
  } catch {
    indexedRefused = true;
  }
  if (!indexedRefused) fail("the indexed reader accepted a file without a summary");
  console.log(`lenient: ${total} messages on ${channels.size} channels`);
  return topics;
}

const topics = third === "--lenient" ? await lenient() : await indexed(JSON.parse(readFileSync(third, "utf8")));
for (const f of failures) console.log(`FAIL: ${f}`);
console.log(JSON.stringify({ topics }));
process.exit(failures.length ? 1 : 0);
