// A client that has never seen planner.proto: it learns the API from the server's reflection
// service (grpc-js-reflection-client on @grpc/grpc-js), then runs the README's grpcurl examples
// (section "api": every fenced block after an `<!-- api-example: NAME -->` marker) with the very
// JSON request bodies printed there, so the README cannot rot.
//
// Usage: node reflection_client.mjs HOST:PORT README.md   (RESCUEPLAN_NODE_DIR: the folder whose
// node_modules holds the two npm packages).
import { createRequire } from 'node:module';
import { readFileSync } from 'node:fs';
import assert from 'node:assert/strict';

const require = createRequire(`${process.env.RESCUEPLAN_NODE_DIR}/package.json`);
const grpc = require('@grpc/grpc-js');
const { GrpcReflection } = require('grpc-js-reflection-client');

const [address, readmePath] = process.argv.slice(2);
const creds = grpc.credentials.createInsecure();

// --- The README's examples -------------------------------------------------------------------

// Splits concatenated JSON objects (grpcurl's streaming input) into parsed values.
function parseJsonStream(text) {
  const out = [];
  let depth = 0, start = -1, inString = false, escaped = false;
  for (let i = 0; i < text.length; i++) {
    const ch = text[i];
    if (inString) {
      if (escaped) escaped = false;
      else if (ch === '\\') escaped = true;
      else if (ch === '"') inString = false;
      continue;
    }
    if (ch === '"') inString = true;
    else if (ch === '{') { if (depth++ === 0) start = i; }
    else if (ch === '}') { if (--depth === 0) out.push(JSON.parse(text.slice(start, i + 1))); }
  }
  assert.equal(depth, 0, `unbalanced JSON in README example: ${text}`);
  return out;
}

function readmeExamples(path) {
  const text = readFileSync(path, 'utf8');
  const begin = text.indexOf('<!-- BEGIN section:api');
  const end = text.indexOf('<!-- END section:api');
  assert.ok(begin >= 0 && end > begin, 'README has no api section');
  const section = text.slice(begin, end);
  const examples = new Map();
  const re = /<!-- api-example: ([\w-]+) -->\s*```sh\n([\s\S]*?)```/g;
  for (let m; (m = re.exec(section));) {
    const [, name, block] = m;
    const method = (block.match(/\s([\w.]+\/\w+)\b/) || [])[1];
    let body = null;
    const heredoc = block.match(/<<'?EOF'?[^\n]*\n([\s\S]*?)\nEOF/);
    const inline = block.match(/-d '([^']*)'/);
    if (heredoc) body = heredoc[1];
    else if (inline) body = inline[1];
    examples.set(name, { method, messages: body === null ? [] : parseJsonStream(body), block });
  }
  return examples;
}

const examples = readmeExamples(readmePath);
for (const name of ['list', 'create', 'upload', 'plan', 'get', 'health', 'delete'])
  assert.ok(examples.has(name), `README api section lacks the "${name}" example`);
const withSession = (msg, sid) => JSON.parse(JSON.stringify(msg).replaceAll('$SID', sid));

// --- Reflection ------------------------------------------------------------------------------

const reflection = new GrpcReflection(address, creds);
const services = await reflection.listServices();
console.log('services:', services.join(', '));
for (const s of ['rescueplan.v1.PlannerService', 'grpc.health.v1.Health'])
  assert.ok(services.includes(s), `reflection does not list ${s}`);
const methods = (await reflection.listMethods('rescueplan.v1.PlannerService')).map((m) => m.name);
console.log('methods:', methods.join(', '));
for (const m of ['CreateSession', 'UploadHypotheses', 'GenerateHypotheses', 'Plan', 'EvaluatePath',
                 'GetSession', 'ListSessions', 'DeleteSession'])
  assert.ok(methods.includes(m), `PlannerService lacks ${m}`);

const options = { keepCase: true, enums: String, longs: String, defaults: false, oneofs: true };
const planner = (await reflection.getDescriptorBySymbol('rescueplan.v1.PlannerService'))
  .getPackageObject(options).rescueplan.v1.PlannerService;
