// The plan schema (fetched once per page load) and what pages read out of it.

import { get } from './api.js';
import { alternatives, deref, discriminatorOf } from './schema.js';

let cached = null;

/** GET /plan-schema, once; a failure is not cached, so the next call tries again. */
export function loadPlanSchema() {
  if (!cached) cached = get('/plan-schema').catch((e) => { cached = null; throw e; });
  return cached;
}

/** The experiment types named by the schema's oneOf discriminators (falls back to DESIGN.md's). */
export function experimentTypes(schema) {
  const types = schema ? alternatives(schema).map((a) => discriminatorOf(a, schema)?.value).filter((v) => typeof v === 'string') : [];
  return types.length ? types : ['step', 'backdrive', 'frf', 'contact', 'ke_sweep', 'acceptance'];
}

function findProperty(schema, name, root = schema, depth = 0) {
  schema = deref(schema, root);
  if (!schema || typeof schema !== 'object' || depth > 6) return null;
  if (schema.properties?.[name]) return deref(schema.properties[name], root);
  for (const sub of [...Object.values(schema.properties || {}), ...(schema.oneOf || [])]) {
    const found = findProperty(sub, name, root, depth + 1);
    if (found) return found;
  }
  return null;
}

export const DEFAULT_CONTROLLERS = ['none', 'dob', 'ltc_dob', 'rrc_ltc', 'ttc_mnc', 'ttc_pid', 'errc_ltc',
  'force_impulse', 'force_impulse_ltc', 'velocity_pi'];

/** Controller types from the schema: plan.controller.type's enum, or controller's own enum. */
export function controllerTypes(schema) {
  const c = findProperty(schema, 'controller');
  const e = (c?.properties?.type && deref(c.properties.type, schema))?.enum || c?.enum;
  return Array.isArray(e) && e.length ? e : DEFAULT_CONTROLLERS;
}

/** "dob" from a plan's controller, whether it is an object {type} or a plain string. */
export function controllerOf(plan) {
  const c = plan?.controller;
  if (!c) return '—';
  return typeof c === 'string' ? c : c.type ?? '—';
}
