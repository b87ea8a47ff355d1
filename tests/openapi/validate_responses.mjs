// Validates every response the e2e tests received against openapi.yaml (ctest
// openapi_responses, run by run.sh after all e2e tests):
//   node validate_responses.mjs OPENAPI_YAML API_MD LOG_DIR NODE_MODULES_DIR
// Each line of LOG_DIR/*.jsonl is one response, of an httplib client or a raw connection
// (tests/e2e/ServerProcess.cpp). For each:
// - its path and method must be an operation of the spec (a 404 or 405 for any other path
//   must be a Problem);
// - its status must be one the operation documents;
// - every query parameter of an answered (2xx, 3xx) request must be one the operation lists;
// - a JSON body must validate, by ajv in strict mode (JSON Schema 2020-12, as OpenAPI 3.1), and
//   strictly: an object schema that lists `properties` and does not say otherwise takes no
//   other field, so every field the server returns must be in the spec;
// - a problem's `type` must be one of the URIs docs/API.md documents.
import { readFileSync, readdirSync } from 'node:fs';
import { createRequire } from 'node:module';
import { join, resolve } from 'node:path';

const [specPath, apiDocPath, logDir, nodeModules] = process.argv.slice(2);
if (!nodeModules) {
  console.error('usage: node validate_responses.mjs OPENAPI_YAML API_MD LOG_DIR NODE_MODULES_DIR');
  process.exit(2);
}
const require = createRequire(join(resolve(nodeModules), 'x.js'));
const Ajv2020 = require('ajv/dist/2020').default;
const addFormats = require('ajv-formats').default;
const YAML = require('yaml');

const spec = YAML.parse(readFileSync(specPath, 'utf8'), { merge: true, maxAliasCount: -1 });
const problemTypes = new Set(readFileSync(apiDocPath, 'utf8').match(/urn:towerscan:problem:[a-z-]+/g));

// The spec's schemas as one JSON Schema document, references rewritten, objects closed.
function rewrite(node) {
  if (Array.isArray(node)) return node.map(rewrite);
  if (node === null || typeof node !== 'object') return node;
  const out = {};
  for (const [key, value] of Object.entries(node)) {
    out[key] =
      key === '$ref' && typeof value === 'string'
        ? value.replace('#/components/schemas/', 'spec#/$defs/')
        : rewrite(value);
  }
  const isSchema = 'properties' in out && typeof out.properties === 'object';
  if (isSchema && !('additionalProperties' in out) && !('unevaluatedProperties' in out)) {
    out.additionalProperties = false;
  }
  return out;
}
// `properties` maps names to schemas: the names themselves are never closed objects.
function closeSchemas(schemas) {
  const out = {};
  for (const [name, schema] of Object.entries(schemas)) out[name] = rewrite(schema);
  return out;
}

const ajv = new Ajv2020({ strict: true, allErrors: true, allowUnionTypes: true });
addFormats(ajv);
ajv.addFormat('binary', true);
ajv.addVocabulary(['example']);
ajv.addSchema({ $id: 'spec', $defs: closeSchemas(spec.components.schemas) });

const templates = Object.keys(spec.paths).map((template) => {
  let literal = 0;
  const pattern = template.replace(/\{([^}]+)\}|[^{]+/g, (part, name) => {
    if (!name) {
      literal += part.length;
      return part.replace(/[.*+?^$()|[\]\\]/g, '\\$&');
    }
    if (name === 'face') return '(upper|lower)';
    if (name === 'tower') return '(.+)';
    return '([^/]+)';
  });
  return { template, regex: new RegExp(`^${pattern}$`), literal };
});

function operationFor(method, path) {
  const verb = method === 'HEAD' ? 'get' : method.toLowerCase();
  const matches = templates
    .filter((t) => t.regex.test(path) && spec.paths[t.template][verb])
    .sort((a, b) => b.literal - a.literal);
  if (!matches.length) return null;
  return { template: matches[0].template, op: spec.paths[matches[0].template][verb] };
}

