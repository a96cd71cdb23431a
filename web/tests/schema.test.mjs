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
