// Unit tests of static/js/units.js: one function gives every key's unit, from a document's
// "units" or from the key's suffix (API.md: "a key's suffix states its unit").
import { test } from 'node:test';
import assert from 'node:assert/strict';

import { fmt, labelOf, ordinal, stemOf, unitOf } from '../static/js/units.js';

test('compound suffixes win over their tails', () => {
  assert.equal(unitOf('growth_rate_1_s'), '1/s');
  assert.equal(unitOf('Kps_A_s_rad'), 'A·s/rad');
  assert.equal(unitOf('Kis_A_rad'), 'A/rad');
  assert.equal(unitOf('a_l_rad_s2'), 'rad/s²');
  assert.equal(unitOf('omega_l_rad_s'), 'rad/s');
  assert.equal(unitOf('Ke_Nm_rad'), 'N·m/rad');
  assert.equal(unitOf('Dm_Nms_rad'), 'N·m·s/rad');
  assert.equal(unitOf('Kt_Nm_A'), 'N·m/A');
  assert.equal(unitOf('gbf_low_kgm2_inv'), '1/(kg·m²)');
  assert.equal(unitOf('C_t_per_kgm2'), '1/(kg·m²)');
  assert.equal(unitOf('Jm_kgm2'), 'kg·m²');
});

test('simple suffixes', () => {
  assert.equal(unitOf('settling_time_s'), 's');
  assert.equal(unitOf('overshoot_pct'), '%');
  assert.equal(unitOf('tau_s_Nm'), 'N·m');
  assert.equal(unitOf('iq_A'), 'A');
  assert.equal(unitOf('gbf_low_db'), 'dB');
  assert.equal(unitOf('f_max_hz'), 'Hz');
  assert.equal(unitOf('compute_us'), 'µs');
  assert.equal(unitOf('phase_deg'), '°');
  assert.equal(unitOf('theta_l_rad'), 'rad');
});

test('dimensionless and symbol keys have no unit, never a dash', () => {
  for (const k of ['stable', 'steady_state_error', 'restitution', 'zeta_zero', 'tau_s', 'ratio', 'gamma1']) {
    assert.equal(unitOf(k), '', k);
  }
  assert.equal(stemOf('tau_s'), 'tau_s');
  assert.equal(labelOf('restitution'), 'Restitution coefficient');
});

test("a document's units win over the suffix, '-' is dimensionless", () => {
  const units = { Kp: '(rad/s)/(N m)', gamma1: '-', K_d: 'A s/(N m)', k3: 'rad/(s^3 N m)', J: 'kg m^2' };
  assert.equal(unitOf('k3', units), 'rad/(s³·N·m)');
  assert.equal(unitOf('J', units), 'kg·m²');
  assert.equal(unitOf('Kp', units), '(rad/s)/(N·m)');
  assert.equal(unitOf('gamma1', units), '');
  assert.equal(unitOf('K_d', units), 'A·s/(N·m)');
  assert.equal(unitOf('Kps_A_s_rad', units), 'A·s/rad');
});

test('labels, ordinals and numbers', () => {
  assert.equal(labelOf('growth_rate_1_s'), 'Growth rate of the τs oscillation [1/s]');
  assert.deepEqual([1, 2, 3, 4, 11, 12, 13, 21, 22, 101, 111].map(ordinal),
    ['1st', '2nd', '3rd', '4th', '11th', '12th', '13th', '21st', '22nd', '101st', '111th']);
  assert.equal(fmt(0.000123), '1.230e-4');
  assert.equal(fmt(true), 'yes');
});
