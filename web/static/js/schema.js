// Pure JSON-Schema helpers (the draft 2020-12 subset of API.md: type, properties, required,
// additionalProperties, enum, minimum, exclusiveMinimum, maximum, items, oneOf, default,
// description, title; plus const and exclusiveMaximum, which cost nothing; plus local "$ref"
// pointers ("#/$defs/x"), which the daemon's schema uses). No DOM here, so that the form
// generator, the dev mock and the unit tests share one reading of a schema.
//
// $ref: a schema {"$ref": "#/a/b", ...siblings} reads as the schema at that JSON pointer of the
// root document (itself resolved, so refs may chain), with the sibling keywords laid over it
// (a "description" beside a "$ref" wins over the target's). Resolution is lazy, one node at a
// time, so recursive definitions (a signal made of signals) are fine. Every helper that takes
// a schema takes the root document as an optional last argument; it defaults to the schema
// itself, which is right when the schema passed in is the whole document.

/** Paths are arrays of keys/indexes; shown and matched as "a.b.0.c". */
export const pathString = (path) => path.join('.');

function isObject(v) {
  return v !== null && typeof v === 'object' && !Array.isArray(v);
}

/** The target of a local JSON pointer "#/a/b" (with ~0 ~1 escapes) in `root`; throws when the
 *  pointer is not local or leads nowhere. */
export function resolvePointer(root, ref) {
  if (typeof ref !== 'string' || !ref.startsWith('#')) throw new Error(`unsupported $ref ${JSON.stringify(ref)} (only local "#/..." pointers)`);
  const pointer = decodeURIComponent(ref.slice(1));
  if (pointer === '') return root;
  if (!pointer.startsWith('/')) throw new Error(`unsupported $ref ${JSON.stringify(ref)}`);
  let node = root;
  for (const raw of pointer.slice(1).split('/')) {
    const key = raw.replace(/~1/g, '/').replace(/~0/g, '~');
    if (node === null || typeof node !== 'object' || !(key in node)) throw new Error(`$ref ${ref} does not resolve`);
    node = node[key];
  }
  return node;
}

/** `schema` with its "$ref" (if any) replaced by the target, recursively, sibling keywords
 *  merged over the target's. Schemas without a $ref are returned as they are (same object). */
export function deref(schema, root = schema, depth = 0) {
  if (!isObject(schema) || typeof schema.$ref !== 'string') return schema;
  if (depth > 64) throw new Error(`$ref ${schema.$ref}: chain too long (a cycle?)`);
  const { $ref, ...siblings } = schema;
  const target = deref(resolvePointer(root, $ref), root, depth + 1);
  return Object.keys(siblings).length && isObject(target) ? { ...target, ...siblings } : target;
}

/** The alternatives of a oneOf schema, each merged with the properties the parent declares
 *  beside its oneOf (a common "base" part), so that each alternative is a whole object schema. */
export function alternatives(schema, root = schema) {
  schema = deref(schema, root);
  if (!isObject(schema) || !Array.isArray(schema.oneOf)) return [];
  const base = { ...schema };
  delete base.oneOf;
  return schema.oneOf.map((a) => {
    const alt = deref(a, root);
    if (!base.properties && !base.required) return alt;
    return {
      ...base,
      ...alt,
      properties: { ...(base.properties || {}), ...(alt.properties || {}) },
      required: [...new Set([...(base.required || []), ...(alt.required || [])])],
    };
  });
}

/** The property that tells the alternatives apart: one whose schema allows a single value. */
export function discriminatorOf(alt, root = alt) {
  alt = deref(alt, root);
  for (const [key, p] of Object.entries(alt.properties || {})) {
    const s = deref(p, root);
    if (!isObject(s)) continue;
    if ('const' in s) return { key, value: s.const };
    if (Array.isArray(s.enum) && s.enum.length === 1) return { key, value: s.enum[0] };
  }
  return null;
}

/** A label for the alternative selector: its title, else its discriminator value. */
export function altLabel(alt, index, root = alt) {
  alt = deref(alt, root);
  if (alt.title) return alt.title;
  const d = discriminatorOf(alt, root);
  if (d) return String(d.value);
  return `Alternative ${index + 1}`;
}

/** The schema's type as one string ("number" for ["number","null"]-style lists: the first). */
export function typeOfSchema(schema, root = schema) {
  schema = deref(schema, root);
  if (!isObject(schema)) return undefined;
  if (Array.isArray(schema.type)) return schema.type.find((t) => t !== 'null') || 'null';
  if (schema.type) return schema.type;
  if (schema.properties || schema.additionalProperties) return 'object';
  if (schema.items) return 'array';
  if (Array.isArray(schema.enum) && schema.enum.length) {
    const t = typeof schema.enum[0];
    return t === 'number' ? 'number' : t === 'boolean' ? 'boolean' : 'string';
  }
  return undefined;
}

const clone = (v) => (v === undefined ? undefined : JSON.parse(JSON.stringify(v)));

/** The value a fresh form shows: defaults where given, single-valued enums filled in, objects
 *  built from their properties; undefined where the schema suggests nothing. */
export function defaultValue(schema, root = schema) {
  schema = deref(schema, root);
  if (!isObject(schema)) return undefined;
  if ('default' in schema) return clone(schema.default);
  if ('const' in schema) return clone(schema.const);
  if (Array.isArray(schema.oneOf)) {
    const alts = alternatives(schema, root);
    return alts.length ? defaultValue(alts[0], root) : undefined;
  }
  if (Array.isArray(schema.enum) && schema.enum.length === 1) return clone(schema.enum[0]);
  if (typeOfSchema(schema) === 'object' && schema.properties) {
    const out = {};
    const required = new Set(schema.required || []);
    for (const [key, s] of Object.entries(schema.properties)) {
      // An optional choice (oneOf) without a default of its own stays unset: its first
      // alternative would be a guess, and often an incomplete one.
      const r = deref(s, root);
      if (!required.has(key) && isObject(r) && Array.isArray(r.oneOf) && !('default' in r)) continue;
      const v = defaultValue(s, root);
      if (v !== undefined) {
        out[key] = v;
      } else if (required.has(key) && typeOfSchema(s, root) === 'object') {
        out[key] = {};
      }
    }
    return out;
  }
  return undefined;
}

