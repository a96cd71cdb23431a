// REST client: the bearer token from localStorage, JSON in and out, and the API's error shape
// {"error": {"code", "message", "field"}} turned into ApiError and shown with message and field.

import { h } from './dom.js';
import { bus } from './store.js';

const TOKEN_KEY = 'jointrig.token';
export const API = '/api/v1';

export const token = {
  get: () => localStorage.getItem(TOKEN_KEY) || '',
  set: (t) => localStorage.setItem(TOKEN_KEY, t.trim()),
  clear: () => localStorage.removeItem(TOKEN_KEY),
};

export class ApiError extends Error {
  constructor(status, code, message, field = null) {
    super(message);
    this.name = 'ApiError';
    this.status = status;
    this.code = code;
    this.field = field;
  }
}

function queryString(query) {
  if (!query) return '';
  const q = new URLSearchParams();
  for (const [k, v] of Object.entries(query)) {
    if (v !== undefined && v !== null && v !== '') q.set(k, String(v));
  }
  const s = q.toString();
  return s ? `?${s}` : '';
}

/** One request. Resolves to the parsed JSON (or text for non-JSON bodies); rejects with ApiError. */
export async function request(method, path, { body, query, tokenOverride, signal } = {}) {
  const headers = { Accept: 'application/json' };
  const t = tokenOverride ?? token.get();
  if (t) headers.Authorization = `Bearer ${t}`;
  if (body !== undefined) headers['Content-Type'] = 'application/json';
  let res;
  try {
    res = await fetch(`${API}${path}${queryString(query)}`, {
      method, headers, signal, body: body === undefined ? undefined : JSON.stringify(body),
    });
  } catch (e) {
    if (e.name === 'AbortError') throw e;
    throw new ApiError(0, 'network', `cannot reach the daemon (${e.message})`);
  }
  const type = res.headers.get('content-type') || '';
  const text = await res.text();
  let data = text;
  if (type.includes('application/json') && text) {
    try { data = JSON.parse(text); } catch { data = text; }
  }
  if (!res.ok) {
    const err = data && typeof data === 'object' && data.error ? data.error : null;
    const e = new ApiError(res.status, err?.code || `http_${res.status}`,
      err?.message || (typeof data === 'string' && data) || res.statusText || 'request failed', err?.field ?? null);
    if (res.status === 401 && tokenOverride === undefined) bus.emit('auth-required', e);
    throw e;
  }
  return data;
}

export const get = (path, query, opts) => request('GET', path, { ...opts, query });
export const post = (path, body, opts) => request('POST', path, { ...opts, body });

/** An element showing an error: status, code, message and (when set) the field at fault. */
export function errorBox(err, { onDismiss } = {}) {
  const e = err instanceof ApiError ? err : new ApiError(0, 'client', err?.message || String(err));
  const box = h('div', { class: 'error-box', role: 'alert', 'data-testid': 'error', 'data-code': e.code, 'data-field': e.field ?? '' },
    h('div', { class: 'msg' },
      h('strong', {}, e.status ? `Error ${e.status} (${e.code}): ` : `Error (${e.code}): `),
      h('span', { 'data-testid': 'error-message' }, e.message),
      e.field ? [' — field ', h('span', { class: 'field-name', 'data-testid': 'error-field' }, e.field)] : null),
    h('button', { type: 'button', class: 'dismiss', 'aria-label': 'Dismiss error', onclick: () => { box.remove(); onDismiss?.(); } }, '×'));
  return box;
}

/** Shows `err` in the page-wide error area (or in `where`); returns the element. */
export function showError(err, where) {
  const target = where || document.getElementById('errors');
  const box = errorBox(err);
  target.append(box);
  // The page-wide area keeps the last few only.
  if (!where) while (target.children.length > 3) target.firstElementChild.remove();
  return box;
}

/** A short success note in `where` (or the page-wide area). */
export function showNotice(text, where, testid = 'notice') {
  const target = where || document.getElementById('errors');
  const box = h('div', { class: 'notice', role: 'status', 'data-testid': testid },
    h('div', { class: 'msg' }, text),
    h('button', { type: 'button', class: 'dismiss', 'aria-label': 'Dismiss', onclick: () => box.remove() }, '×'));
  target.append(box);
  return box;
}

export const clearErrors = () => document.getElementById('errors')?.replaceChildren();
