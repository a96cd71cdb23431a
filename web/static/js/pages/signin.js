// Sign-in: paste a token (kept in localStorage); a daemon without tokens needs none.

import { get, token, errorBox } from '../api.js';
import { h } from '../dom.js';
import { state } from '../store.js';

export default {
  title: 'Sign in',
  async mount(root, { query }, app) {
    const next = query.get('next') || '/rig';
    if (state.health && !state.auth) {
      root.append(h('section', { class: 'card signin', 'data-testid': 'signin-noauth' },
        h('h1', {}, 'No tokens configured'),
        h('p', {}, 'This daemon has no access tokens (it listens on loopback only), so every caller is admin. Nothing to sign in with.'),
        h('button', { type: 'button', class: 'primary', 'data-testid': 'signin-continue', onclick: () => app.navigate(next) }, 'Continue to the dashboard')));
      return null;
    }
    const input = h('input', { id: 'token', type: 'password', autocomplete: 'off', spellcheck: 'false', required: true,
      'data-testid': 'signin-token', 'aria-describedby': 'token-hint', value: '' });
    const errors = h('div', { 'aria-live': 'assertive' });
    const button = h('button', { type: 'submit', class: 'primary', 'data-testid': 'signin-submit' }, 'Sign in');
    const form = h('form', { novalidate: true, onsubmit: async (ev) => {
      ev.preventDefault();
      errors.replaceChildren();
      const t = input.value.trim();
      if (!t) { errors.append(errorBox({ message: 'paste a token first' })); input.focus(); return; }
      button.disabled = true;
      try {
        // Any viewer route checks the token; /rig is the cheapest that needs one.
        await get('/rig', undefined, { tokenOverride: t });
        token.set(t);
        await app.signedIn();
        app.navigate(next);
      } catch (e) {
        errors.append(errorBox(e));
        input.focus();
      } finally {
        button.disabled = false;
      }
    } },
    h('label', { for: 'token' }, 'Access token'),
    input,
    h('p', { class: 'hint muted', id: 'token-hint' }, 'Created with ', h('code', {}, 'jointrigd token create --role viewer|operator|admin'),
      '. It is kept in this browser (localStorage) until you sign out.'),
    h('div', { class: 'row' }, button),
    errors);
    root.append(h('section', { class: 'card signin', 'data-testid': 'signin' },
      h('h1', {}, 'Sign in to jointrig'),
      query.get('reason') === '401' ? h('p', { class: 'muted', role: 'status' }, 'The daemon did not accept the stored token; paste a valid one.') : null,
      form));
    input.focus();
    return null;
  },
};
