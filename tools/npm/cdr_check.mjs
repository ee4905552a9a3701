// node cdr_check.mjs CDR_JS CASES_JSON
//
// Decodes each case's CDR bytes with the page's decoder (services/bridge/web/cdr.js, given as
// CDR_JS) and compares every expected field: numbers and strings exactly (the bytes come from
// Fast DDS's own serializer, the expected values from the same sample), arrays element by
// element. CASES_JSON: [{"type": "ilc::SensorSample", "hex": "0001...", "expected": {...}}, ...].
// Prints one line per case; exits 1 on any difference, 2 on bad arguments.
import { readFileSync } from "node:fs";
import { createRequire } from "node:module";
import path from "node:path";

if (process.argv.length !== 4) {
  console.error("usage: node cdr_check.mjs CDR_JS CASES_JSON");
  process.exit(2);
}
const require = createRequire(import.meta.url);
const cdr = require(path.resolve(process.argv[2]));
const cases = JSON.parse(readFileSync(process.argv[3], "utf8"));

function same(a, b) {
  if (typeof b === "number") return a === b || (Number.isNaN(a) && Number.isNaN(b));
  return a === b;
}

let failed = 0;
for (const c of cases) {
  const bytes = Uint8Array.from(Buffer.from(c.hex, "hex"));
  let got;
  try {
    got = cdr.decode(c.type, bytes);
  } catch (e) {
    console.log(`FAIL ${c.name}: ${e.message}`);
    ++failed;
    continue;
  }
  const diffs = [];
  for (const [field, want] of Object.entries(c.expected)) {
    const have = got[field];
    if (Array.isArray(want)) {
      if (!have || have.length !== want.length) {
        diffs.push(`${field}: length ${have ? have.length : "none"}, expected ${want.length}`);
        continue;
      }
      for (let i = 0; i < want.length; ++i) {
        if (!same(have[i], want[i])) {
          diffs.push(`${field}[${i}]: ${have[i]}, expected ${want[i]}`);
          break;
        }
      }
    } else if (!same(have, want)) {
      diffs.push(`${field}: ${JSON.stringify(have)}, expected ${JSON.stringify(want)}`);
    }
  }
  if (diffs.length) {
    console.log(`FAIL ${c.name} (${c.type}, ${bytes.length} bytes): ${diffs.join("; ")}`);
    ++failed;
  } else {
    console.log(`ok   ${c.name} (${c.type}, ${bytes.length} bytes, ${Object.keys(c.expected).length} fields)`);
  }
}
// A payload cut short is refused with the type named, not read past its end.
const first = cases[0];
try {
  cdr.decode(first.type, Uint8Array.from(Buffer.from(first.hex, "hex")).subarray(0, 10));
  console.log(`FAIL truncated ${first.name}: decoded`);
  ++failed;
} catch (e) {
  if (!e.message.includes(first.type)) {
    console.log(`FAIL truncated ${first.name}: the error does not name the type: ${e.message}`);
    ++failed;
  } else {
    console.log(`ok   truncated ${first.name}: ${e.message}`);
  }
}
console.log(`${cases.length} cases, ${failed} failed`);
process.exit(failed ? 1 : 0);