function deref(node) {
  let out = node;
  while (out && out.$ref) {
    const parts = out.$ref.replace(/^#\//, '').split('/');
    out = parts.reduce((at, key) => at[key.replace(/~1/g, '/').replace(/~0/g, '~')], spec);
  }
  return out;
}

function queryNames(op, template) {
  const params = [...(spec.paths[template].parameters || []), ...(op.parameters || [])];
  return new Set(params.map(deref).filter((p) => p.in === 'query').map((p) => p.name));
}

const compiled = new Map();
function validatorFor(schema) {
  const key = JSON.stringify(schema);
  if (!compiled.has(key)) compiled.set(key, ajv.compile(rewrite(schema)));
  return compiled.get(key);
}
const problemSchema = spec.components.schemas.Problem;

const failures = new Map();
let failed = 0;
let failedNow = false;
function fail(rec, where, message) {
  failedNow = true;
  const key = `${rec.method} ${where.slice(0, 120)} ${rec.status}: ${message}`;
  if (!failures.has(key)) failures.set(key, { count: 0, example: rec.target });
  failures.get(key).count += 1;
}

function checkBody(rec, where, schema) {
  if (rec.method === 'HEAD' || rec.status === 304) {
    if (rec.body) fail(rec, where, 'a HEAD or 304 answer has a body');
    return;
  }
  if (rec.body === '') return; // read by a streaming receiver
  let doc;
  try {
    doc = JSON.parse(rec.body);
  } catch {
    fail(rec, where, 'the body is not JSON');
    return;
  }
  const validate = validatorFor(schema);
  if (!validate(doc)) {
    for (const e of validate.errors.slice(0, 20)) {
      const extra = e.params && e.params.additionalProperty ? ` (${e.params.additionalProperty})` : '';
      fail(rec, where, `${e.instancePath || '/'} ${e.message}${extra}`);
    }
  }
  if ((rec.headers['content-type'] || '').startsWith('application/problem+json') && !problemTypes.has(doc.type)) {
    fail(rec, where, `problem type ${doc.type} is not in docs/API.md`);
  }
}

function checkResponse(rec) {
  const [path, query = ''] = rec.target.split('?');
  const found = operationFor(rec.method, path);
  const type = (rec.headers['content-type'] || '').split(';')[0].trim();
  if (!found) {
    if ((rec.status === 404 || rec.status === 405) && type === 'application/problem+json') {
      checkBody(rec, path, problemSchema);
    } else {
      fail(rec, path, 'no operation in openapi.yaml');
    }
    return;
  }
  const { template, op } = found;
  const response = deref(op.responses[String(rec.status)] || op.responses[`${String(rec.status)[0]}XX`]);
  if (!response) {
    fail(rec, template, `status ${rec.status} is not documented`);
    return;
  }
  if (rec.status < 400 && query) {
    const names = queryNames(op, template);
    for (const pair of query.split('&')) {
      const name = decodeURIComponent(pair.split('=')[0]);
      if (!names.has(name)) fail(rec, template, `query parameter ${name} is not documented`);
    }
  }
  if (!response.content) {
    if (rec.body && rec.method !== 'HEAD') fail(rec, template, 'a body the spec does not describe');
    return;
  }
  const media = Object.keys(response.content).find((m) => m.split(';')[0].trim() === type);
  if (!media) {
    if (rec.status !== 304) fail(rec, template, `content type ${type || '(none)'} is not documented`);
    return;
  }
  const schema = response.content[media].schema;
  if (type.endsWith('json') && schema) checkBody(rec, template, schema);
}

let files = [];
try {
  files = readdirSync(logDir).filter((f) => f.endsWith('.jsonl'));
} catch {
  // Reported below.
}
let count = 0;
for (const file of files) {
  for (const line of readFileSync(join(logDir, file), 'utf8').split('\n')) {
    if (!line) continue;
    failedNow = false;
    checkResponse(JSON.parse(line));
    ++count;
    if (failedNow) ++failed;
  }
}
if (count === 0) {
  console.log(`FAIL: no responses logged in ${logDir}; run the e2e tests first`);
  process.exit(1);
}
const shown = [...failures.entries()].slice(0, 60);
for (const [message, { count: n, example }] of shown) console.log(`FAIL: ${message} (${n}x, e.g. ${example.slice(0, 120)})`);
if (failures.size > shown.length) console.log(`… and ${failures.size - shown.length} more`);
console.log(`${count - failed} passed, ${failed} failed`);
process.exit(failures.size ? 1 : 0);
