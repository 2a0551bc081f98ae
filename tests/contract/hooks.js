// Dredd hooks of the contract run (tests/contract/run.sh). Dredd makes one
// transaction per documented response of each operation, from the document's
// examples; these hooks
//  - make the resources the examples name and put their ids into the
//    requests: the examples use one placeholder id (EXAMPLE_ID) for every {id};
//  - turn the example request into one that provokes the documented error for
//    an error transaction (a 404 keeps the placeholder id, a 401 goes without
//    the token, a 422 adds an unknown query parameter or sends an empty
//    object, ...);
//  - check each answer against the schema of the served OpenAPI 3.1 document
//    (CONTRACT_OPENAPI), as JSON Schema, since dredd's own OpenAPI 3 reader
//    takes every property for required.
// The server runs with --token CONTRACT_TOKEN --auth-reads --workers 1
// --max-queued-jobs MAX_QUEUED (run.sh). Everything here talks to the server
// under test only (127.0.0.1), and every wait is bounded.
const hooks = require('hooks');
const http = require('http');
const fs = require('fs');

const EXAMPLE_ID = '0123456789abcdef';
const TOKEN = process.env.CONTRACT_TOKEN;
const MAX_QUEUED = Number(process.env.CONTRACT_MAX_QUEUED);
const JOB_TIMEOUT_MS = 120000;
const doc = JSON.parse(fs.readFileSync(process.env.CONTRACT_OPENAPI, 'utf8'));

let server = null;  // {host, port} of the server under test
const made = {};    // the resources the transactions use, by role
let partExample = null;
let jobExample = null;
let cellExample = null;

// A small weld inspection (the README's) for GET …/weld/{result}.
const WELD_JOB = {
  mode: 'pulse_echo_weld',
  weld: {type: 'pipe_circumferential_weld', radius_mm: 150, z_mm: 0},
  motion: {type: 'meander', sweep_spacing_mm: 4, sweep_length_mm: 29, sweep_offset_mm: 11,
           resolution_mm: 1, speed_mm_per_s: 50},
  inspection: {wall_mm: 12, defects: [{id: 'lof', type: 'lack_of_fusion', s_mm: 110,
                                       d_mm: 9, side: -1}]},
};

function request(method, path, body, headers = {}) {
  return new Promise((resolve, reject) => {
    const data = body === undefined ? undefined : JSON.stringify(body);
    const all = Object.assign({Authorization: `Bearer ${TOKEN}`}, headers);
    if (data !== undefined) {
      all['Content-Type'] = 'application/json';
      all['Content-Length'] = Buffer.byteLength(data);
    }
    const req = http.request({
      host: server.host, port: server.port, method, path, timeout: 30000,
      headers: all,
    }, (res) => {
      let text = '';
      res.setEncoding('utf8');
      res.on('data', (chunk) => { text += chunk; });
      res.on('end', () => {
        let json = null;
        try { json = JSON.parse(text); } catch (e) { /* not JSON */ }
        resolve({status: res.statusCode, headers: res.headers, json, text});
      });
    });
    req.on('timeout', () => req.destroy(new Error(`${method} ${path}: timed out`)));
    req.on('error', reject);
    if (data !== undefined) req.write(data);
    req.end();
  });
}

// GET of a binary answer (a job's val3.zip): its bytes.
function fetchBytes(path) {
  return new Promise((resolve, reject) => {
    const req = http.request({
      host: server.host, port: server.port, method: 'GET', path, timeout: 30000,
      headers: {Authorization: `Bearer ${TOKEN}`},
    }, (res) => {
      const chunks = [];
      res.on('data', (chunk) => chunks.push(chunk));
      res.on('end', () => {
        if (res.statusCode !== 200) reject(new Error(`GET ${path}: ${res.statusCode}`));
        else resolve(Buffer.concat(chunks));
      });
    });
    req.on('timeout', () => req.destroy(new Error(`GET ${path}: timed out`)));
    req.on('error', reject);
    req.end();
  });
}

// POST /api/v1/programs of a zip: the new programs' id.
function uploadPrograms(zip) {
  return new Promise((resolve, reject) => {
    const req = http.request({
      host: server.host, port: server.port, method: 'POST', path: '/api/v1/programs',
      timeout: 30000,
      headers: {Authorization: `Bearer ${TOKEN}`, 'Content-Type': 'application/zip',
                'Content-Length': zip.length},
    }, (res) => {
      let text = '';
      res.setEncoding('utf8');
      res.on('data', (chunk) => { text += chunk; });
      res.on('end', () => {
        if (res.statusCode !== 201) reject(new Error(`POST /api/v1/programs: ${res.statusCode} ${text}`));
        else resolve(JSON.parse(text).id);
      });
    });
    req.on('timeout', () => req.destroy(new Error('POST /api/v1/programs: timed out')));
    req.on('error', reject);
    req.end(zip);
  });
}

