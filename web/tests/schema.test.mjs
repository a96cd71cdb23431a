// Unit tests of static/js/schema.js, the reading of JSON Schema that the form generator uses.
import { test } from 'node:test';
import assert from 'node:assert/strict';

import { alternatives, altLabel, defaultValue, discriminatorOf, matchAlternative, normalizeField, rangeHint, validate } from '../static/js/schema.js';
import { planSchema } from './mock/plan_schema.mjs';

const paths = (errors) => errors.map((e) => e.path.join('.'));

test('defaults fill every alternative-one field, single-valued enums and nested objects', () => {
  const v = defaultValue(planSchema);
  assert.equal(v.type, 'step');
  assert.equal(v.profile, 'default');
  assert.deepEqual(v.controller, { type: 'none', poles_rad_s: [], options: {} });
  assert.deepEqual(v.step, { amplitude: 5, t_step_s: 0.1 });
  assert.deepEqual(validate(planSchema, v), []);
});

test('every experiment type of the mock schema has valid defaults', () => {
  for (const alt of alternatives(planSchema)) {
    assert.deepEqual(validate(alt, defaultValue(alt)), [], altLabel(alt, 0));
  }
});

test('the discriminator picks the alternative, also for nested oneOf', () => {
  const alts = alternatives(planSchema);
  assert.deepEqual(alts.map((a) => discriminatorOf(a).value), ['step', 'backdrive', 'frf', 'contact', 'ke_sweep']);
  const plan = { ...defaultValue(alts[1]), disturbance: { shape: 'impulse', peak_Nm: 5, width_s: 0.01 } };
  assert.equal(matchAlternative(planSchema, plan), 1);
  assert.equal(matchAlternative(alts[1].properties.disturbance, plan.disturbance), 2);
  assert.deepEqual(validate(planSchema, plan), []);
});

test('errors name the field by path', () => {
  const alts = alternatives(planSchema);
  const plan = defaultValue(alts[1]);
  plan.disturbance.amplitude_Nm = 50;
  plan.extra = 1;
  delete plan.controller;
  assert.deepEqual(paths(validate(planSchema, plan)).sort(), ['controller', 'disturbance.amplitude_Nm', 'extra']);
  const e = validate(planSchema, plan).find((x) => x.path.join('.') === 'disturbance.amplitude_Nm');
  assert.match(e.message, /≤ 20/);
});

test('numbers: exclusiveMinimum, integer, array items', () => {
  const s = { type: 'object', properties: {
    a: { type: 'number', exclusiveMinimum: 0 },
    n: { type: 'integer', minimum: 1 },
    r: { type: 'array', items: { type: 'number', exclusiveMinimum: 0 } },
  } };
  assert.deepEqual(paths(validate(s, { a: 0, n: 1.5, r: [1, -1, 2] })), ['a', 'n', 'r.1']);
  assert.deepEqual(validate(s, { a: 1e-9, n: 3, r: [] }), []);
  assert.equal(rangeHint({ exclusiveMinimum: 0, maximum: 20 }), '> 0 … ≤ 20');
  assert.equal(rangeHint({}), '');
});

test('a value matching no alternative reports the errors of the one it claims', () => {
  const errs = validate(planSchema, { type: 'contact', controller: { type: 'dob' }, Ke_Nm_rad: -1 });
  assert.deepEqual(paths(errs), ['Ke_Nm_rad']);
});

test('server field names in any common spelling become form paths', () => {
  assert.equal(normalizeField('disturbance.amplitude_Nm'), 'disturbance.amplitude_Nm');
  assert.equal(normalizeField('/disturbance/amplitude_Nm'), 'disturbance.amplitude_Nm');
  assert.equal(normalizeField('$.ke_ratios[2]'), 'ke_ratios.2');
  assert.equal(normalizeField('plan.controller.type'), 'controller.type');
  assert.equal(normalizeField(null), null);
});

// --- $ref: local JSON pointers, as in the daemon's plan schema ---