/** Index of the alternative that `value` belongs to: by discriminator, else the first that
 *  validates, else 0. */
export function matchAlternative(schema, value, root = schema) {
  const alts = alternatives(schema, root);
  if (isObject(value)) {
    for (let i = 0; i < alts.length; i++) {
      const d = discriminatorOf(alts[i], root);
      if (d && value[d.key] === d.value) return i;
    }
  }
  for (let i = 0; i < alts.length; i++) {
    if (validate(alts[i], value, [], root).length === 0) return i;
  }
  return 0;
}

function typeMatches(type, v) {
  switch (type) {
    case 'object': return isObject(v);
    case 'array': return Array.isArray(v);
    case 'string': return typeof v === 'string';
    case 'boolean': return typeof v === 'boolean';
    case 'integer': return typeof v === 'number' && Number.isInteger(v);
    case 'number': return typeof v === 'number' && Number.isFinite(v);
    case 'null': return v === null;
    default: return true;
  }
}

/** Errors of `value` against `schema`: [{path: [...], message}], empty when valid. */
export function validate(schema, value, path = [], root = schema) {
  const errors = [];
  const err = (message, p = path) => errors.push({ path: p, message });
  schema = deref(schema, root);
  if (!isObject(schema)) return errors;

  if (Array.isArray(schema.oneOf)) {
    const alts = alternatives(schema, root);
    const results = alts.map((a) => validate(a, value, path, root));
    const ok = results.filter((r) => r.length === 0).length;
    if (ok === 1) return errors;
    if (ok > 1) {
      err('matches more than one alternative');
      return errors;
    }
    // None matches: report the errors of the alternative the value claims to be.
    return results[matchAlternative(schema, value, root)] || [{ path, message: 'matches no alternative' }];
  }

  if (schema.type !== undefined) {
    const types = Array.isArray(schema.type) ? schema.type : [schema.type];
    if (!types.some((t) => typeMatches(t, value))) {
      err(`must be ${types.join(' or ')}`);
      return errors;
    }
  }
  if ('const' in schema && JSON.stringify(value) !== JSON.stringify(schema.const)) {
    err(`must be ${JSON.stringify(schema.const)}`);
  }
  if (Array.isArray(schema.enum) && !schema.enum.some((e) => JSON.stringify(e) === JSON.stringify(value))) {
    err(`must be one of ${schema.enum.map((e) => JSON.stringify(e)).join(', ')}`);
  }
  if (typeof value === 'number') {
    if (typeof schema.minimum === 'number' && value < schema.minimum) err(`must be ≥ ${schema.minimum}`);
    if (typeof schema.exclusiveMinimum === 'number' && value <= schema.exclusiveMinimum) {
      err(`must be > ${schema.exclusiveMinimum}`);
    }
    if (typeof schema.maximum === 'number' && value > schema.maximum) err(`must be ≤ ${schema.maximum}`);
    if (typeof schema.exclusiveMaximum === 'number' && value >= schema.exclusiveMaximum) {
      err(`must be < ${schema.exclusiveMaximum}`);
    }
  }
  if (isObject(value)) {
    const props = schema.properties || {};
    for (const key of schema.required || []) {
      if (!(key in value)) err('is required', [...path, key]);
    }
    for (const [key, v] of Object.entries(value)) {
      if (props[key]) {
        errors.push(...validate(props[key], v, [...path, key], root));
      } else if (schema.additionalProperties === false) {
        err('is not a known field', [...path, key]);
      } else if (isObject(schema.additionalProperties)) {
        errors.push(...validate(schema.additionalProperties, v, [...path, key], root));
      }
    }
  }
  if (Array.isArray(value) && isObject(schema.items)) {
    value.forEach((v, i) => errors.push(...validate(schema.items, v, [...path, i], root)));
  }
  return errors;
}

/** A short hint for a number's allowed range, e.g. "> 0 … ≤ 20"; "" when unbounded. */
export function rangeHint(schema, root = schema) {
  schema = deref(schema, root);
  if (!isObject(schema)) return '';
  const lo = typeof schema.exclusiveMinimum === 'number' ? `> ${schema.exclusiveMinimum}`
    : typeof schema.minimum === 'number' ? `≥ ${schema.minimum}` : '';
  const hi = typeof schema.exclusiveMaximum === 'number' ? `< ${schema.exclusiveMaximum}`
    : typeof schema.maximum === 'number' ? `≤ ${schema.maximum}` : '';
  if (lo && hi) return `${lo} … ${hi}`;
  return lo || hi;
}

/** A server's error.field ("a.b", "/a/b", "$.a.b[2]", "plan.a") as a path string "a.b.2". */
export function normalizeField(field) {
  if (field === null || field === undefined) return null;
  let f = String(field).trim();
  f = f.replace(/^#/, '').replace(/^\$\.?/, '');
  if (f.startsWith('/')) f = f.slice(1).split('/').map((s) => s.replace(/~1/g, '/').replace(/~0/g, '~')).join('.');
  f = f.replace(/\[(\d+)\]/g, '.$1').replace(/^\./, '');
  if (f.startsWith('plan.')) f = f.slice(5);
  return f;
}