async function create(path, body, status = path.endsWith('/jobs') ? 202 : 201) {
  const r = await request('POST', path, body);
  if (r.status !== status) throw new Error(`POST ${path}: ${r.status} ${r.text}`);
  return r.json.id;
}

async function waitUntil(id, states) {
  const deadline = Date.now() + JOB_TIMEOUT_MS;
  for (;;) {
    const r = await request('GET', `/api/v1/jobs/${id}`);
    const state = r.json && r.json.state;
    if (states.includes(state)) return state;
    if (Date.now() > deadline) throw new Error(`job ${id} still ${state}`);
    await new Promise((resolve) => setTimeout(resolve, 100));
  }
}
const FINISHED = ['completed', 'failed', 'cancelled'];

function exampleBody(transactions, method, path) {
  const t = transactions.find((x) => x.request.method === method &&
      x.request.uri.split('?')[0] === path &&
      /json/.test(x.request.headers['Content-Type'] || ''));
  if (!t) throw new Error(`no JSON example for ${method} ${path}`);
  return JSON.parse(t.request.body);
}

function job(overrides) {
  return Object.assign(JSON.parse(JSON.stringify(jobExample)),
      {part_id: made.part}, overrides);
}

// --- The served document: operation and response schema of a transaction.

function operationOf(transaction) {
  const path = transaction.request.uri.split('?')[0];
  for (const [template, ops] of Object.entries(doc.paths)) {
    const re = new RegExp('^' + template.replace(/[.]/g, '\\.')
        .replace(/\{[^}]+\}/g, '[^/]+') + '$');
    const op = ops[transaction.request.method.toLowerCase()];
    if (op && re.test(path)) return {template, op};
  }
  throw new Error(`no operation for ${transaction.request.method} ${path}`);
}

function resolveRefs(node) {
  if (Array.isArray(node)) return node.map(resolveRefs);
  if (!node || typeof node !== 'object') return node;
  if (node.$ref) {
    const name = node.$ref.replace('#/components/schemas/', '');
    return resolveRefs(doc.components.schemas[name]);
  }
  const out = {};
  for (const [k, v] of Object.entries(node)) out[k] = resolveRefs(v);
  return out;
}

// --- Turning the example into the request that gets the documented answer.

function setBody(transaction, body, mediaType) {
  transaction.request.body = body;
  transaction.request.headers['Content-Length'] = String(Buffer.byteLength(body));
  if (mediaType) transaction.request.headers['Content-Type'] = mediaType;
}

function replaceId(transaction, id) {
  transaction.fullPath = transaction.fullPath.replace(EXAMPLE_ID, id);
  transaction.request.uri = transaction.request.uri.replace(EXAMPLE_ID, id);
}

function addQuery(transaction, query) {
  const sep = transaction.fullPath.includes('?') ? '&' : '?';
  transaction.fullPath += sep + query;
  transaction.request.uri += sep + query;
}

function dropQuery(transaction) {
  transaction.fullPath = transaction.fullPath.split('?')[0];
  transaction.request.uri = transaction.request.uri.split('?')[0];
}

const isJson = (media) => /json/.test(media || '');

// A status that answers with several media types (RouteDoc's more_media):
// dredd makes one transaction per type, all on the path's example; each asks
// for a result of its own type instead.
const RESULT_OF_MEDIA = {
  '/api/v1/jobs/{id}/weld/{result}': {'image/png': 'top.png'},
  '/api/v1/jobs/{id}/artifacts/{name}': {'application/json': 'report.json',
                                         'image/png': 'cscan.png'},
};

function replaceLastSegment(transaction, name) {
  const swap = (path) => {
    const [base, query] = path.split('?');
    const out = base.replace(/[^/]*$/, name);
    return query === undefined ? out : `${out}?${query}`;
  };
  transaction.fullPath = swap(transaction.fullPath);
  transaction.request.uri = swap(transaction.request.uri);
}

