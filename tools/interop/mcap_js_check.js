// Reads an Ace MCAP log with the common JavaScript tooling (@mcap/core's indexed reader with CRC
// checks, @foxglove/omgidl-parser and -serialization for the `cdr` messages) and compares every
// decoded message with `ace-tool log cat` of the same file. Exit status 0 when all agree.
//
// Usage: node mcap_js_check.js FILE.mcap REF.jsonl
"use strict";
const fs = require("fs");
const { McapIndexedReader } = require("@mcap/core");
const { parseIDL } = require("@foxglove/omgidl-parser");
const { MessageReader } = require("@foxglove/omgidl-serialization");
const fzstd = require("fzstd");

const [file, refFile] = process.argv.slice(2);
const SURFACES = ["table", "net", "floor", "racket"];  // ace::msgs::ContactSurface order
const KINDS = ["episode_start", "contact", "episode_end"];  // ace::msgs::TruthEventKind order

function fileReadable(path) {
  const fd = fs.openSync(path, "r");
  const size = BigInt(fs.fstatSync(fd).size);
  return {
    size: async () => size,
    read: async (offset, length) => {
      const buf = Buffer.alloc(Number(length));
      if (fs.readSync(fd, buf, 0, buf.length, Number(offset)) !== buf.length) {
        throw new Error(`short read at ${offset}`);
      }
      return new Uint8Array(buf.buffer, buf.byteOffset, buf.length);
    },
  };
}

// Compares a decoded value with ace-tool's JSON, exactly (doubles bit for bit).
function compare(a, b, path, diffs) {
  if (ArrayBuffer.isView(a)) a = Array.from(a);
  if (typeof a === "bigint") {
    if (typeof b !== "number" || BigInt(b) !== a) diffs.push(`${path}: ${a} vs ${b}`);
  } else if (Array.isArray(a)) {
    if (!Array.isArray(b) || a.length !== b.length) diffs.push(`${path}: length`);
    else a.forEach((x, i) => compare(x, b[i], `${path}[${i}]`, diffs));
  } else if (a !== null && typeof a === "object") {
    for (const k of new Set([...Object.keys(a), ...Object.keys(b ?? {})])) {
      if (!(k in a) || b === null || !(k in b)) diffs.push(`${path}.${k}: missing`);
      else if (k === "kind" && typeof a[k] === "number") {
        if (KINDS[a[k]] !== b[k]) diffs.push(`${path}.${k}: ${a[k]} vs ${b[k]}`);
      } else if (k === "surface" && typeof a[k] === "number") {
        if (SURFACES[a[k]] !== b[k]) diffs.push(`${path}.${k}: ${a[k]} vs ${b[k]}`);
      } else compare(a[k], b[k], `${path}.${k}`, diffs);
    }
  } else if (!Object.is(a, b)) {
    diffs.push(`${path}: ${a} vs ${b}`);
  }
}

(async () => {
  const reader = await McapIndexedReader.Initialize({
    readable: fileReadable(file),
    decompressHandlers: { zstd: (buf, size) => fzstd.decompress(buf, new Uint8Array(Number(size))) },
  });
  const decoders = new Map();
  for (const channel of reader.channelsById.values()) {
    const schema = reader.schemasById.get(channel.schemaId);
    if (schema.encoding !== "omgidl" || channel.messageEncoding !== "cdr") {
      throw new Error(`${channel.topic}: unexpected encodings ${schema.encoding}/${channel.messageEncoding}`);
    }
    const definitions = parseIDL(new TextDecoder().decode(schema.data));
    decoders.set(channel.id, new MessageReader(schema.name, definitions));
  }
  const reference = fs.readFileSync(refFile, "utf8").trim().split("\n").map((l) => JSON.parse(l));
  let index = 0;
  let mismatches = 0;
  for await (const m of reader.readMessages({ validateCrcs: true })) {
    const channel = reader.channelsById.get(m.channelId);
    const want = reference[index++];
    const diffs = [];
    if (!want) diffs.push("no reference line");
    else {
      if (want.topic !== channel.topic) diffs.push(`topic ${channel.topic} vs ${want.topic}`);
      compare(BigInt(m.sequence), want.sequence, "sequence", diffs);
      compare(m.logTime, want.log_time, "log_time", diffs);
      compare(decoders.get(m.channelId).readMessage(m.data), want.message, "message", diffs);
    }
    if (diffs.length && mismatches++ === 0) console.log(`first mismatch at ${index - 1}:`, diffs);
  }
  const stats = reader.statistics;
  console.log(`@mcap/core read ${index} messages (summary: ${stats.messageCount}), ` +
              `${reference.length} reference lines, ${mismatches} mismatches`);
  const ok = mismatches === 0 && index === reference.length && Number(stats.messageCount) === index;
  process.exit(ok ? 0 : 1);
})().catch((e) => {
  console.error("mcap_js_check:", e);
  process.exit(1);
});
