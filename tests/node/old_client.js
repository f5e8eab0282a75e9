// A viewer speaking the Foxglove WebSocket protocol under its old subprotocol name
// (foxglove.websocket.v1), built on Foxglove's own client library, for tests/tests/view.rs.
// Usage: node old_client.js URL COUNT. Subscribes to /joint_states, waits for COUNT messages,
// prints one JSON line: the negotiated subprotocol, the server's name, the advertised topics,
// the messages received and whether their log times increased. Exits non-zero on an error,
// a close or 20 s without COUNT messages.
"use strict";
const { FoxgloveClient } = require("@foxglove/ws-protocol");
const WebSocket = require("ws");

const [url, countArg] = process.argv.slice(2);
const want = Number(countArg);
const ws = new WebSocket(url, [FoxgloveClient.SUPPORTED_SUBPROTOCOL]);
const client = new FoxgloveClient({ ws });
const seen = {
  subprotocol: null,
  serverName: null,
  topics: [],
  messages: 0,
  bytes: 0,
  increasing: true,
};
let subscription = null;
let lastStamp = -1n;

const fail = (why, code) => {
  console.error(`${why}: ${JSON.stringify(seen)}`);
  process.exit(code);
};
ws.on("open", () => {
  seen.subprotocol = ws.protocol;
});
client.on("serverInfo", (info) => {
  seen.serverName = info.name;
});
client.on("advertise", (channels) => {
  for (const c of channels) {
    seen.topics.push(c.topic);
    if (c.topic === "/joint_states") subscription = client.subscribe(c.id);
  }
});
client.on("message", ({ subscriptionId, timestamp, data }) => {
  if (subscriptionId !== subscription) fail(`a message for subscription ${subscriptionId}`, 5);
  if (timestamp <= lastStamp) seen.increasing = false;
  lastStamp = timestamp;
  seen.messages += 1;
  seen.bytes += data.byteLength;
  if (seen.messages === want) {
    console.log(JSON.stringify(seen));
    process.exit(0);
  }
});
client.on("error", (e) => fail(`error ${e}`, 2));
client.on("close", () => fail("closed", 3));
setTimeout(() => fail("timeout", 4), 20000);