// The id an example's {id} stands for in a transaction of `status`.
async function idFor(template, method, status) {
  const part = template.startsWith('/api/v1/parts/');
  if (status === 404) return EXAMPLE_ID;
  if (template.startsWith('/api/v1/cells/')) {
    if (status === 403) return 'dual_staubli';  // the read-only built-in
    if (status === 409) return made.busyCell;  // a queued job uses it
    if (method === 'DELETE') return create('/api/v1/cells', cellExample);
    return made.cell;
  }
  if (template.startsWith('/api/v1/programs/')) {
    if (status === 409) return made.busyPrograms;  // a queued job's motion names them
    if (method === 'DELETE') return uploadPrograms(made.programsZip);
    return made.programs;
  }
  // Refused before the route runs: any id will do.
  if ([400, 401].includes(status)) return part ? made.part : made.job;
  if (status === 409) {
    if (part) return made.busyPart;  // a queued job uses it
    if (template.endsWith('/cancel')) return made.job;  // already finished
    return made.queuedJob;  // neither planned nor finished
  }
  if (part) return method === 'DELETE' ? create('/api/v1/parts', partExample) : made.part;
  if (template.endsWith('/weld/{result}')) return made.weldJob;
  if (method === 'DELETE') return made.finishedJobs.pop();
  if (template.endsWith('/cancel')) return create('/api/v1/jobs', job());
  return made.job;
}

async function prepare(transaction) {
  const {template, op} = operationOf(transaction);
  const method = transaction.request.method;
  const status = Number(transaction.expected.statusCode);
  const media = transaction.request.headers['Content-Type'];
  const headers = transaction.request.headers;

  if (status !== 401 && TOKEN) headers.Authorization = `Bearer ${TOKEN}`;
  // Dredd sends no body for a binary example (the STL uploads): the
  // document's example it is.
  const requestContent = op.requestBody && op.requestBody.content[media];
  if (!transaction.request.body && requestContent && requestContent.example !== undefined) {
    setBody(transaction, String(requestContent.example));
  }
  if (template === '/api/v1/parts' && method === 'POST' && isJson(media)) {
    dropQuery(transaction);  // the query parameters are the STL upload's
  }
  if (template.includes('{id}')) replaceId(transaction, await idFor(template, method, status));
  const byMedia = RESULT_OF_MEDIA[template];
  const wanted = byMedia && byMedia[transaction.expected.headers['Content-Type']];
  if (status === 200 && wanted) replaceLastSegment(transaction, wanted);
  if (template === '/api/v1/programs' && method === 'POST' && status === 201) {
    // A plan's exported VAL3 applications: binary, so base64 for dredd.
    transaction.request.body = made.programsZip.toString('base64');
    transaction.request.bodyEncoding = 'base64';
    headers['Content-Length'] = String(made.programsZip.length);
  }
  if (template === '/api/v1/jobs' && method === 'POST') {
    // dry_run=1 answers 200 (validated and sized, nothing queued); every
    // other answer is a real submission's.
    dropQuery(transaction);
    if (status === 200) addQuery(transaction, 'dry_run=1');
  }
  if (template === '/api/v1/jobs' && method === 'POST' && status !== 422) {
    const body = JSON.parse(transaction.request.body);
    if (body.part_id === EXAMPLE_ID) body.part_id = made.part;
    setBody(transaction, JSON.stringify(body));
  }
  switch (status) {
    case 304: {
      const r = await request('GET', transaction.fullPath);
      if (!r.headers.etag) throw new Error(`GET ${transaction.fullPath}: no ETag`);
      headers['If-None-Match'] = r.headers.etag;
      break;
    }
    case 400:
      addQuery(transaction, '%zz=1');  // not percent-encoding: a malformed target
      break;
    case 401:
      delete headers.Authorization;
      break;
    case 413:
      setBody(transaction, ' '.repeat(Number(process.env.CONTRACT_MAX_BODY) + 1));
      break;
    case 415:
      headers['Content-Type'] = 'application/xml';
      break;
    case 422:
      if (method === 'GET') {
        addQuery(transaction, 'contract_unknown=1');
      } else if (isJson(media)) {
        setBody(transaction, '{}');
      } else if (media === 'text/csv') {
        setBody(transaction, 'not,a,point\n');
      } else {
        setBody(transaction, 'solid empty\nendsolid empty\n');
      }
      break;
    case 503: {
      // Fill the queue (the worker is busy with made.runningJob).
      const r = await request('GET', '/api/v1/jobs?state=queued&limit=1000');
      for (let n = r.json.items.length; n < MAX_QUEUED; ++n) {
        made.fillers.push(await create('/api/v1/jobs', job()));
      }
      break;
    }
    default:
      break;
  }

  // The answer's schema: the served document's, as JSON Schema.
  const reply = op.responses[String(status)];
  const answerMedia = transaction.expected.headers['Content-Type'];
  const content = reply && reply.content && reply.content[answerMedia];
  if (content && isJson(answerMedia)) {
    transaction.expected.bodySchema = Object.assign(
        {$schema: 'http://json-schema.org/draft-07/schema#'},
        resolveRefs(content.schema));
  }
}

