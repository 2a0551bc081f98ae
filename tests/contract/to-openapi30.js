// Rewrites the served OpenAPI 3.1 document into the OpenAPI 3.0 that dredd
// 14 reads (its parser knows 3.0 only). Only the dredd run uses the result;
// the served document stays 3.1, and it is what redocly lints.
//   node to-openapi30.js IN.json OUT.json
// What changes, everywhere in the document:
//   openapi: 3.1.x                 → 3.0.3
//   type: [T, "null"]              → type: T, nullable: true
//   oneOf: [S, {type: "null"}]     → S, nullable: true
//   const: V                       → enum: [V]
//   exclusiveMinimum: N (a number) → minimum: N, exclusiveMinimum: true
//   info.license.identifier        → dropped (3.0 has name and url only)
//   responses.default              → dropped: dredd reads it as a 200 answer,
//                                    and no example can ask for "any other"
'use strict';
const fs = require('fs');

function isNullSchema(s) {
  return s && typeof s === 'object' && s.type === 'null';
}

function convert(node) {
  if (Array.isArray(node)) return node.map(convert);
  if (!node || typeof node !== 'object') return node;
  let out = {};
  for (const [key, value] of Object.entries(node)) out[key] = convert(value);
  if (Array.isArray(out.type)) {
    const types = out.type.filter((t) => t !== 'null');
    if (types.length !== out.type.length) out.nullable = true;
    if (types.length === 1) {
      out.type = types[0];
    } else {
      delete out.type;
      out.anyOf = types.map((t) => ({type: t}));
    }
  }
  for (const key of ['oneOf', 'anyOf']) {
    if (Array.isArray(out[key]) && out[key].some(isNullSchema)) {
      const rest = out[key].filter((s) => !isNullSchema(s));
      delete out[key];
      if (rest.length === 1) {
        // A $ref with siblings is not read in 3.0: wrap it.
        out = Object.assign(out, rest[0].$ref ? {allOf: [rest[0]]} : rest[0]);
      } else {
        out[key] = rest;
      }
      out.nullable = true;
    }
  }
  if ('const' in out) {
    out.enum = [out.const];
    delete out.const;
  }
  if (typeof out.exclusiveMinimum === 'number') {
    out.minimum = out.exclusiveMinimum;
    out.exclusiveMinimum = true;
  }
  if (typeof out.exclusiveMaximum === 'number') {
    out.maximum = out.exclusiveMaximum;
    out.exclusiveMaximum = true;
  }
  return out;
}

const [input, output] = process.argv.slice(2);
const doc = convert(JSON.parse(fs.readFileSync(input, 'utf8')));
doc.openapi = '3.0.3';
if (doc.info && doc.info.license) delete doc.info.license.identifier;
for (const ops of Object.values(doc.paths)) {
  for (const op of Object.values(ops)) delete op.responses.default;
}
fs.writeFileSync(output, JSON.stringify(doc, null, 1));
