// The tests' MCAP reader, built on Foxglove's own libraries only (pinned in package-lock.json): opens FILE with
// @mcap/core's indexed reader (the summary and chunk indexes, zstd / lz4 from @mcap/support), reads every message,
// decodes each `cdr` message with the IDL of its channel's `omgidl` schema (@foxglove/omgidl-parser and
// @foxglove/omgidl-serialization) and prints one JSON object per line:
//   {"kind":"channel","id":1,"topic":...,"schema":...,"schema_encoding":...,"message_encoding":...,"metadata":{}}
//   {"kind":"message","topic":...,"sequence":N,"log_time":"ns","publish_time":"ns","size":N,"value":{...}}
// (no "value" on a channel without schema; "error" instead where the decoder refuses the message). 64-bit integers are printed as numbers where they are exact, else as
// strings. Usage: node read.js FILE.mcap [--data] [--window FROM_NS TO_NS]
//   --data: each message's bytes too ("data", base64);
//   --window: only the messages whose log time is in [FROM_NS, TO_NS], through the file's indexes, and at the end
//   {"kind":"read","bytes":N,"file_bytes":M}: how much of the file the reader read for them.
"use strict";

const fs = require("node:fs/promises");
const { McapIndexedReader } = require("@mcap/core");
const { FileHandleReadable } = require("@mcap/nodejs");
const { loadDecompressHandlers } = require("@mcap/support");
const { parseIDL } = require("@foxglove/omgidl-parser");
const { MessageReader } = require("@foxglove/omgidl-serialization");

function plain(v) {
  if (typeof v === "bigint") {
    return v >= BigInt(Number.MIN_SAFE_INTEGER) && v <= BigInt(Number.MAX_SAFE_INTEGER) ? Number(v) : v.toString();
  }
  if (ArrayBuffer.isView(v)) {
    return Array.from(v, plain);
  }
  if (Array.isArray(v)) {
    return v.map(plain);
  }
  if (v !== null && typeof v === "object") {
    const o = {};
    for (const [k, x] of Object.entries(v)) {
      o[k] = plain(x);
    }
    return o;
  }
  return v;
}

async function main() {
  const path = process.argv[2];
  const withData = process.argv.includes("--data");
  const w = process.argv.indexOf("--window");
  const window = w > 0 ? { startTime: BigInt(process.argv[w + 1]), endTime: BigInt(process.argv[w + 2]) } : {};
  if (!path) {
    process.stderr.write("usage: node read.js FILE.mcap [--data]\n");
    process.exit(2);
  }
  const handle = await fs.open(path, "r");
  try {
    const file = new FileHandleReadable(handle);
    let bytesRead = 0n;
    const counting = {
      size: () => file.size(),
      read: (offset, length) => {
        bytesRead += length;
        return file.read(offset, length);
      },
    };
    const reader = await McapIndexedReader.Initialize({
      readable: counting,
      decompressHandlers: await loadDecompressHandlers(),
    });
    const decoders = new Map();
    const out = [];
    for (const [id, ch] of reader.channelsById) {
      const schema = reader.schemasById.get(ch.schemaId);
      out.push(JSON.stringify({
        kind: "channel",
        id,
        topic: ch.topic,
        schema: schema ? schema.name : null,
        schema_encoding: schema ? schema.encoding : null,
        message_encoding: ch.messageEncoding,
        metadata: Object.fromEntries(ch.metadata),
      }));
      if (schema && schema.encoding === "omgidl" && ch.messageEncoding === "cdr") {
        const idl = new TextDecoder().decode(schema.data);
        decoders.set(id, new MessageReader(schema.name, parseIDL(idl)));
      }
    }
    process.stdout.write(out.join("\n") + "\n");
    for await (const m of reader.readMessages(window)) {
      const ch = reader.channelsById.get(m.channelId);
      const line = {
        kind: "message",
        topic: ch.topic,
        sequence: m.sequence,
        log_time: m.logTime.toString(),
        publish_time: m.publishTime.toString(),
        size: m.data.byteLength,
      };
      if (withData) {
        line.data = Buffer.from(m.data).toString("base64");
      }
      const d = decoders.get(m.channelId);
      if (d) {
        try {
          line.value = plain(d.readMessage(m.data));
        } catch (e) {
          line.error = String(e && e.message ? e.message : e);  // this message only; the others are still read
        }
      }
      process.stdout.write(JSON.stringify(line) + "\n");
    }
    if (w > 0) {
      const fileBytes = await file.size();
      process.stdout.write(JSON.stringify({ kind: "read", bytes: Number(bytesRead), file_bytes: Number(fileBytes) }) + "\n");
    }
  } finally {
    await handle.close();
  }
}

main().catch((e) => {
  process.stderr.write(`read.js: ${e && e.stack ? e.stack : e}\n`);
  process.exit(1);
});