hooks.beforeAll((transactions, done) => {
  server = {host: transactions[0].host, port: transactions[0].port};
  (async () => {
    partExample = exampleBody(transactions, 'POST', '/api/v1/parts');
    jobExample = exampleBody(transactions, 'POST', '/api/v1/jobs');
    made.part = await create('/api/v1/parts', partExample);
    made.job = await create('/api/v1/jobs', job());
    // Finished jobs for the DELETE transactions (plans: the quickest).
    made.finishedJobs = [];
    for (const t of transactions) {
      if (t.request.method === 'DELETE' && t.request.uri.startsWith('/api/v1/jobs/')) {
        made.finishedJobs.push(await create('/api/v1/jobs',
            job({mode: 'plan', emulation: undefined, imaging: undefined})));
      }
    }
    for (const id of [made.job, ...made.finishedJobs]) await waitUntil(id, FINISHED);
    if (await waitUntil(made.job, FINISHED) !== 'completed') {
      throw new Error('the example scan did not complete');
    }
    // A weld inspection, and a plan whose VAL3 programs are uploaded twice:
    // once for the examples, once for a queued job to hold.
    made.weldJob = await create('/api/v1/jobs', WELD_JOB);
    made.planJob = await create('/api/v1/jobs',
        job({mode: 'plan', emulation: undefined, imaging: undefined}));
    for (const id of [made.weldJob, made.planJob]) {
      if (await waitUntil(id, FINISHED) !== 'completed') throw new Error(`job ${id} did not complete`);
    }
    made.programsZip = await fetchBytes(`/api/v1/jobs/${made.planJob}/programs/val3.zip`);
    made.programs = await uploadPrograms(made.programsZip);
    made.busyPrograms = await uploadPrograms(made.programsZip);
    // With one worker: a job that runs on the real-time clock for the whole
    // run, and one queued behind it (on a part of its own).
    const running = job({emulation: {clock: 'realtime', seed: 1}});
    running.scan = Object.assign({}, running.scan, {region_mm: {u: [100, 400], v: [195, 205]}});
    made.runningJob = await create('/api/v1/jobs', running);
    const state = await waitUntil(made.runningJob, ['planning', 'scanning', ...FINISHED]);
    if (FINISHED.includes(state)) throw new Error(`the real-time scan ended early (${state})`);
    made.busyPart = await create('/api/v1/parts', partExample);
    made.queuedJob = await create('/api/v1/jobs', job({part_id: made.busyPart}));
    // Cells: one the examples change, one a queued job holds.
    cellExample = exampleBody(transactions, 'POST', '/api/v1/cells');
    made.cell = await create('/api/v1/cells', cellExample);
    made.busyCell = await create('/api/v1/cells', cellExample);
    made.cellJob = await create('/api/v1/jobs', job({cell: {id: made.busyCell}}));
    made.programsJob = await create('/api/v1/jobs',
        job({motion: {type: 'val3', program_id: made.busyPrograms}}));
    made.fillers = [];
  })().then(() => done(), (e) => {
    hooks.log(`contract set-up failed: ${e.stack}`);
    transactions.forEach((t) => { t.fail = `set-up failed: ${e.message}`; });
    done();
  });
});

hooks.beforeEach((transaction, done) => {
  const status = Number(transaction.expected.statusCode);
  if (status === 507 || (status === 503 && transaction.request.uri === '/healthz')) {
    // Cannot be provoked here: a 507 needs the disk (or --max-db-bytes) to be
    // too small for a scan's records, which would refuse the other examples;
    // /healthz answers 503 only when the database does not answer.
    transaction.skip = true;
    done();
    return;
  }
  prepare(transaction).then(() => done(), (e) => {
    transaction.fail = `hook failed: ${e.message}`;
    done();
  });
});

hooks.afterEach((transaction, done) => {
  // Empty the queue again after the 503.
  if (Number(transaction.expected.statusCode) !== 503 || !made.fillers.length) {
    done();
    return;
  }
  Promise.all(made.fillers.map((id) => request('POST', `/api/v1/jobs/${id}/cancel`)))
      .then(() => { made.fillers = []; done(); }, () => done());
});

hooks.afterAll((transactions, done) => {
  // The jobs that would still be running: cancelled, so the server stops at once.
  const ids = [made.runningJob, made.queuedJob, made.cellJob, made.programsJob].filter(Boolean);
  Promise.all(ids.map((id) => request('POST', `/api/v1/jobs/${id}/cancel`)))
      .then(() => done(), () => done());
});
