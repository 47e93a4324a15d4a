// Decodes a file of MAVLink frames written by suelo with node-mavlink (an
// independent implementation) and prints one JSON line per message, with the
// CRC and, when a key is given, the signature checked by node-mavlink.
//   node mavlink_check.js FRAMES.bin [KEY_HEX]
'use strict';
const fs = require('fs');
const { Readable } = require('stream');
const { MavLinkPacketSplitter, MavLinkPacketParser, minimal, common } = require('node-mavlink');

const REGISTRY = { ...minimal.REGISTRY, ...common.REGISTRY };
const [, , file, keyHex] = process.argv;
const key = keyHex ? Buffer.from(keyHex, 'hex') : null;
let crcErrors = 0;
const splitter = new MavLinkPacketSplitter({}, { onCrcError: () => { crcErrors++; } });
const parser = new MavLinkPacketParser();
Readable.from([fs.readFileSync(file)]).pipe(splitter).pipe(parser);
const out = [];
parser.on('data', (packet) => {
  const clazz = REGISTRY[packet.header.msgid];
  const data = clazz ? packet.protocol.data(packet.payload, clazz) : null;
  const rec = {
    msgid: packet.header.msgid,
    seq: packet.header.seq,
    sysid: packet.header.sysid,
    compid: packet.header.compid,
    signed: packet.signature !== null,
    signatureOk: key && packet.signature ? packet.signature.matches(key) : null,
    linkId: packet.signature ? packet.signature.linkId : null,
    timestamp: packet.signature ? Number(packet.signature.timestamp) : null,
    fields: {},
  };
  if (data) {
    for (const f of clazz.FIELDS) {
      const v = data[f.name];
      rec.fields[f.name] = typeof v === 'bigint' ? Number(v) : Array.isArray(v) ? v.map(Number) : v;
    }
  }
  out.push(rec);
});
parser.on('end', () => {
  for (const r of out) console.log(JSON.stringify(r));
  console.log(JSON.stringify({ done: true, count: out.length, crcErrors }));
});
