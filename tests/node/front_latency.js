// What lfd-foxglove's front costs a viewer: one process subscribes to /joint_states twice,
// directly on the SDK's loopback server and through the front, and pairs the arrivals of the
// same message (same log time). Usage: node front_latency.js FRONT_URL SDK_URL COUNT [control].
// Prints one JSON line: paired messages, and percentiles of (front − direct) arrival in µs.
// With `control` both subscriptions go to the SDK directly: the method's own offset and spread.
"use strict";
const { FoxgloveClient } = require("@foxglove/ws-protocol");
const WebSocket = require("ws");

const [frontUrl, sdkUrl, countArg, mode] = process.argv.slice(2);
const control = mode === "control";
const want = Number(countArg);
const arrivals = { front: new Map(), direct: new Map() };
const diffsUs = [];

function viewer(url, protocol, path) {
  const client = new FoxgloveClient({ ws: new WebSocket(url, [protocol]) });
  let sub = null;
  client.on("advertise", (channels) => {
    for (const c of channels) if (c.topic === "/joint_states") sub = client.subscribe(c.id);
  });
  client.on("message", ({ subscriptionId, timestamp }) => {
    if (subscriptionId !== sub) return;
    const now = process.hrtime.bigint();
    const other = arrivals[path === "front" ? "direct" : "front"];
    const seen = other.get(timestamp);
    if (seen === undefined) {
      arrivals[path].set(timestamp, now);
      return;
    }
    other.delete(timestamp);
    const frontNs = path === "front" ? now : seen;
    const directNs = path === "front" ? seen : now;
    diffsUs.push(Number(frontNs - directNs) / 1000);
    if (diffsUs.length === want) report();
  });
  client.on("error", (e) => {
    console.error(`${path}: ${e}`);
    process.exit(2);
  });
}

function report() {
  const d = [...diffsUs].sort((a, b) => a - b);
  const at = (q) => d[Math.min(d.length - 1, Math.floor(q * d.length))];
  const r = (x) => Math.round(x * 10) / 10;
  console.log(
    JSON.stringify({
      mode: control ? "control (both direct)" : "front vs direct",
      paired: d.length,
      front_minus_direct_us: { p1: r(at(0.01)), p50: r(at(0.5)), p90: r(at(0.9)), p99: r(at(0.99)), max: r(d[d.length - 1]) },
    }),
  );
  process.exit(0);
}

// The front renames the old name; the SDK's own server speaks only the new one.
if (control) viewer(sdkUrl, "foxglove.sdk.v1", "front");
else viewer(frontUrl, "foxglove.websocket.v1", "front");
viewer(sdkUrl, "foxglove.sdk.v1", "direct");
setTimeout(() => {
  console.error(`timeout after ${diffsUs.length} pairs`);
  process.exit(4);
}, 120000);
