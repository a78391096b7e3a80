#!/usr/bin/env bash
# Acceptance check of issue 7 with independent readers: a 10 s recording of the synthetic 1 kHz stack traffic
# (alma bag record in its own process) is read by @mcap/core (stream + indexed readers, CRCs) and every message
# is decoded with Foxglove's omgidl parser/CDR reader (js/validate.mjs). Zero loss, per topic: the file holds exactly
# what the publishers sent, every header.seq from 0 to n-1 once, and DDS reported nothing lost upstream (issue 7).
# Run for each compression given.
#   run_validation.sh ALMA SYNTHETIC_STACK SECONDS COMPRESSION...
# Exit 77 (skip) only when the npm packages are not installed (scripts/install-deps.sh runs `npm ci` here).
set -euo pipefail
alma=$1 stack=$2 seconds=$3
shift 3
here=$(cd "$(dirname "$0")" && pwd)
if [ ! -d "$here/node_modules/@mcap/core" ] || [ ! -d "$here/node_modules/@foxglove/omgidl-serialization" ]; then
  echo "SKIP: $here/node_modules is missing (run: npm ci --prefix $here, or scripts/install-deps.sh)"
  exit 77
fi
command -v node > /dev/null || { echo "SKIP: node is not installed"; exit 77; }
work=$(mktemp -d /tmp/alma_bag_validation.XXXXXX)
recorder_pid=""
cleanup() {
  if [ -n "$recorder_pid" ] && kill -0 "$recorder_pid" 2> /dev/null; then kill -TERM "$recorder_pid"; wait "$recorder_pid" || true; fi
  rm -rf "$work"
}
trap cleanup EXIT
export ALMA_DOMAIN_ID=$(( 20 + ($$ % 200) ))
topics=(/alma/joint_state /alma/imu /alma/joint_command /alma/robot_state /alma/mpc_plan /alma/object_state
        /alma/component_status)
for compression in "$@"; do
  bag="$work/stack_$compression.mcap"
  "$alma" bag record -o "$bag" --compression "$compression" "${topics[@]}" > "$work/record.log" 2>&1 &
  recorder_pid=$!
  "$stack" "$seconds" "$work/sent.json"
  sleep 0.5
  kill -INT "$recorder_pid"
  if ! wait "$recorder_pid"; then echo "FAIL: alma bag record exited with an error"; cat "$work/record.log"; exit 1; fi
  recorder_pid=""
  node "$here/js/validate.mjs" "$bag" > "$work/validate.json"
  node - "$work/sent.json" "$work/validate.json" "$compression" "$(stat -c %s "$bag")" "$work/record.log" <<'JS'
const fs = require("fs");
const [sentPath, validatePath, compression, bytes, logPath] = process.argv.slice(2);
const { sent, refused } = JSON.parse(fs.readFileSync(sentPath, "utf8"));
const v = JSON.parse(fs.readFileSync(validatePath, "utf8"));
// The recorder's summary: per topic received and "DDS reported N lost" (dropped upstream, before any reader).
const received = {}, upstream = {};
for (const line of fs.readFileSync(logPath, "utf8").split("\n")) {
  const m = line.match(/^  (\S+) \(.*\): (\d+)(?:.*DDS reported (\d+) lost)?/);
  if (m) { received[m[1]] = Number(m[2]); upstream[m[1]] = Number(m[3] ?? 0); }
}
let bad = 0;
for (const [topic, n] of Object.entries(sent)) {
  const t = v.topics[topic];
  const lost = upstream[topic] ?? 0;
  // Zero loss: the writer refused nothing, every sample sent is in the file and decodes, its header.seq 0..n-1 each
  // present once, the recorder received exactly that many and DDS reported none lost upstream (every QoS alike).
  const ok = n > 0 && refused[topic] === 0 && t !== undefined && t.count === n && received[topic] === n && t.decoded === n &&
             t.seq_unique === n && t.seq_first === 0 && t.seq_last === n - 1 && lost === 0;
  if (!ok) bad++;
  console.log(`${ok ? "ok  " : "FAIL"} ${topic}: sent ${n} (refused ${refused[topic]}), in file ${t ? t.count : 0}, decoded ${t ? t.decoded : 0}` +
              (t ? `, seq ${t.seq_first}..${t.seq_last} (${t.seq_unique} unique)` : "") +
              `, received ${received[topic] ?? 0}, ${lost} lost upstream (reported by DDS)`);
}
if (Object.keys(v.topics).length !== Object.keys(sent).length) { console.log("FAIL: unexpected topics"); bad++; }
console.log(`${compression}: ${v.messages} messages in ${v.chunks} chunks, ${bytes} bytes: ${bad ? "FAILED" : "valid"}`);
process.exit(bad ? 1 : 0);
JS
done
