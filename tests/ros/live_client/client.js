// A Foxglove WebSocket client built on Foxglove's own libraries (@foxglove/ws-protocol for the
// protocol, @foxglove/rosmsg and @foxglove/rosmsg2-serialization for the ROS 2 schemas and CDR).
// It connects to the live view, subscribes to the topics named, decodes every message and
// writes one JSON line per message to OUT: {topic, logTime, data (base64), decoded}, and one
// per subscription: {subscribed: TOPIC, at: wall time in ms}.
//
//   node client.js URL OUT TOPIC... [--stuck] [--try-commands] [--play] [--deadline S]
//
// --all: subscribe to every channel (no TOPIC needed).
// --stuck: after subscribing, stop reading the socket (a client that hangs); with
//   --drop-after S, S seconds later drop the connection without a close handshake, and exit.
// --try-commands: try to publish on /tamp/cmd_vel, set a parameter and call a service, and
//   write the server's answers as {status} lines.
// --play: send a playback control request to play (for a served recording).
// Lines on stdout: "ready" (loaded, about to connect), "connected", "subscribed TOPIC", "closed". Exits when the server closes.
"use strict";
const fs = require("fs");
const WebSocket = require("ws");
const { FoxgloveClient } = require("@foxglove/ws-protocol");
const { parse } = require("@foxglove/rosmsg");
const { MessageReader } = require("@foxglove/rosmsg2-serialization");

const argv = process.argv.slice(2);
const flags = new Set(argv.filter((a) => a.startsWith("--")));
function valueOf(flag, fallback) {
  const at = argv.indexOf(flag);
  return at >= 0 ? Number(argv[at + 1]) : fallback;
}
const valued = new Set(["--deadline", "--drop-after"]);
const deadlineS = valueOf("--deadline", 60);
const dropAfterS = valueOf("--drop-after", -1);
const positional = argv.filter((a, i) => !a.startsWith("--") && !valued.has(argv[i - 1]));
const [url, outPath, ...topics] = positional;
const out = fs.openSync(outPath, "w");
const SUBPROTOCOL = "foxglove.sdk.v1"; // the SDK's name for ws-protocol v1
const started = Date.now();

function plain(value) {
  if (typeof value === "bigint") return value.toString();
  if (ArrayBuffer.isView(value)) return Array.from(value, plain);
  if (Array.isArray(value)) return value.map(plain);
  if (value && typeof value === "object") {
    const o = {};
    for (const [k, v] of Object.entries(value)) o[k] = plain(v);
    return o;
  }
  return value;
}

function write(record) {
  fs.writeSync(out, JSON.stringify(record) + "\n");
}

// PlaybackControlRequest (binary opcode 0x03): command, speed, had_seek, seek_time, request id
function playRequest() {
  const id = Buffer.from("play-1");
  const buf = Buffer.alloc(1 + 1 + 4 + 1 + 8 + 4 + id.length);
  let o = buf.writeUInt8(0x03, 0);
  o = buf.writeUInt8(0, o); // Play
  o = buf.writeFloatLE(1.0, o);
  o = buf.writeUInt8(0, o);
  o = buf.writeBigUInt64LE(0n, o);
  o = buf.writeUInt32LE(id.length, o);
  id.copy(buf, o);
  return buf;
}

function connect() {
  const ws = new WebSocket(url, [SUBPROTOCOL]);
  const client = new FoxgloveClient({ ws });
  const readers = new Map(); // subscription id -> {topic, reader}
  let stuck = false;
  let opened = false;
  ws.on("error", () => {});
  client.on("open", () => {
    opened = true;
  });
  client.on("close", () => {
    if (!opened) {
      if ((Date.now() - started) / 1000 > deadlineS) {
        console.log("no server");
        process.exit(1);
      }
      setTimeout(connect, 100);
      return;
    }
    console.log("closed");
    fs.closeSync(out);
    process.exit(0);
  });
  client.on("serverInfo", (info) => {
    write({ serverInfo: info });
    console.log("connected");
    if (flags.has("--try-commands")) tryCommands(client);
    if (flags.has("--play")) ws.send(playRequest());
  });
  client.on("status", (s) => write({ status: s }));
  client.on("advertise", (channels) => {
    for (const ch of channels) {
      write({ advertise: { topic: ch.topic, encoding: ch.encoding, schemaName: ch.schemaName,
        schemaEncoding: ch.schemaEncoding, schema: ch.schema } });
      if (!flags.has("--all") && !topics.includes(ch.topic)) continue;
      const reader = new MessageReader(parse(ch.schema, { ros2: true }));
      const sub = client.subscribe(ch.id);
      readers.set(sub, { topic: ch.topic, reader });
      write({ subscribed: ch.topic, at: Date.now() });
      console.log(`subscribed ${ch.topic}`);
    }
    if (flags.has("--stuck") && !stuck) {
      stuck = true;
      setTimeout(() => {
        ws._socket.pause();
        console.log("stuck");
        if (dropAfterS >= 0) setTimeout(() => { ws._socket.destroy(); console.log("dropped"); process.exit(0); }, dropAfterS * 1000);
      }, 50);
    }
  });
  client.on("message", ({ subscriptionId, timestamp, data }) => {
    const entry = readers.get(subscriptionId);
    if (!entry) return;
    const bytes = new Uint8Array(data.buffer, data.byteOffset, data.byteLength);
    write({ topic: entry.topic, logTime: timestamp.toString(),
      data: Buffer.from(bytes).toString("base64"), decoded: plain(entry.reader.readMessage(bytes)) });
  });
}

function tryCommands(client) {
  const id = client.advertise({ topic: "/tamp/cmd_vel", encoding: "cdr",
    schemaName: "geometry_msgs/msg/TwistStamped" });
  client.sendMessage(id, new Uint8Array(64));
  client.setParameters([{ name: "dt", value: 1.0 }], "set-1");
  client.getParameters(["dt"], "get-1");
  client.sendServiceCallRequest({ serviceId: 1, callId: 1, encoding: "cdr", data: new Uint8Array(4) });
}

setTimeout(() => {
  console.log("deadline");
  process.exit(2);
}, deadlineS * 1000 + 5000);
console.log("ready");
connect();
