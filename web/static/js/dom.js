// Tiny DOM helpers: h() builds elements, so that pages read as their structure.

/**
 * h('button', {class: 'primary', onclick: f, 'data-testid': 'x'}, 'Label', child, ...)
 * Attributes: "class", "style" (string, set through the CSSOM: the Content-Security-Policy
 * forbids inline style attributes), "on<event>" (listener), boolean true/false (present or
 * not), null/undefined (skipped), anything else set with setAttribute. Children: nodes, strings,
 * numbers, arrays (flattened), null/false (skipped).
 */
export function h(tag, attrs = {}, ...children) {
  const el = document.createElement(tag);
  for (const [k, v] of Object.entries(attrs || {})) {
    if (v === null || v === undefined || v === false) continue;
    if (k.startsWith('on') && typeof v === 'function') el.addEventListener(k.slice(2), v);
    else if (k === 'style') el.style.cssText = String(v);
    else if (k === 'value' && 'value' in el) el.value = v;
    else if (k === 'checked' || k === 'selected' || k === 'disabled' || k === 'hidden') el[k] = Boolean(v);
    else if (v === true) el.setAttribute(k, '');
    else el.setAttribute(k, String(v));
  }
  append(el, children);
  return el;
}

function append(el, children) {
  for (const c of children) {
    if (c === null || c === undefined || c === false) continue;
    if (Array.isArray(c)) append(el, c);
    else el.append(c instanceof Node ? c : document.createTextNode(String(c)));
  }
}

/** Replaces the children of `el`. */
export function replace(el, ...children) {
  el.replaceChildren();
  append(el, children);
  return el;
}

let uid = 0;
/** A document-unique id with a readable prefix. */
export const newId = (prefix = 'id') => `${prefix}-${++uid}`;

/** A status badge ("completed", "tripped", ...) with the status also as text. */
export function badge(status, testid) {
  return h('span', { class: `badge badge-${status}`, 'data-testid': testid, 'data-state': status }, status);
}

/** Runs `fn` at most once per `ms` (trailing call kept). */
export function throttle(fn, ms) {
  let timer = null;
  let pending = false;
  return (...args) => {
    if (timer) { pending = true; return; }
    fn(...args);
    timer = setTimeout(function tick() {
      if (pending) { pending = false; fn(...args); timer = setTimeout(tick, ms); } else timer = null;
    }, ms);
  };
}
