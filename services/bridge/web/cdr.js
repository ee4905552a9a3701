// The CDR payloads of the bridge's channels, decoded: the few types of idl/flexarm.idl the page
// shows. A payload is what Fast DDS puts on the wire: a 4-byte encapsulation header (0x00 0x01:
// CDR little endian, 0x00 0x00: big endian; the IDL's structs are @final, so XCDR1 plain CDR),
// then the fields in IDL order, each aligned to its own size (at most 8) counted from the end of
// the header. Enums are 4-byte unsigned, strings a u32 length (with the NUL) then the bytes,
// sequences a u32 count then the elements.
//
// A classic script: in the browser it defines `FlexarmCdr`; in Node (tests) it is a CommonJS
// module with the same members.
(function (root) {
  "use strict";

  class CdrReader {
    // bytes: Uint8Array (or ArrayBuffer) holding the payload from its encapsulation header on.
    constructor(bytes) {
      const u8 = bytes instanceof Uint8Array ? bytes : new Uint8Array(bytes);
      if (u8.byteLength < 4) throw new Error("CDR payload of " + u8.byteLength + " bytes: no header");
      const kind = (u8[0] << 8) | u8[1];
      if (kind !== 0x0000 && kind !== 0x0001) {
        throw new Error("encapsulation 0x" + kind.toString(16).padStart(4, "0") +
                        " is not plain CDR (0x0000 big endian, 0x0001 little endian)");
      }
      this.view = new DataView(u8.buffer, u8.byteOffset, u8.byteLength);
      this.little = kind === 0x0001;
      this.origin = 4;  // alignment counts from here
      this.pos = 4;
    }
    align(size) {
      const rel = this.pos - this.origin;
      this.pos += (size - (rel % size)) % size;
    }
    need(bytes, what) {
      if (this.pos + bytes > this.view.byteLength) {
        throw new Error(what + " at byte " + this.pos + " runs past the payload's " +
                        this.view.byteLength + " bytes");
      }
    }
    u8() { this.need(1, "octet"); return this.view.getUint8(this.pos++); }
    bool() { return this.u8() !== 0; }
    u32() {
      this.align(4); this.need(4, "unsigned long");
      const v = this.view.getUint32(this.pos, this.little); this.pos += 4; return v;
    }
    i32() {
      this.align(4); this.need(4, "long");
      const v = this.view.getInt32(this.pos, this.little); this.pos += 4; return v;
    }
    enum() { return this.u32(); }
    // unsigned long long as a Number (exact up to 2^53: nanosecond stamps until the year 2255).
    u64() {
      this.align(8); this.need(8, "unsigned long long");
      const v = this.view.getBigUint64(this.pos, this.little); this.pos += 8; return Number(v);
    }
    f64() {
      this.align(8); this.need(8, "double");
      const v = this.view.getFloat64(this.pos, this.little); this.pos += 8; return v;
    }
    string() {
      const n = this.u32();  // with the terminating NUL
      this.need(n, "string of " + n + " bytes");
      const bytes = new Uint8Array(this.view.buffer, this.view.byteOffset + this.pos, Math.max(0, n - 1));
      this.pos += n;
      return new TextDecoder().decode(bytes);
    }
    // sequence<double> as a Float64Array.
    f64Sequence() {
      const n = this.u32();
      if (n > 0) this.align(8);
      this.need(8 * n, "sequence of " + n + " doubles");
      const out = new Float64Array(n);
      for (let i = 0; i < n; ++i) out[i] = this.view.getFloat64(this.pos + 8 * i, this.little);
      this.pos += 8 * n;
      return out;
    }
    // sequence<unsigned long> as a Uint32Array.
    u32Sequence() {
      const n = this.u32();
      this.need(4 * n, "sequence of " + n + " unsigned longs");
      const out = new Uint32Array(n);
      for (let i = 0; i < n; ++i) out[i] = this.view.getUint32(this.pos + 4 * i, this.little);
      this.pos += 4 * n;
      return out;
    }
  }

  // idl/flexarm.idl's enums, by value.
  const TrialCommandKind = ["TRIAL_START", "TRIAL_STOP", "TRIAL_ABORT", "TRIAL_RESET", "EXPERIMENT_DONE"];
  const TrialPurpose = ["TRIAL_LEARNING", "TRIAL_ADJOINT"];
  const TrialPhase = ["PHASE_IDLE", "PHASE_RESETTING", "PHASE_READY", "PHASE_RUNNING",
                      "PHASE_COMPLETED", "PHASE_ABORTED"];
  const TrialOutcome = ["TRIAL_COMPLETED", "TRIAL_ABORTED"];
  const name = (table, v) => (v < table.length ? table[v] : "UNKNOWN_" + v);

  // One decoder per IDL type (schemaName of the bridge's channels), fields in IDL order.
  const decoders = {
    "ilc::SensorSample": (r) => ({
      plant_id: r.u32(), trial: r.i32(), attempt: r.u32(), index: r.u32(), stamp_ns: r.u64(),
      theta_m: r.f64(), arm_acc: r.f64(), theta_a_encoder: r.f64(),
    }),
    "ilc::ActuatorCommand": (r) => ({
      plant_id: r.u32(), trial: r.i32(), attempt: r.u32(), index: r.u32(),
      sensor_stamp_ns: r.u64(), u_fb: r.f64(), u_ilc: r.f64(), u: r.f64(),
    }),
    "ilc::ArmAngleEstimate": (r) => ({
      plant_id: r.u32(), trial: r.i32(), attempt: r.u32(), index: r.u32(), theta_a_hat: r.f64(),
    }),
    "ilc::IlcInput": (r) => ({
      plant_id: r.u32(), iteration: r.i32(), sample_time: r.f64(), u: r.f64Sequence(),
      purpose: name(TrialPurpose, r.enum()), learning_iteration: r.i32(),
    }),
    "ilc::PlantTrial": (r) => ({
      plant_id: r.u32(), trial: r.i32(), attempt: r.u32(), outcome: name(TrialOutcome, r.enum()),
      start_ns: r.u64(), end_ns: r.u64(), missed_commands: r.u32(), reason: r.string(),
      theta_m: r.f64Sequence(), arm_acc: r.f64Sequence(), theta_a_encoder: r.f64Sequence(),
      u: r.f64Sequence(),
    }),
    "ilc::EstimateTrial": (r) => ({
      plant_id: r.u32(), trial: r.i32(), attempt: r.u32(), estimator: r.string(),
      theta_a_hat: r.f64Sequence(), missing: r.u32Sequence(),
    }),
    "ilc::TrialControl": (r) => ({
      plant_id: r.u32(), trial: r.i32(), attempt: r.u32(),
      command: name(TrialCommandKind, r.enum()), samples: r.u32(),
      purpose: name(TrialPurpose, r.enum()), iteration: r.i32(),
    }),
    "ilc::TrialState": (r) => ({
      plant_id: r.u32(), trial: r.i32(), attempt: r.u32(), phase: name(TrialPhase, r.enum()),
      index: r.u32(),
    }),
  };

  // The sample of IDL type `schemaName` in `bytes`; throws naming the type when it has no
  // decoder or the payload is too short for it.
  function decode(schemaName, bytes) {
    const d = decoders[schemaName];
    if (!d) throw new Error("no decoder for " + schemaName);
    try {
      return d(new CdrReader(bytes));
    } catch (e) {
      throw new Error(schemaName + ": " + e.message);
    }
  }

  const api = { CdrReader, decode, types: Object.keys(decoders) };
  if (typeof module === "object" && module.exports) module.exports = api;
  else root.FlexarmCdr = api;
})(typeof self !== "undefined" ? self : this);