const health = (await reflection.getDescriptorBySymbol('grpc.health.v1.Health'))
  .getPackageObject(options).grpc.health.v1.Health;
const client = new planner(address, creds);
const healthClient = new health(address, creds);

const deadline = () => ({ deadline: new Date(Date.now() + 60_000) });
const unary = (c, method, request) => new Promise((resolve, reject) =>
  c[method](request, deadline(), (err, res) => (err ? reject(err) : resolve(res))));
const methodOf = (name) => examples.get(name).method.split('/')[1];

// --- The flow, with the README's bodies ------------------------------------------------------

assert.equal(methodOf('create'), 'CreateSession');
const created = await unary(client, 'CreateSession', examples.get('create').messages[0]);
const sid = created.session.session_id;
assert.match(sid, /^[0-9a-f]{32}$/);
console.log('session:', sid);

assert.equal(methodOf('upload'), 'UploadHypotheses');
const uploaded = await new Promise((resolve, reject) => {
  const call = client.UploadHypotheses(deadline(), (err, res) => (err ? reject(err) : resolve(res)));
  for (const m of examples.get('upload').messages) call.write(withSession(m, sid));
  call.end();
});
assert.equal(uploaded.hypotheses_received, examples.get('upload').messages.length);
const weightSum = uploaded.session.hypotheses.reduce((s, h) => s + h.weight, 0);
assert.ok(Math.abs(weightSum - 1) < 1e-9, `weights sum to ${weightSum}`);

assert.equal(methodOf('plan'), 'Plan');
const planRequest = withSession(examples.get('plan').messages[0], sid);
const plan = await unary(client, 'Plan', planRequest);
const path = plan.primary.planning_path;
assert.ok(plan.primary.has_path, 'the README plan has no path');
assert.deepEqual([path[0].row ?? 0, path[0].col ?? 0],
                 [planRequest.start.row ?? 0, planRequest.start.col ?? 0]);
assert.deepEqual([path.at(-1).row ?? 0, path.at(-1).col ?? 0],
                 [planRequest.goal.row ?? 0, planRequest.goal.col ?? 0]);
assert.equal(plan.primary.hypotheses.length, uploaded.session.hypotheses.length);
const s = plan.primary.summary;
assert.ok(s.weighted_length >= plan.clairvoyant_bound - 1e-9, 'L_w below the clairvoyant bound');
if (planRequest.include_baselines) assert.ok(plan.baselines.length > 0, 'no baselines');
console.log(`plan: ${path.length} cells, L_p ${s.planning_length.toFixed(3)} m, ` +
            `L_w ${s.weighted_length.toFixed(3)} m, G ${(s.gap_percent ?? 0).toFixed(2)} %`);

assert.equal(methodOf('get'), 'GetSession');
const got = await unary(client, 'GetSession', withSession(examples.get('get').messages[0], sid));
assert.equal(got.session.hypotheses.length, uploaded.session.hypotheses.length);

assert.equal(examples.get('health').method, 'grpc.health.v1.Health/Check');
const status = await unary(healthClient, 'Check', examples.get('health').messages[0] ?? {});
assert.equal(status.status, 'SERVING');

assert.equal(methodOf('delete'), 'DeleteSession');
await unary(client, 'DeleteSession', withSession(examples.get('delete').messages[0], sid));
await assert.rejects(unary(client, 'Plan', planRequest),
                     (err) => err.code === grpc.status.NOT_FOUND && /session/.test(err.details));

// A JSON-shaped bad request gets a precise error too.
const other = await unary(client, 'CreateSession', examples.get('create').messages[0]);
await assert.rejects(
  unary(client, 'Plan', { ...planRequest, session_id: other.session.session_id }),
  (err) => err.code === grpc.status.FAILED_PRECONDITION && /no hypotheses/.test(err.details));

client.close();
healthClient.close();
console.log('reflection client: OK');
process.exit(0);