const refSchema = {
  $defs: {
    num: { type: 'number', minimum: 0, description: 'target text' },
    alias: { $ref: '#/$defs/num' },
    'a/b': { type: 'string', default: 'slash' },
    signal: {
      oneOf: [
        { type: 'object', required: ['type', 'value'], additionalProperties: false,
          properties: { type: { const: 'constant' }, value: { type: 'number' } } },
        { type: 'object', required: ['type', 'terms'], additionalProperties: false,
          properties: { type: { const: 'sum' }, terms: { type: 'array', items: { $ref: '#/$defs/signal' } } } },
      ],
    },
    controller: { type: 'object', required: ['type'], properties: { type: { type: 'string', default: 'none' } } },
  },
  type: 'object',
  required: ['controller', 'signal', 'gain'],
  additionalProperties: false,
  properties: {
    controller: { $ref: '#/$defs/controller' },
    signal: { $ref: '#/$defs/signal', description: 'sibling text' },
    gain: { $ref: '#/$defs/alias', default: 2 },
    label: { $ref: '#/$defs/a~1b' },
    extra: { $ref: '#/$defs/signal' },
  },
};

test('deref resolves local pointers, chains and escapes; siblings win over the target', async () => {
  const { deref, resolvePointer } = await import('../static/js/schema.js');
  assert.equal(deref(refSchema.properties.controller, refSchema), refSchema.$defs.controller);
  const sig = deref(refSchema.properties.signal, refSchema);
  assert.equal(sig.description, 'sibling text');
  assert.equal(sig.oneOf, refSchema.$defs.signal.oneOf);
  const gain = deref(refSchema.properties.gain, refSchema);
  assert.deepEqual(gain, { type: 'number', minimum: 0, description: 'target text', default: 2 });
  assert.equal(deref(refSchema.properties.label, refSchema).default, 'slash');
  assert.equal(resolvePointer(refSchema, '#'), refSchema);
  assert.throws(() => deref({ $ref: '#/$defs/missing' }, refSchema), /does not resolve/);
  assert.throws(() => deref({ $ref: 'other.json#/x' }, refSchema), /only local/);
  const loop = { $defs: { a: { $ref: '#/$defs/b' }, b: { $ref: '#/$defs/a' } } };
  assert.throws(() => deref(loop.$defs.a, loop), /cycle/);
});

test('defaults and validation read through $ref, also recursive definitions', () => {
  const v = defaultValue(refSchema);
  // Required ref'd object filled from its target, sibling default used, optional oneOf unset.
  assert.deepEqual(v, { controller: { type: 'none' }, signal: { type: 'constant' }, gain: 2, label: 'slash' });
  assert.deepEqual(paths(validate(refSchema, v)), ['signal.value']);
  const ok = { ...v, signal: { type: 'sum', terms: [{ type: 'constant', value: 1 }, { type: 'sum', terms: [{ type: 'constant', value: 2 }] }] } };
  assert.deepEqual(validate(refSchema, ok), []);
  const bad = { ...ok, gain: -1, signal: { type: 'sum', terms: [{ type: 'sum', terms: [{ type: 'constant' }] }] } };
  assert.deepEqual(paths(validate(refSchema, bad)).sort(), ['gain', 'signal.terms.0.terms.0.value']);
  assert.equal(matchAlternative(refSchema.properties.signal, ok.signal, refSchema), 1);
  assert.deepEqual(alternatives(refSchema.properties.signal, refSchema).map((a) => discriminatorOf(a, refSchema).value), ['constant', 'sum']);
  assert.equal(rangeHint(refSchema.properties.gain, refSchema), '≥ 0');
});

test("the daemon's plan schema: its backdrive example validates, form defaults need only the unset numbers", async () => {
  const { readFileSync } = await import('node:fs');
  const daemon = JSON.parse(readFileSync(new URL('../../daemon/plan/plan_schema.json', import.meta.url)));
  const example = JSON.parse(readFileSync(new URL('../../rigs/plans/backdrive.json', import.meta.url)));
  assert.deepEqual(validate(daemon, example), []);
  const alts = alternatives(daemon);
  assert.deepEqual(alts.map((a) => discriminatorOf(a, daemon).value), ['step', 'backdrive', 'frf', 'contact', 'ke_sweep']);
  const backdrive = alts[1];
  const v = defaultValue(backdrive, daemon);
  assert.equal(v.type, 'backdrive');
  assert.equal(v.reference, undefined); // optional signal: not set
  assert.deepEqual(paths(validate(daemon, v)).sort(), ['controller.type', 'disturbance.value', 'duration_s']);
  assert.deepEqual(validate(daemon, { ...v, controller: { type: 'ttc_mnc' }, duration_s: 4,
    disturbance: { type: 'pulse', amplitude: 5, start_s: 0.1, width_s: 0.01 } }), []);
  assert.deepEqual(paths(validate(daemon, { ...example, disturbance: { type: 'pulse', amplitude: 5 } })), ['disturbance.width_s']);
});
